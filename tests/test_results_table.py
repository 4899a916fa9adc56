"""One results table per experiment (issue 14 item 4): runs/<experiment>/results.parquet and
results.csv, one row per run with every swept key as its own column, equal to the metrics.json
files; kept as runs complete, whole after a resume, with failed and reused runs, rebuilt when
missing or damaged; `navbench table` reads it while it is consistent with experiment.json.

Real runs: 120 s of the paper's scenario, in-process (serial), one filter structure.
"""

import csv
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from conftest import PAPER_BASE, write_yaml
from navbench import batch, cli, execute, results, results_table, runs

SHORT = {"extends": str(PAPER_BASE), "duration_s": 120.0, "sensors": ["bd", "dvl"], "filter": {"kind": "ckf"},
         "metrics": {"eval_start_s": 0.0, "record_interval_s": 1.0}, "log": {"mcap": False, "rerun": False},
         "monte_carlo": 2, "sweep": {"grid": {"initial_errors.phi_z_deg": [5.0, 30.0]}}}
KEY = "initial_errors.phi_z_deg"
FAILING = (30.0, 1)  # (point value, run index) of the run made to raise in the first batch


def config(tmp_path: Path, name: str) -> Path:
    return write_yaml(tmp_path / f"{name}.yaml", {**SHORT, "name": name})


def run(cfg, out):
    return CliRunner().invoke(cli.app, ["run", str(cfg), "--executor", "serial", "--out", str(out)])


def table_rows(rundir: Path) -> list[dict]:
    return pq.read_table(rundir / results_table.TABLE).to_pylist()


def csv_rows(rundir: Path) -> list[dict]:
    with open(rundir / results_table.CSV, newline="") as fh:
        return list(csv.DictReader(fh))


def expected_cells(m: dict) -> dict:
    """What a run's row must hold, written out from its metrics.json independently of the writer."""
    cells = {"run_id": m["run_id"], "experiment": m["experiment"], "row": m["row"], "run_index": m["run_index"],
             "seed": m["seed"], "status": "done", "wall_s": m["wall_s"], "diverged": m["diverged"],
             "config_key": m["config_key"], "reused_from": m.get("reused_from"), **m["point"]}
    for k, v in m["metrics"].items():
        if isinstance(v, list):
            cells[f"{k}_lo"], cells[f"{k}_hi"] = v
        else:
            cells[k] = v
    cells.update({f"cases.{k}": v for k, v in m["cases"].items()})
    return cells


def assert_table_equals_folders(rundir: Path, status: dict | None = None) -> list[dict]:
    """One row per run of experiment.json, in order; each done row equal to its metrics.json, the
    CSV equal to the parquet (floats round-trip), the swept key a column; `status`: run id -> status."""
    manifest = json.loads((rundir / "experiment.json").read_text())
    rows, text = table_rows(rundir), csv_rows(rundir)
    assert [r["run_id"] for r in rows] == manifest["runs"] == [r["run_id"] for r in text]
    assert KEY in rows[0] and list(rows[0]).index(KEY) == 3  # after run_id, experiment, row
    for r, c in zip(rows, text):
        assert r["status"] == (status or {}).get(r["run_id"], "done")
        marker = rundir / r["run_id"] / "metrics.json"
        if r["status"] == "done":
            m = json.loads(marker.read_text())
            assert {k: r[k] for k in expected_cells(m)} == expected_cells(m)
            assert m["metrics"]["mean_nees_17"] == r["mean_nees_17"] and r["mean_nis_bd_band_hi"] is not None
        else:
            assert not marker.exists()
        for k, v in r.items():  # the CSV holds the same cells
            want = "" if v is None else ("true" if v is True else "false" if v is False else v)
            assert (type(v)(c[k]) if isinstance(v, (int, float)) and not isinstance(v, bool) else c[k]) == want, k
        if importlib.util.find_spec("pandas"):  # not a dependency; read by it where present
            import pandas as pd

            assert list(pd.read_parquet(rundir / results_table.TABLE)["run_id"]) == manifest["runs"]
    return rows


def test_results_table_follows_the_runs_resume_failures_and_reuse(tmp_path, monkeypatch):
    cfg, out = config(tmp_path, "tab"), tmp_path / "runs"
    rundir = out / "tab"
    tasks = runs.plan(batch.load(cfg), out)
    failing = next(t for t in tasks if (t.point[KEY], t.run_index) == FAILING)
    real, seen = execute.compute, []

    def compute(exp, run_index, *args, **kwargs):
        if (exp.initial_errors.phi_z_deg, run_index) == FAILING:
            raise FloatingPointError("the fusion of this run failed")
        return real(exp, run_index, *args, **kwargs)

    real_write = results_table.write_table

    def write_table(folder, rows, *args):  # each write of the table: how many runs it holds done
        real_write(folder, rows, *args)
        seen.append(sum(r["status"] == "done" for r in table_rows(folder)))

    monkeypatch.setattr(execute, "compute", compute)
    monkeypatch.setattr(results_table, "write_table", write_table)
    monkeypatch.setattr(results_table.Writer, "INTERVAL_S", 0.0)
    res = run(cfg, out)
    assert res.exit_code == 1, res.stderr
    assert len(seen) >= 2 and seen[0] < seen[-1] == 3, seen  # kept as runs complete, then once at the end
    rows = assert_table_equals_folders(rundir, {failing.folder.name: "failed"})
    bad = next(r for r in rows if r["status"] == "failed")
    assert bad["error"] == "FloatingPointError: the fusion of this run failed" and bad["mean_nees_7"] is None
    assert bad[KEY] == 30.0 and bad["run_index"] == 1 and bad["seed"] == failing.exp.seed

    # resume: the table holds every run, not only the one this batch did; what a killed driver
    # left of a table write (its hidden temporary file) is removed
    monkeypatch.setattr(execute, "compute", real)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = rundir / f".{results_table.TABLE}.{dead.pid}-0badc0de.tmp"
    stale.write_bytes(b"half a table")
    res = run(cfg, out)
    assert not stale.exists() and not list(rundir.glob(".*.tmp"))
    assert res.exit_code == 0 and "1 done, 3 already complete" in res.stderr, res.stderr
    assert_table_equals_folders(rundir)

    # a run reused from another experiment appears, with where it came from
    other = config(tmp_path, "tab-copy")
    res = run(other, out)
    assert res.exit_code == 0 and "4 reused" in res.stderr, res.stderr
    copied = assert_table_equals_folders(out / "tab-copy")
    assert all(r["reused_from"] == "tab/" + r["run_id"].replace("tab-copy", "tab", 1) for r in copied)

    # a missing or damaged table: the tables fall back to the folders, the next batch rebuilds it
    tabled = results.from_table(rundir, results.read_manifest(rundir))
    assert [r["run_id"] for r in tabled] == [t.folder.name for t in tasks]
    for r in tabled:  # what the tables and figures read, as in metrics.json
        m = json.loads((rundir / r["run_id"] / "metrics.json").read_text())
        assert {k: m[k] for k in ("experiment", "row", "run_index", "seed", "point", "cases", "diverged")} == \
            {k: r[k] for k in ("experiment", "row", "run_index", "seed", "point", "cases", "diverged")}
        assert r["metrics"] == {k: v for k, v in m["metrics"].items() if v is not None}
    assert results.load_results(rundir) == tabled
    for damage in ("missing", "garbage", "stale"):
        if damage == "missing":
            (rundir / results_table.TABLE).unlink()
        elif damage == "garbage":
            (rundir / results_table.TABLE).write_bytes(b"PAR1 not a table")
        else:  # a run's metrics.json rewritten after the table: its stamp no longer holds
            marker = rundir / failing.folder.name / "metrics.json"
            os.utime(marker, ns=(marker.stat().st_atime_ns, marker.stat().st_mtime_ns + 1))
        assert results.from_table(rundir, results.read_manifest(rundir)) is None, damage
        folders = results.load_results(rundir)  # from the folders: the same runs and numbers
        assert [(r["run_id"], r["point"], r["metrics"]) for r in folders] == [(r["run_id"], r["point"], r["metrics"])
                                                                            for r in tabled]
        res = run(cfg, out)
        assert res.exit_code == 0 and "0 done, 4 already complete" in res.stderr, res.stderr
        assert_table_equals_folders(rundir)
        assert results.from_table(rundir, results.read_manifest(rundir)) is not None


def test_table_command_reads_the_table_and_equals_the_folders(tmp_path, monkeypatch):
    """`navbench table` gives the same text from results.parquet as from the folders, and reads
    no metrics.json while the table is consistent."""
    cfg, out = config(tmp_path, "cmd"), tmp_path / "runs"
    assert run(cfg, out).exit_code == 0
    rundir = out / "cmd"
    args = ["table", str(rundir), "--format", "csv"]
    from_table = CliRunner().invoke(cli.app, args)
    real_read = Path.read_text

    def read_text(self, *a, **k):
        assert self.name != "metrics.json", f"read {self} although the table is consistent"
        return real_read(self, *a, **k)

    monkeypatch.setattr(Path, "read_text", read_text)
    assert CliRunner().invoke(cli.app, args).output == from_table.output
    monkeypatch.setattr(Path, "read_text", real_read)
    (rundir / results_table.TABLE).unlink()
    from_folders = CliRunner().invoke(cli.app, args)
    assert from_table.exit_code == from_folders.exit_code == 0 and from_table.output == from_folders.output
    assert f"{KEY}" in from_table.output.splitlines()[0]


@pytest.mark.parametrize("values", [[1, 2.5], ["auto", 0.1], [True, 2.0], [[1, 2], None], [3, 2**63]],
                         ids=["int-float", "str-float", "bool-float", "list-none", "int-beyond-int64"])
def test_swept_values_of_mixed_types_match_their_points(values):
    """A column of mixed types is kept (numbers as float, else text) and each row finds its point."""
    points = [{"a.b_s": v} for v in values]
    rows = [{"run_id": f"r{i}", "experiment": "e", "row": None, **p, "run_index": 0, "seed": 1, "status": "done",
             "error": None, "max_position_error_m": 1.0} for i, p in enumerate(points)]
    import pyarrow as pa

    table = pa.table({c: results_table._arrow_column(c, [r.get(c) for r in rows]) for c in results_table.columns(rows, ["a.b_s"])})
    for row, point in zip(table.to_pylist(), points):
        found = results_table.as_result(row, results_table.point_lookup(points))
        if values[-1] == 2**63:  # text, exact: no point matches it as a number, so the folders are read
            assert row["a.b_s"] == str(point["a.b_s"]) and found is None
        else:
            assert found["point"] == point
