"""The experiment pipeline: sweep/row/Monte Carlo expansion, run ids, executors, resume after a
killed worker and an interrupt, failed runs, and the table formats.

Runs are short (120-600 s of the paper's scenario, scored from t = 0) and share one filter
structure, so each process compiles the fusion loop once (from a session JAX cache after the first).
"""

import csv
import io
import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from helpers import SHORT_RUN, navbench, write_yaml
from navbench import config
from navbench.pipeline import batch_file, runs
from navbench.report import results, tables

SHORT = SHORT_RUN


def short_config(path: Path, name: str, **keys) -> Path:
    return write_yaml(path / f"{name}.yaml", {**SHORT, "name": name, **keys})


def metrics_of(folder: Path) -> dict:
    return {p.parent.name: json.loads(p.read_text()) for p in sorted(folder.glob("*/metrics.json"))}


# ----------------------------------------------------------------------------- expansion


def test_rows_sweep_and_monte_carlo_expand_to_stable_run_ids(base_raw, tmp_path):
    raw = {
        **base_raw,
        "name": "exp",
        "monte_carlo": 2,
        "rows": [{"name": "EKF", "filter": {"kind": "ekf"}}, {"name": "CKF", "filter": {"kind": "ckf"}}],
        "sweep": {
            "grid": {"initial_errors.phi_z_deg": [1.0, 5.0, 30.0]},
            "zip": {"beidou.interval_s": [0.5, 1.0], "dvl.interval_s": [0.1, 0.2]},
        },
    }
    jobs = batch_file.expand(raw, "exp.yaml")
    assert len(jobs) == 2 * 3 * 2
    assert [job.exp.row for job in jobs] == ["EKF"] * 6 + ["CKF"] * 6
    for exp, point, *_ in jobs:  # every point's values are in the experiment it stands for
        assert exp.initial_errors.phi_z_deg == point["initial_errors.phi_z_deg"]
        assert (exp.beidou.interval_s, exp.dvl.interval_s) == (point["beidou.interval_s"], point["dvl.interval_s"])
        assert exp.filter.kind == exp.row.lower()
    assert {(p["beidou.interval_s"], p["dvl.interval_s"]) for _, p, *_ in jobs} == {(0.5, 0.1), (1.0, 0.2)}  # zipped

    tasks = runs.plan(jobs, tmp_path)
    ids = [t.folder.name for t in tasks]
    assert len(tasks) == 24 and len(set(ids)) == 24
    assert all(t.folder.parent == tmp_path / "exp" for t in tasks)
    assert ids == [t.folder.name for t in runs.plan(batch_file.expand(raw, "exp.yaml"), tmp_path)]  # stable
    assert ids[0].startswith("ekf_") and ids[0].endswith("_r000") and ids[1].endswith("_r001")
    assert "phi-z-deg-1-0" in ids[0]
    # a run id depends on its row, point and index only, not on the other points of the sweep
    raw2 = {
        **raw,
        "sweep": {
            "grid": {"initial_errors.phi_z_deg": [30.0]},
            "zip": {"beidou.interval_s": [1.0], "dvl.interval_s": [0.2]},
        },
    }
    ids2 = {t.folder.name for t in runs.plan(batch_file.expand(raw2, "exp.yaml"), tmp_path)}
    assert ids2 < set(ids)
    # no sweep, no rows: one experiment, <name>_r<k>
    plain = runs.plan(batch_file.expand({**base_raw, "name": "plain", "monte_carlo": 3}, "plain.yaml"), tmp_path)
    assert [t.folder.name for t in plain] == ["plain_r000", "plain_r001", "plain_r002"]


def test_bad_sweeps_are_one_line_config_errors(base_raw, tmp_path, env):
    bad = {**base_raw, "name": "x", "sweep": {"zip": {"beidou.interval_s": [0.5, 1.0], "dvl.interval_s": [0.1]}}}
    with pytest.raises(config.ConfigError, match=r"x.yaml: sweep.zip: lists must have one length"):
        batch_file.expand(bad, "x.yaml")
    with pytest.raises(config.ConfigError, match=r"sweep.grid.monte_carlo: cannot be swept"):
        batch_file.expand({**base_raw, "sweep": {"grid": {"monte_carlo": [1, 2]}}}, "x.yaml")
    with pytest.raises(config.ConfigError, match=r"sweep point filter.knd=ekf: filter.knd: unknown key"):
        batch_file.expand({**base_raw, "sweep": {"grid": {"filter.knd": ["ekf"]}}}, "x.yaml")
    proc = navbench("run", write_yaml(tmp_path / "bad.yaml", bad), "--out", tmp_path, env=env)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
    assert "sweep.zip" in proc.stderr


def test_batch_keys_in_a_row_and_too_many_runs_are_refused(base_raw, tmp_path, monkeypatch):
    for key, value in (("monte_carlo", 2), ("sweep", {"grid": {"beidou.latency_s": [0.0, 0.5]}})):
        raw = {**base_raw, "name": "x", "rows": [{"name": "A", key: value}]}
        with pytest.raises(config.ConfigError, match=rf"^x.yaml: rows.0.{key}: ") as err:
            batch_file.expand(raw, "x.yaml")
        assert "\n" not in str(err.value)
    # more than batch_file.MAX_RUNS runs: refused when the file is read, before any run is planned
    huge = {**base_raw, "name": "x", "monte_carlo": 2_000_000}
    assert huge["monte_carlo"] > batch_file.MAX_RUNS
    many = {
        **base_raw,
        "name": "x",
        "monte_carlo": batch_file.MAX_RUNS // 2 + 1,
        "rows": [{"name": "A"}, {"name": "B"}],
    }
    for raw in (huge, many):
        with pytest.raises(config.ConfigError, match=r"^x.yaml: monte_carlo: ") as err:
            batch_file.expand(raw, "x.yaml")
        assert "\n" not in str(err.value)

    from typer.testing import CliRunner

    from navbench.cli import main as cli

    def no_plan(*args, **kwargs):
        raise AssertionError("planned")

    monkeypatch.setattr(runs, "plan", no_plan)
    res = CliRunner().invoke(
        cli.app, ["run", str(write_yaml(tmp_path / "x.yaml", huge)), "--out", str(tmp_path / "runs")]
    )
    assert res.exit_code == 2 and res.output.count("\n") == 1 and "monte_carlo" in res.output, res.output
    assert not (tmp_path / "runs").exists()


def test_validate_prints_the_run_count(tmp_path, env):
    cfg = short_config(
        tmp_path,
        "count",
        monte_carlo=4,
        rows=[{"name": "A"}, {"name": "B"}],
        sweep={"grid": {"beidou.latency_s": [0.0, 0.5, 1.0]}},
    )
    proc = navbench("validate", cfg, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "# 24 runs = 2 row(s) x 3 sweep point(s) x 4 Monte Carlo run(s)"


# ----------------------------------------------------------------------------- executors


def test_local_cluster_gives_the_serial_numbers_and_reruns_skip(tmp_path, env):
    cfg = short_config(tmp_path, "same", monte_carlo=3, sweep={"grid": {"beidou.latency_s": [0.0, 0.5]}})
    serial = navbench("run", cfg, "--executor", "serial", "--out", tmp_path / "serial", env=env)
    assert serial.returncode == 0, serial.stderr
    cluster = navbench("run", cfg, "--workers", "2", "--out", tmp_path / "cluster", env=env)
    assert cluster.returncode == 0, cluster.stderr
    a, b = metrics_of(tmp_path / "serial" / "same"), metrics_of(tmp_path / "cluster" / "same")
    assert len(a) == 6 and a.keys() == b.keys()
    for run in a:
        assert a[run]["metrics"] == b[run]["metrics"], run  # bit for bit
        assert a[run]["cases"] == b[run]["cases"]
    # the table is printed at the end: one line per sweep point, 3 runs each
    lines = [ln for ln in cluster.stdout.splitlines() if ln.startswith("| SINS") or ln.startswith("| same")]
    assert len(lines) == 2 and all(ln.split("|")[3].strip() == "3" for ln in lines), cluster.stdout
    again = navbench("run", cfg, "--executor", "serial", "--out", tmp_path / "serial", env=env)
    assert again.returncode == 0 and "6 already complete" in again.stderr and "0 done" in again.stderr
    # a changed config is not complete: the runs are done again
    changed = navbench(
        "run",
        cfg,
        "--executor",
        "serial",
        "--out",
        tmp_path / "serial",
        "--set",
        "beidou.pseudorange_noise_m=6",
        "--set",
        "monte_carlo=1",
        env=env,
    )
    assert changed.returncode == 0 and "2 done" in changed.stderr, changed.stderr
    # metrics beyond position (issue 20 item 9) in metrics.json, the results table and `table --columns`
    beyond = (
        "cep50_m",
        "cep95_m",
        "max_velocity_error_mps",
        "rmse_velocity_mps",
        "max_heading_error_deg",
        "rmse_heading_deg",
        "final_error_gyro_drift_z_radps",
        "final_error_dvl_scale_factor",
        "final_error_clock_bias_m",
    )
    assert all(np.isfinite(m["metrics"][k]) for m in a.values() for k in beyond)
    head = (tmp_path / "cluster" / "same" / "results.csv").read_text().splitlines()[0].split(",")
    assert set(beyond) <= set(head)
    table = navbench(
        "table", tmp_path / "cluster" / "same", "--format", "csv", "--columns", "cep95_m,rmse_heading_deg", env=env
    )
    assert table.returncode == 0 and "cep95_m_mean" in table.stdout.splitlines()[0], table.stderr
    plot = navbench("plot", tmp_path / "cluster" / "same", env=env)
    assert plot.returncode == 0, plot.stderr
    for stem in ("track", "errors", "sweep"):
        for ext in ("png", "svg"):
            assert (tmp_path / "cluster" / "same" / "figures" / f"{stem}.{ext}").stat().st_size > 5000


def test_an_edited_config_keeps_the_earlier_runs_which_ls_and_prune_call_stale(tmp_path):
    """Issue 23 item 1: rerunning an edited file never replaces its results. The earlier runs are
    renamed <run-id>@<config key> (the same files: inode kept) beside the new ones, the table
    reads the current config's runs, ls counts the others as stale and prune lists them (removes
    them with --yes); editing the file back brings the earlier runs back without redoing them,
    over a failed run of the edit too."""
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    def invoke(*args):
        return CliRunner().invoke(cli.app, [str(a) for a in args])

    keys = {"duration_s": 60.0, "monte_carlo": 2, "log": {"mcap": False, "rerun": False}}
    cfg, out = short_config(tmp_path, "edit", **keys), tmp_path / "runs"
    folder = out / "edit"
    assert invoke("run", cfg, "--executor", "serial", "--out", out).exit_code == 0
    first = metrics_of(folder)
    inodes = {name: (folder / name / "metrics.json").stat().st_ino for name in first}
    short_config(tmp_path, "edit", **keys, beidou={"pseudorange_noise_m": 6.0})  # the file edited
    edited = invoke("run", cfg, "--executor", "serial", "--out", out)
    assert edited.exit_code == 0 and "2 done, 0 already complete" in edited.stderr, edited.stderr
    after = metrics_of(folder)
    kept = {f"{name}@{m['config_key']}": m for name, m in first.items()}
    assert set(after) == set(first) | set(kept)
    for name, m in kept.items():  # the earlier runs, untouched
        assert after[name] == m and (folder / name / "metrics.json").stat().st_ino == inodes[name.split("@")[0]]
    assert all(after[name]["metrics"] != first[name]["metrics"] for name in first)
    csv_rows = list(csv.DictReader(io.StringIO(invoke("table", folder, "--format", "csv").stdout)))
    assert [int(r["runs"]) for r in csv_rows] == [2]  # the current config's runs only
    assert float(csv_rows[0]["position_mean_m"]) == np.mean(
        [after[n]["metrics"]["max_position_error_m"] for n in first]
    )
    ls = invoke("ls", out)
    assert ls.exit_code == 0 and "| edit | - | 1 | 2 | 2 | 0 | 0 | 2 |" in ls.stdout and "2 stale run(s)" in ls.stdout
    dry = invoke("prune", out, "--dry-run")
    assert (
        dry.exit_code == 0
        and [ln.split(": ")[1] for ln in dry.stdout.splitlines()[:-1]] == [str(folder / name) for name in sorted(kept)]
        and (folder / sorted(kept)[0]).is_dir()
    ), dry.stdout

    (folder / "edit_r000" / "metrics.json").unlink()  # as if the edit's run 0 had failed: no result there
    (folder / "edit_r000" / "error.txt").write_text("boom\n")
    short_config(tmp_path, "edit", **keys)  # edited back: the earlier runs come back, nothing is redone
    back = invoke("run", cfg, "--executor", "serial", "--out", out)
    assert back.exit_code == 0 and "0 done, 2 already complete" in back.stderr, back.stderr
    assert {name: m for name, m in metrics_of(folder).items() if "@" not in name} == first
    removed = invoke("prune", out, "--yes")  # the edit's run 1 (its run 0 failed)
    assert removed.exit_code == 0 and removed.stdout.count("removed: ") == 1, removed.stdout
    assert set(metrics_of(folder)) == set(first) and "0 stale run(s)" in invoke("prune", out).stdout
    assert invoke("verify", out).stderr.strip() == "2 run(s) checked, 0 damaged"


def test_a_run_that_raises_is_recorded_and_the_others_finish(tmp_path, monkeypatch):
    # a run that raises at run time: the fusion of row 'blocked' is made to raise (a bad config,
    # e.g. a masked satellite, is refused before any run: tests/test_validation.py; a run that
    # cannot be written: tests/test_faults.py)
    from typer.testing import CliRunner

    from navbench.cli import main as cli
    from navbench.pipeline import execute

    cfg = short_config(
        tmp_path,
        "fails",
        monte_carlo=2,
        rows=[{"name": "good"}, {"name": "blocked", "beidou": {"pseudorange_noise_m": 6.0}}],
    )
    real = execute.run_experiment

    def fusion(exp, *args, **kwargs):
        if exp.row == "blocked":
            raise FloatingPointError("the fusion of row blocked failed")
        return real(exp, *args, **kwargs)

    monkeypatch.setattr(execute, "run_experiment", fusion)
    proc = CliRunner().invoke(cli.app, ["run", str(cfg), "--executor", "serial", "--out", str(tmp_path)])
    assert proc.exit_code == 1, proc.stderr
    for k in range(2):
        good, bad = tmp_path / "fails" / f"good_r00{k}", tmp_path / "fails" / f"blocked_r00{k}"
        assert (good / "metrics.json").is_file() and not (good / "error.txt").exists()
        assert not (bad / "metrics.json").exists()
        text = (bad / "error.txt").read_text()
        assert "Traceback" in text and "the fusion of row blocked failed" in text
        assert f"failed: fails/blocked_r00{k}: " in proc.stderr
    assert "2 done" in proc.stderr and "2 failed" in proc.stderr
    assert "| good | 2 |" in proc.stdout  # the table of what completed


def _children(pid):
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def test_resume_after_a_killed_worker_and_an_interrupt(tmp_path, env):
    n = 12
    cfg = short_config(tmp_path, "resume", duration_s=600.0, monte_carlo=n)
    out = tmp_path / "runs"
    folder = out / "resume"
    log = open(tmp_path / "driver.log", "w")
    driver = subprocess.Popen(
        [sys.executable, "-m", "navbench", "run", str(cfg), "--workers", "2", "--out", str(out)],
        stdout=log,
        stderr=subprocess.STDOUT,
        env=env,
    )
    started = []
    try:

        def wait_for(count, timeout=240):
            t0 = time.monotonic()
            while len(list(folder.glob("*/metrics.json"))) < count:
                assert driver.poll() is None, (tmp_path / "driver.log").read_text()
                assert time.monotonic() - t0 < timeout, "the batch made no progress"
                time.sleep(0.05)

        wait_for(2)
        workers = [p for p in _children(driver.pid) if "spawn_main" in " ".join(p.cmdline())]
        started += workers
        assert len(workers) == 2, [p.cmdline() for p in _children(driver.pid)]
        workers[0].kill()  # SIGKILL one dask worker mid-run: its run is retried on a worker
        killed_at = len(list(folder.glob("*/metrics.json")))
        wait_for(killed_at + 2)
        started += [p for p in _children(driver.pid) if p not in started]
        driver.send_signal(signal.SIGINT)
        rc = driver.wait(timeout=120)
    finally:
        if driver.poll() is None:
            driver.kill()
        for p in started:  # worker processes of this test only
            if p.is_running():
                p.kill()
        log.close()
    assert rc == 130, (tmp_path / "driver.log").read_text()

    tasks = runs.plan(batch_file.load(cfg), out)
    complete = [t for t in tasks if runs.is_complete(t)]
    assert 4 <= len(complete) < n, "interrupted too late to test a resume"
    assert not [p for p in folder.rglob("*") if p.name.endswith(".tmp")], "a partial file was left behind"
    before = {}
    for t in tasks:
        files = {p.name for p in t.folder.iterdir()} if t.folder.exists() else set()
        if t in complete:
            assert json.loads((t.folder / "metrics.json").read_text())["run_index"] == t.run_index
            assert len(results.read_series(t.folder, ("t_s",))["t_s"]) == 600
            st = (t.folder / "metrics.json").stat()
            before[t.folder.name] = (st.st_ino, st.st_mtime_ns)
        else:
            assert "metrics.json" not in files
            if "series.npz" in files:  # a file is either absent or whole
                results.read_series(t.folder, ("t_s",))

    rerun = navbench("run", cfg, "--executor", "serial", "--out", out, env=env)  # resumes on any executor
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(complete)} already complete" in rerun.stderr and f"{n - len(complete)} done" in rerun.stderr
    assert all(runs.is_complete(t) for t in tasks)
    for name, (ino, mtime) in before.items():  # the complete runs were not done again
        st = (folder / name / "metrics.json").stat()
        assert (st.st_ino, st.st_mtime_ns) == (ino, mtime)
    assert not [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


# ----------------------------------------------------------------------------- tables

# The paper's printed Table 2, as the batch manifest carries it (the paper block of table2.yaml).
TABLE2_PAPER = {
    "table": "Table 2",
    "figure": "Figure 5",
    "note": None,
    "rows": {
        "SINS/BD": {"north": 275.1, "east": -183.4, "position": 219.8},
        "SINS/DVL": {"north": -314.5, "east": -185.9, "position": 202.3},
        "SINS/BD/DVL": {"north": -118.6, "east": -98.7, "position": 109.1},
    },
}


def _fake_runs(folder: Path, rng) -> dict:
    """Run folders of Table 2's rows with known metrics and a manifest with the paper block;
    returns row -> (n, 3) north/east/position."""
    values, runs = {}, []
    for row, sensors in (("SINS/BD", ["bd"]), ("SINS/DVL", ["dvl"]), ("SINS/BD/DVL", ["bd", "dvl"])):
        north = rng.normal(100.0, 40.0, 4)  # signs may differ across runs
        east = -np.abs(rng.normal(80.0, 10.0, 4))
        pos = np.hypot(north, east) + rng.uniform(0, 5, 4)
        values[row] = np.column_stack([north, east, pos])
        for k in range(4):
            d = folder / f"{row.lower().replace('/', '-')}_r{k:03d}"
            d.mkdir(parents=True)
            runs.append(d.name)
            ie = {"lat_deg": 0.0, "lon_deg": 0.0} if sensors == ["dvl"] else {"lat_deg": 0.5, "lon_deg": 0.5}
            (d / "config.yaml").write_text(
                json.dumps({"sensors": sensors, "initial_errors": ie, "metrics": {"eval_start_s": 900.0}})
            )
            m = {
                "max_north_error_m": north[k],
                "max_east_error_m": east[k],
                "max_position_error_m": pos[k],
                "rmse_position_m": pos[k] / 2,
                "final_position_error_m": 1.0,
                "mean_nees": 17.0,
            }
            (d / "metrics.json").write_text(
                json.dumps(
                    {
                        "experiment": "table2",
                        "row": row,
                        "run_index": k,
                        "point": {},
                        "metrics": m,
                        "diverged": k == 3 and row == "SINS/BD",
                    }
                )
            )
    (folder / "experiment.json").write_text(
        json.dumps({"experiment": "table2", "rows": list(values), "points": [{}], "runs": runs, "paper": TABLE2_PAPER})
    )
    return values


NUM = r"-?\d+(?:\.\d+)?"


def _numbers(cell: str) -> list[float]:
    return [float(x) for x in re.findall(NUM, cell)]


def test_table_formats_parse_back_to_the_same_numbers(tmp_path, env):
    folder = tmp_path / "table2"
    values = _fake_runs(folder, np.random.default_rng(7))
    paper = json.loads((folder / "experiment.json").read_text())["paper"]
    assert paper == TABLE2_PAPER
    groups = results.aggregate(results.load_results(folder), paper)
    csv_text = navbench("table", folder, "--format", "csv", env=env).stdout
    md = tables.format_table(groups, "md", paper=paper)
    tex = tables.format_table(groups, "latex", paper=paper)
    rows = list(csv.DictReader(io.StringIO(csv_text)))
    assert [r["row"] for r in sorted(rows, key=lambda r: r["row"])] == sorted(values)
    for r in rows:
        v = values[r["row"]]
        assert int(r["runs"]) == 4
        for i, name in enumerate(("north", "east")):
            assert float(r[f"{name}_mean_m"]) == pytest.approx(np.mean(v[:, i]), rel=1e-15)
            assert float(r[f"{name}_std_m"]) == pytest.approx(np.std(v[:, i], ddof=1), rel=1e-14)
            assert float(r[f"{name}_mean_abs_m"]) == pytest.approx(np.mean(np.abs(v[:, i])), rel=1e-15)
            assert float(r[f"{name}_worst_m"]) == v[np.argmax(np.abs(v[:, i])), i]
            assert float(r[f"paper_{name}_m"]) == paper["rows"][r["row"]][name]
        assert float(r["position_worst_m"]) == v[:, 2].max()
        assert float(r["paper_position_m"]) == paper["rows"][r["row"]]["position"]

    cols = [c for c, _ in tables.table_columns(groups)]
    expect = {r["row"]: [round(float(r[c]), 1) if c != "runs" else int(r[c]) for c in cols] for r in rows}
    md_lines = [ln for ln in md.splitlines() if ln.startswith("| SINS")]
    tex_lines = [ln for ln in tex.splitlines() if ln.startswith("SINS") and " & " in ln]
    assert len(md_lines) == len(tex_lines) == 3
    for md_line, tex_line in zip(md_lines, tex_lines):
        md_cells = [c.strip() for c in md_line.strip("|").split("|")]
        tex_cells = [c.strip() for c in tex_line.removesuffix(r"\\").split("&")]
        row = md_cells[0].replace(" †", "")
        assert tex_cells[0] == row
        md_nums = [x for c in md_cells[1:] for x in _numbers(c)]
        tex_nums = [x for c in tex_cells[1:] for x in _numbers(c)]
        assert md_nums == tex_nums == expect[row], row
    assert "starts from a position fix" in md and "not self-consistent" in md and "Diverged runs" in md
    assert r"\begin{tabular}" in tex and r"\pm" in tex
