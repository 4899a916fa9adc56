"""One results table per experiment (issue 14 item 4): runs/<experiment>/results.parquet and
results.csv, one row per run with every swept key as its own column, equal to the metrics.json
files; kept as runs complete, whole after a resume, with failed and reused runs, rebuilt when
missing or damaged; `navbench table` reads it while it is consistent with experiment.json.
Issue 23 items 2 and 3: every resolved config key and the run's provenance as columns, the
store's stamps apart, read with pandas as the README shows.

Real runs: 120 s of the paper's scenario, in-process (serial), one filter structure.
"""

import calendar
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import jax
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml
from typer.testing import CliRunner

import navbench
from helpers import ROOT, SHORT_RUN, write_yaml
from navbench.cli import main as cli
from navbench.pipeline import batch_file, execute, results_table, runs
from navbench.report import results

SHORT = {
    **SHORT_RUN,
    "log": {"mcap": False, "rerun": False},
    "monte_carlo": 2,
    "sweep": {"grid": {"initial_errors.phi_z_deg": [5.0, 30.0]}},
}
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
    cells = {
        "run_id": m["run_id"],
        "experiment": m["experiment"],
        "variant": None,
        "row": m["row"],
        "run_index": m["run_index"],
        "seed": m["seed"],
        "status": "done",
        "wall_s": m["wall_s"],
        "diverged": m["diverged"],
        "config_key": m["config_key"],
        "reused_from": m.get("reused_from"),
        **m["point"],
    }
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
    assert KEY in rows[0] and list(rows[0]).index(KEY) == 4  # after run_id, experiment, variant, row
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
    assert list(pd.read_parquet(rundir / results_table.TABLE)["run_id"]) == manifest["runs"]
    return rows


def test_results_table_follows_the_runs_resume_failures_and_reuse(tmp_path, monkeypatch):
    cfg, out = config(tmp_path, "tab"), tmp_path / "runs"
    rundir = out / "tab"
    tasks = runs.plan(batch_file.load(cfg), out)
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
        assert {k: m[k] for k in ("experiment", "row", "run_index", "seed", "point", "cases", "diverged")} == {
            k: r[k] for k in ("experiment", "row", "run_index", "seed", "point", "cases", "diverged")
        }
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
        assert [(r["run_id"], r["point"], r["metrics"]) for r in folders] == [
            (r["run_id"], r["point"], r["metrics"]) for r in tabled
        ]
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


@pytest.mark.parametrize(
    "values",
    [[1, 2.5], ["auto", 0.1], [True, 2.0], [[1, 2], None], [3, 2**63]],
    ids=["int-float", "str-float", "bool-float", "list-none", "int-beyond-int64"],
)
def test_swept_values_of_mixed_types_match_their_points(values):
    """A column of mixed types is kept (numbers as float, else text) and each row finds its point."""
    points = [{"a.b_s": v} for v in values]
    rows = [
        {
            "run_id": f"r{i}",
            "experiment": "e",
            "row": None,
            **p,
            "run_index": 0,
            "seed": 1,
            "status": "done",
            "error": None,
            "max_position_error_m": 1.0,
        }
        for i, p in enumerate(points)
    ]
    import pyarrow as pa

    table = pa.table(
        {c: results_table._arrow_column(c, [r.get(c) for r in rows]) for c in results_table.columns(rows, ["a.b_s"])}
    )
    for row, point in zip(table.to_pylist(), points):
        found = results_table.as_result(row, results_table.point_lookup(points))
        if values[-1] == 2**63:  # text, exact: no point matches it as a number, so the folders are read
            assert row["a.b_s"] == str(point["a.b_s"]) and found is None
        else:
            assert found["point"] == point


def _config_columns(config_yaml: str) -> dict:
    """config.<key path> of a run's config.yaml, written out independently of the writer: every
    mapping by key, lists of mappings by index, other lists as JSON text; name and row left out."""
    out = {}

    def walk(node, path):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{path}.{k}")
        elif isinstance(node, list) and node and isinstance(node[0], dict):
            for i, v in enumerate(node):
                walk(v, f"{path}.{i}")
        else:
            out[path] = json.dumps(node) if isinstance(node, list) else node

    for k, v in yaml.safe_load(config_yaml).items():
        if k not in ("name", "row"):
            walk(v, f"config.{k}")
    return out


def test_the_table_has_every_resolved_key_the_variant_and_no_bookkeeping_and_reads_with_pandas(tmp_path):
    """Issue 23 item 3: a column for every key of the resolved config (config.<full key path>),
    the experiment's variant, the store's stamps in the parquet file's metadata instead of among
    the results; pandas (a dependency) reads it, and the README's analysis works as written."""
    cfg, out = config(tmp_path, "full"), tmp_path / "runs"
    res = CliRunner().invoke(
        cli.app, ["run", str(cfg), "--executor", "serial", "--out", str(out), "--set", "beidou.pseudorange_noise_m=6"]
    )
    assert res.exit_code == 0, res.stderr
    [rundir] = out.iterdir()
    df = pd.read_parquet(rundir / results_table.TABLE)
    assert len(df) == 4 and set(df["experiment"]) == {"full"} and set(df["variant"]) == {rundir.name.split("+")[1]}
    for _, row in df.iterrows():
        want = _config_columns((rundir / row["run_id"] / "config.yaml").read_text())
        assert {c for c in df.columns if c.startswith("config.")} == set(want)
        for key, value in want.items():
            assert (row[key] is None or pd.isna(row[key])) if value is None else row[key] == value, key
    assert df["config.beidou.pseudorange_noise_m"].eq(6.0).all() and df["config.sensors"].eq('["bd", "dvl"]').all()
    assert (df["config.initial_errors.phi_z_deg"] == df[KEY]).all() and "config.trajectory.segments.0.end_s" in df
    stamps = ("metrics_json_mtime_ns", "metrics_json_inode", "files_size_bytes", "metrics_json_size_bytes")
    assert not [c for c in df.columns if c in stamps] and stamps[0] not in (rundir / results_table.CSV).read_text()
    meta = json.loads(pq.read_table(rundir / results_table.TABLE).schema.metadata[results_table.STAMPS_KEY])
    assert set(meta) == set(df["run_id"]) and all(set(stamps) == set(v) for v in meta.values())
    assert results.from_table(rundir, results.read_manifest(rundir)) is not None  # read back by its stamps

    readme = (ROOT / "README.md").read_text()
    code = readme.split("```python\n", 1)[1].split("```", 1)[0]
    assert (
        len(code.strip().splitlines()) == 4 and "runs/paper/table2/results.parquet" in code
    )  # import, read, group, plot
    code = code.replace("runs/paper/table2/results.parquet", str(rundir / results_table.TABLE))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0 and proc.stdout.split()[:3] == ["mean", "std", "max"], proc.stderr
    assert [p.suffix for p in tmp_path.glob("*.png")] == [".png"]


def test_every_run_records_its_provenance_apart_from_its_identity(tmp_path, monkeypatch):
    """Issue 23 item 2: metrics.json and the results table's rows carry navbench's version, the
    git commit of its checkout and whether it was dirty, the JAX, jaxlib and numpy versions, the
    CPU, the date, the executor and batch layout; outside a git checkout the commit is None with
    no git call. Provenance is no part of a run's identity: a rerun from another layout finds
    the runs complete."""
    from navbench.pipeline import provenance

    cfg, out = config(tmp_path, "prov"), tmp_path / "runs"
    assert run(cfg, out).exit_code == 0
    rundir = out / "prov"
    commit, dirty = None, None  # the suite run from an unpacked archive: no checkout
    if (ROOT / ".git").exists():

        def git(*a):
            return subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True, text=True, check=True).stdout

        commit, dirty = (
            git("rev-parse", "HEAD").strip(),
            bool(git("status", "--porcelain", "--untracked-files=no").strip()),
        )
    df = pd.read_parquet(rundir / results_table.TABLE)
    for run_id in df["run_id"]:
        p = json.loads((rundir / run_id / "metrics.json").read_text())["provenance"]
        assert p["navbench_version"] == navbench.__version__ and (p["git_commit"], p["git_dirty"]) == (commit, dirty)
        assert p["jax"] == jax.__version__ and p["numpy"] == np.__version__ and p["jaxlib"] and p["cpu"]
        assert (p["executor"], p["workers"], p["batch"], p["chunk_runs"], p["chunk_position"]) == ("serial", 1, 1, 1, 0)
        assert abs(time.time() - calendar.timegm(time.strptime(p["date_utc"], "%Y-%m-%dT%H:%M:%SZ"))) < 600
        row = df[df["run_id"] == run_id].iloc[0]
        assert all(pd.isna(row[f"provenance.{k}"]) if v is None else row[f"provenance.{k}"] == v for k, v in p.items())
    again = CliRunner().invoke(cli.app, ["run", str(cfg), "--out", str(out), "--executor", "serial", "--batch", "2"])
    assert again.exit_code == 0 and "0 done, 4 already complete" in again.stderr, again.stderr
    assert CliRunner().invoke(cli.app, ["verify", str(out)]).exit_code == 0

    def no_git(*args, **kwargs):
        raise AssertionError("git called outside a checkout")

    monkeypatch.setattr(subprocess, "run", no_git)
    assert provenance.git_state(tmp_path) == {"git_commit": None, "git_dirty": None}
