"""The command line as a researcher uses it (issue 15): run identity under --set, finding
(--version, ls, table on a parent folder), compare, table contents, progress, figures,
simulate's files and the help texts. Real runs are short (120 s, 2 Monte Carlo runs, serial)."""

import csv
import io
import json
import os
import re
import shlex
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import PAPER_BASE, ROOT, SHORT_RUN, navbench, write_yaml
from navbench.cli.progress import counts_text, eta_text
from navbench.physics import earth
from navbench.pipeline import batch_file, runs
from navbench.report import figures, results

SHORT = {**SHORT_RUN, "name": "short", "monte_carlo": 2}
NOISE_A, NOISE_B = "beidou.pseudorange_noise_m=4", "beidou.pseudorange_noise_m=6"


@pytest.fixture(scope="module")
def two_variants(tmp_path_factory, env):
    """One config run twice with two --set variants (serial): (runs root, config, [proc A, proc B])."""
    root = tmp_path_factory.mktemp("cli")
    cfg = write_yaml(root / "short.yaml", SHORT)
    procs = [
        navbench("run", cfg, "--executor", "serial", "--out", root / "runs", "--set", s, env=env)
        for s in (NOISE_A, NOISE_B)
    ]
    for p in procs:
        assert p.returncode == 0, p.stderr
    return root / "runs", cfg, procs


def folder_of(runs_root: Path, override: str) -> Path:
    return runs.experiment_folder(runs_root, "short", [override])


def csv_table(folder: Path, env) -> list[dict]:
    proc = navbench("table", folder, "--format", "csv", env=env)
    assert proc.returncode == 0, proc.stderr
    return list(csv.DictReader(io.StringIO(proc.stdout)))


# 1 ------------------------------------------------------------------ overrides are identity


def test_two_set_variants_keep_both_results_and_tables_name_the_overrides(two_variants, env):
    root, _, _ = two_variants
    a, b = folder_of(root, NOISE_A), folder_of(root, NOISE_B)
    assert a != b and a.name.startswith("short+beidou-pseudorange-noise-m-4-")
    for folder, override in ((a, NOISE_A), (b, NOISE_B)):
        assert len(list(folder.glob("*/metrics.json"))) == 2
        assert json.loads((folder / "experiment.json").read_text())["overrides"] == [override]
        md = navbench("table", folder, env=env).stdout
        assert f"Overrides of every line (--set): {override}." in md
        assert csv_table(folder, env)[0]["overrides"] == override
    ma = json.loads((a / "short_r000" / "metrics.json").read_text())["metrics"]
    mb = json.loads((b / "short_r000" / "metrics.json").read_text())["metrics"]
    assert ma != mb  # both results kept, not one replaced by the other
    # the order of --set and a repeated monte_carlo do not change the identity
    assert runs.variant([NOISE_A, "seed=3"]) == runs.variant(["seed=3", NOISE_A, "monte_carlo=5"])
    assert runs.variant(["monte_carlo=5"]) == "" and runs.experiment_folder(root, "short") == root / "short"


# 2 ------------------------------------------------------------------ finding things


def test_version_help_alias_and_completion(env):
    from navbench import __version__

    assert navbench("--version", env=env).stdout.strip() == f"navbench {__version__}"
    short, long = navbench("-h", env=env), navbench("--help", env=env)
    assert short.returncode == 0 and short.stdout == long.stdout
    assert "--install-completion" in long.stdout and "ls" in long.stdout and "compare" in long.stdout


def test_ls_counts_done_failed_missing_and_table_on_a_parent_folder(two_variants, env, tmp_path):
    import shutil

    root, _, _ = two_variants
    copy = tmp_path / "runs"
    shutil.copytree(root, copy)
    b = folder_of(copy, NOISE_B)
    (b / "short_r001" / "metrics.json").unlink()  # one run failed: error.txt, no metrics.json
    (b / "short_r001" / "error.txt").write_text("boom\n")
    shutil.rmtree(folder_of(copy, NOISE_A) / "short_r001")  # one missing
    proc = navbench("ls", copy, env=env)
    assert proc.returncode == 0, proc.stderr
    lines = {
        ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[1:-1]]
        for ln in proc.stdout.splitlines()
        if ln.startswith("| short")
    }
    assert lines[folder_of(copy, NOISE_A).name][2:8] == [
        "1",
        "2",
        "1",
        "0",
        "1",
        "0",
    ]  # points, runs, done, failed, missing, stale
    assert lines[folder_of(copy, NOISE_B).name][2:8] == ["1", "2", "1", "1", "0", "0"]
    assert lines[folder_of(copy, NOISE_B).name][9] == NOISE_B and lines[folder_of(copy, NOISE_B).name][8].endswith("B")
    assert "2 experiment(s)" in proc.stdout
    parent = navbench("table", copy, env=env)
    assert parent.returncode == 2 and "a folder of experiments" in parent.stderr
    assert folder_of(copy, NOISE_A).name in parent.stderr and "Traceback" not in parent.stderr
    missing = navbench("table", tmp_path / "nope", env=env)
    assert missing.returncode == 2 and str(tmp_path / "nope") in missing.stderr and "Traceback" not in missing.stderr
    assert navbench("ls", tmp_path / "nope", env=env).returncode == 2


def test_lines_without_done_runs_are_named_and_verify_finds_the_runs_below_a_root(two_variants, env, tmp_path):
    """Nothing silently missing (issue 23, item 4): the table lists each line of the batch with
    runs not done, one without any as a line of its own ("0 of 2", no figures), and names them in
    a note; verify on the runs root checks every run below it, and refuses in one line a folder
    with none."""
    import shutil

    root, _, _ = two_variants
    a = shutil.copytree(folder_of(root, NOISE_A), tmp_path / "a")
    (a / "short_r001" / "metrics.json").unlink()  # one run of the line failed
    (a / "short_r001" / "error.txt").write_text("boom\n")
    manifest = json.loads((a / "experiment.json").read_text())  # a second row whose two runs failed
    manifest.update(rows=[None, "SINS/DVL"], runs=manifest["runs"] + ["sins-dvl_r000", "sins-dvl_r001"])
    (a / "experiment.json").write_text(json.dumps(manifest))
    for k in (0, 1):
        (a / f"sins-dvl_r00{k}").mkdir()
        (a / f"sins-dvl_r00{k}" / "error.txt").write_text("boom\n")
    for fmt, line in (("md", "| SINS/DVL | 0 of 2 |"), ("latex", "SINS/DVL & 0 of 2 &")):
        proc = navbench("table", a, "--format", fmt, env=env)
        assert proc.returncode == 0, proc.stderr
        assert "short: 1 of 2 done; SINS/DVL: 0 of 2 done." in proc.stdout, proc.stdout
        assert line in proc.stdout and ("| short | 1 of 2 |" in proc.stdout or fmt == "latex"), proc.stdout
    assert [(r["row"], r["runs"], r["position_mean_m"]) for r in csv_table(a, env)][1] == ("SINS/DVL", "0", "")
    assert [r["row"] for r in csv_table(a, env)] == ["short", "SINS/DVL"]
    (a / "short_r000" / "metrics.json").unlink()
    none = navbench("table", a, env=env)
    assert none.returncode == 2 and none.stderr.strip().endswith("no complete runs (0 of 4 done)"), none.stderr

    checked = navbench("verify", root, env=env)
    assert checked.returncode == 0 and checked.stderr.strip() == "4 run(s) checked, 0 damaged", checked.stderr
    (tmp_path / "empty" / "sub").mkdir(parents=True)
    empty = navbench("verify", tmp_path / "empty", env=env)
    assert empty.returncode == 2 and "no runs to verify" in empty.stderr and len(empty.stderr.splitlines()) == 1


# 3 ------------------------------------------------------------------ compare


def test_compare_numbers_are_the_difference_of_the_two_tables(two_variants, env, tmp_path):
    root, _, _ = two_variants
    a, b = folder_of(root, NOISE_A), folder_of(root, NOISE_B)
    proc = navbench("compare", a, b, "--format", "csv", env=env)
    assert proc.returncode == 0, proc.stderr
    rows = {r["metric"]: r for r in csv.DictReader(io.StringIO(proc.stdout))}
    ta, tb = csv_table(a, env)[0], csv_table(b, env)[0]
    for metric, col in (
        ("max_position_error_m", "position_mean_m"),
        ("max_north_error_m", "north_mean_m"),
        ("rmse_position_m", "rmse_mean_m"),
    ):
        assert float(rows[metric]["diff"]) == pytest.approx(float(tb[col]) - float(ta[col]), rel=1e-12, abs=1e-12)
        assert float(rows[metric]["a_mean"]) == float(ta[col])
    assert float(rows["max_position_error_m"]["b_std"]) == float(tb["position_std_m"])
    paired = [
        json.loads((f / f"short_r{k:03d}" / "metrics.json").read_text())["metrics"]["max_position_error_m"]
        for f in (a, b)
        for k in (0, 1)
    ]
    assert float(rows["max_position_error_m"]["paired_std"]) == pytest.approx(
        np.std(np.subtract(paired[2:], paired[:2]), ddof=1)
    )
    md = navbench("compare", f"{a}::short", f"{b}::short", env=env)
    assert md.returncode == 0 and "| short | max position (m) |" in md.stdout
    bad = navbench("compare", f"{a}::nope", b, env=env)
    assert bad.returncode == 2 and "no line 'nope'" in bad.stderr
    plot = navbench("plot", a, "--compare", b, "--out", tmp_path / "cmp", env=env)
    assert plot.returncode == 0, plot.stderr
    assert (tmp_path / "cmp" / "compare.png").stat().st_size > 10_000


# 4 ------------------------------------------------------------------ tables


def fake_runs(folder: Path, point_sets, runs_per_line=1, config=None) -> Path:
    """Complete-looking run folders (metrics.json, config.yaml) and a manifest."""
    rng, names = np.random.default_rng(3), []
    for point in point_sets:
        for k in range(runs_per_line):
            d = folder / f"{runs.point_slug(point) or 'row'}_r{k:03d}"
            d.mkdir(parents=True)
            names.append(d.name)
            (d / "config.yaml").write_text(json.dumps(config or {"metrics": {"eval_start_s": 900.0}}))
            m = {key: float(rng.uniform(1, 5)) for key in results.METRIC_KEYS}
            (d / "metrics.json").write_text(
                json.dumps(
                    {
                        "experiment": folder.name,
                        "row": "SINS/BD/DVL",
                        "run_index": k,
                        "point": point,
                        "metrics": m,
                        "diverged": False,
                        "files": {},
                    }
                )
            )
    (folder / "experiment.json").write_text(
        json.dumps(
            {
                "experiment": folder.name,
                "rows": ["SINS/BD/DVL"],
                "points": list(point_sets),
                "runs": names,
                "paper": None,
            }
        )
    )
    return folder


def test_sweep_columns_and_run_ids_carry_the_full_key_path(tmp_path, env):
    jobs = batch_file.load(ROOT / "configs" / "sweeps" / "intervals.yaml")
    ids = [t.folder.name for t in runs.plan(jobs, tmp_path)]
    assert len(set(ids)) == len(ids)
    assert "beidou-interval-s-0-5-dvl-interval-s-0-1-" in ids[0]  # both keys named apart
    assert runs.point_slug({"beidou.interval_s": 0.5}) != runs.point_slug({"dvl.interval_s": 0.5})
    assert (
        runs.point_slug({"initial_errors.phi_z_deg": 30.0})
        == "initial-errors-phi-z-deg-30-0-" + runs.point_slug({"initial_errors.phi_z_deg": 30.0})[-6:]
    )  # stable form: readable part + 6 hex digits
    folder = fake_runs(
        tmp_path / "sweep",
        [{"beidou.interval_s": 0.5, "dvl.interval_s": 0.1}, {"beidou.interval_s": 1.0, "dvl.interval_s": 0.5}],
    )
    header = next(csv.reader(io.StringIO(navbench("table", folder, "--format", "csv", env=env).stdout)))
    assert header[1:3] == ["beidou.interval_s", "dvl.interval_s"]
    md_head = next(ln for ln in navbench("table", folder, env=env).stdout.splitlines() if ln.startswith("| Row"))
    assert "| beidou.interval_s | dvl.interval_s |" in md_head


def test_one_run_std_is_a_dash_and_latex_fits_a_page(tmp_path, env):
    folder = fake_runs(tmp_path / "one", [{}], runs_per_line=1)
    md = navbench("table", folder, env=env).stdout
    line = next(ln for ln in md.splitlines() if ln.startswith("| SINS/BD/DVL"))
    assert " ± - |" in line and "± 0.0" not in line
    assert csv_table(folder, env)[0]["position_std_m"] == ""
    short = navbench("table", folder, "--format", "latex", env=env).stdout
    full = navbench("table", folder, "--format", "latex", "--columns", "all", env=env).stdout
    head = [next(ln for ln in tex.splitlines() if ln.startswith("Row & ")) for tex in (short, full)]
    assert r"\toprule" in short and r"\resizebox" in short and "mean abs" not in head[0] and "RMSE" not in head[0]
    assert "mean abs" in head[1] and "RMSE" in head[1]
    assert navbench("table", folder, "--columns", "some", env=env).returncode == 2


def test_paper_values_only_for_the_papers_duration_and_window(tmp_path, env):
    paper = {
        "table": "Table 2",
        "figure": "Figure 5",
        "note": "",
        "rows": {"SINS/BD/DVL": {"north": -118.6, "east": -98.7, "position": 109.1}},
    }
    for name, cfg, shown in (
        ("paper", {"duration_s": 10800.0, "metrics": {"eval_start_s": 900.0}}, True),
        ("smoke", {"duration_s": 1200.0, "metrics": {"eval_start_s": 900.0}}, False),
    ):
        folder = fake_runs(tmp_path / name, [{}], runs_per_line=2, config=cfg)
        m = json.loads((folder / "experiment.json").read_text())
        (folder / "experiment.json").write_text(json.dumps({**m, "paper": paper}))
        md = navbench("table", folder, env=env).stdout
        assert ("North paper" in md) == shown
        assert ("The paper's figures are left out" in md) != shown
        if not shown:
            assert "duration_s = 1200 s, not 10800 s" in md


def test_validate_prints_the_resolved_defaults(env):
    proc = navbench("validate", ROOT / "configs" / "paper" / "table3.yaml", env=env)
    assert proc.returncode == 0, proc.stderr
    resolved = next(ln for ln in proc.stdout.splitlines() if ln.startswith("# resolved:"))
    tick = float(batch_file.load(ROOT / "configs" / "paper" / "table3.yaml")[0].exp.fusion_tick())
    assert "fusion.rule: paper_exact" in resolved and f"fusion.tick_s: {tick:g} (the GCD tick" in resolved


def test_a_diverged_run_reads_cleanly_no_warning_and_large_figures_as_bounds(tmp_path, env):
    """Diverged runs read cleanly (issue 23, item 8): fusion.rule paper collapses its covariance
    (configs/sweeps/fusion_rule.yaml, here before t = 500 s) and its NEES overflows: no numpy
    warning on stderr from the run, table or compare, and no figure of more than 7 digits; a
    figure beyond +-1e6 (here the run's errors and NEES set to 1e300 and inf) as '> 1e6'."""
    cfg = write_yaml(
        tmp_path / "div.yaml",
        {**SHORT, "name": "div", "duration_s": 600.0, "monte_carlo": 1, "fusion": {"rule": "paper"}},
    )
    folder = tmp_path / "runs" / "div"
    ran = navbench("run", cfg, "--executor", "serial", "--out", tmp_path / "runs", env=env)
    assert ran.returncode == 0 and json.loads((folder / "div_r000" / "metrics.json").read_text())["diverged"]
    big = shutil.copytree(folder, tmp_path / "big")
    marker = big / "div_r000" / "metrics.json"
    m = json.loads(marker.read_text())
    m["metrics"].update(max_north_error_m=-3e300, max_position_error_m=float("inf"), mean_nees_17=1e300)
    marker.write_text(json.dumps(m))
    procs = {
        "run": ran,
        "table": navbench("table", folder, "--consistency", env=env),
        "big": navbench("table", big, "--consistency", env=env),
        "big latex": navbench("table", big, "--format", "latex", env=env),
        "compare": navbench("compare", big, folder, env=env),
    }
    for name, proc in procs.items():
        assert proc.returncode == 0 and "Warning" not in proc.stderr, (name, proc.stderr)
        assert not re.search(r"\d{8}", proc.stdout), (name, proc.stdout)
    div = next(ln for ln in procs["big"].stdout.splitlines() if ln.startswith("| div"))
    assert "| < -1e6 ± - | > 1e6 | < -1e6 |" in div and "| > 1e6 ± - | > 1e6 |" in div, div
    assert "mean_nees_17 outside its 95 % band" in procs["big"].stdout and "(mean > 1e6)" in procs["big"].stdout
    assert "$< -1e6 \\pm -$" in procs["big latex"].stdout
    north = next(ln for ln in procs["compare"].stdout.splitlines() if "| max north (m)" in ln)
    assert north.startswith("| div") and "| < -1e6 ± - |" in north, north
    assert "| > 1e6 ± - |" in procs["compare"].stdout


# 5 ------------------------------------------------------------------ progress


def test_a_complete_rerun_says_nothing_to_do(two_variants, env):
    root, cfg, procs = two_variants
    assert "2 runs: 0 already complete" in procs[0].stderr and "runs 2/2 finished: 2 ok, 0 failed" in procs[0].stderr
    again = navbench("run", cfg, "--executor", "serial", "--out", root, "--set", NOISE_A, env=env)
    assert again.returncode == 0 and "nothing to do: 2 runs complete" in again.stderr
    assert "0/0" not in again.stderr and "ETA -:--:--" not in again.stderr


def test_progress_counts_and_eta_read_right():
    assert counts_text(6, 0, 0, 6) == "runs 6/6 finished: 6 ok, 0 failed; 0 running"
    assert eta_text(20.0, 2, 10) == "0:01:20"  # 8 runs left at 10 s each, not a few seconds
    assert eta_text(5.0, 0, 10) == "-:--:--" and eta_text(9.0, 3, 3) == "0:00:00"


def test_a_no_op_make_paper_keeps_its_timing_file(tmp_path):
    paper = tmp_path / "paper"
    (paper / "t" / "r").mkdir(parents=True)
    (paper / "t" / "r" / "metrics.json").write_text("{}")
    old = time.time() - 100
    os.utime(paper / "t" / "r" / "metrics.json", (old, old))
    (paper / ".started").write_text(str(time.time()))
    (paper / "make_paper.json").write_text('{"wall_s": 322.0}')
    make = ["make", "-s", "-C", str(ROOT), "paper-timing", f"PAPER={paper}"]
    kept = subprocess.run(make, capture_output=True, text=True)
    assert kept.returncode == 0 and "kept" in kept.stdout, kept.stderr
    assert json.loads((paper / "make_paper.json").read_text()) == {"wall_s": 322.0}
    (paper / "t" / "r" / "metrics.json").write_text("{}")  # a run done after the start
    os.utime(paper / "t" / "r" / "metrics.json", (time.time() + 1, time.time() + 1))
    assert subprocess.run(make, capture_output=True, text=True).returncode == 0
    assert set(json.loads((paper / "make_paper.json").read_text())) == {"wall_s", "date"}


# 6 ------------------------------------------------------------------ figures


def _series(n, scale, rng, t):
    return [
        {
            "t_s": t,
            "north_error_m": scale * rng.normal(size=len(t)),
            "east_error_m": scale * rng.normal(size=len(t)),
            "position_error_m": scale * (1 + rng.uniform(size=len(t))),
        }
        for _ in range(n)
    ]


def test_error_figure_panels_difference_and_readable_large_errors(tmp_path):
    import matplotlib.pyplot as plt

    rng, t = np.random.default_rng(0), np.arange(0.0, 10800.0, 1.0)
    fig = figures.error_figure([("EKF", _series(10, 2.0, rng, t)), ("CKF", _series(10, 2.1, rng, t))], 900.0)
    tags = [txt.get_text() for ax in fig.axes for txt in ax.texts]
    assert tags == ["(a) north", "(b) east", "(c) position", "(d) difference"]
    assert "CKF - EKF" in fig.axes[3].get_legend().get_texts()[0].get_text()
    paths = figures.save_figure(fig, tmp_path / "errors")
    assert Path(paths[1]).stat().st_size < 1_000_000  # dense bands rasterised (bench: 6.2 MB before, 0.7 MB after)
    fig = figures.error_figure(
        [
            ("SINS/BD", _series(3, 2.0, rng, t)),
            ("SINS/DVL", _series(3, 200.0, rng, t)),
            ("SINS/BD/DVL", _series(3, 1.9, rng, t)),
        ],
        900.0,
    )
    fig.canvas.draw()
    labels = [lab.get_text() for ax in fig.axes[:3] for lab in ax.get_yticklabels()]
    assert labels and not any("^" in lab or "$" in lab for lab in labels), labels
    assert len(fig.axes) == 3  # three rows: no difference panel
    plt.close("all")


# 7 ------------------------------------------------------------------ simulate


def test_simulate_csv_floats_round_trip_and_satellites_give_the_pseudo_range(tmp_path, env):
    out = tmp_path / "sim"
    args = [
        "simulate",
        PAPER_BASE,
        "--out",
        out,
        "--set",
        "duration_s=60",
        "--set",
        "metrics.eval_start_s=0",
        "--set",
        "beidou.pseudorange_noise_m=0",
        "--set",
        "beidou.clock.bias_m=0",
        "--set",
        "beidou.clock.drift_mps=0",
        "--set",
        "beidou.clock.drift_sigma_mps=0",
    ]
    proc = navbench(*args, env=env)
    assert proc.returncode == 0, proc.stderr
    text = (out / "imu.csv").read_text().splitlines()
    assert all(len(x) <= 25 for x in text[1].split(","))  # shortest repr, e.g. 0.01 not 0.01000000000000000021
    assert text[1].split(",")[0] == "0.01"
    for line in text[1:200]:
        assert all(repr(float(x)) == x for x in line.split(","))  # the written text is the float's round-trip repr
    head = (out / "beidou.csv").read_text().splitlines()[0].split(",")
    bd = np.loadtxt(out / "beidou.csv", delimiter=",", skiprows=1)
    truth = np.loadtxt(out / "truth.csv", delimiter=",", skiprows=1)
    assert head[-6:] == ["sat_3_x_m", "sat_3_y_m", "sat_3_z_m", "sat_3_vx_mps", "sat_3_vy_mps", "sat_3_vz_mps"]
    at = np.searchsorted(truth[:, 0], bd[:, 0])
    assert np.allclose(truth[at, 0], bd[:, 0])
    rx = np.asarray(earth.geodetic_to_ecef(np.deg2rad(truth[at, 1]), np.deg2rad(truth[at, 2]), truth[at, 3]))
    for i in range(4):
        sat = bd[:, [head.index(f"sat_{i}_{c}") for c in ("x_m", "y_m", "z_m")]]
        rho = bd[:, head.index(f"rho_{i}_m")]
        assert np.max(np.abs(np.linalg.norm(sat - rx, axis=1) - rho)) < 1e-3
        vel = bd[:, [head.index(f"sat_{i}_{c}") for c in ("vx_mps", "vy_mps", "vz_mps")]]
        central = (sat[2:] - sat[:-2]) / (bd[2:, 0] - bd[:-2, 0])[:, None]  # the velocity is the position's rate
        assert np.max(np.abs(central - vel[1:-1])) < 0.1
    other = navbench(
        "simulate",
        PAPER_BASE,
        "--out",
        tmp_path / "k3",
        "--set",
        "duration_s=60",
        "--set",
        "metrics.eval_start_s=0",
        "--run-index",
        "3",
        env=env,
    )
    assert other.returncode == 0, other.stderr
    base = navbench(
        "simulate",
        PAPER_BASE,
        "--out",
        tmp_path / "k0",
        "--set",
        "duration_s=60",
        "--set",
        "metrics.eval_start_s=0",
        env=env,
    )
    assert base.returncode == 0
    assert (tmp_path / "k3" / "imu.csv").read_text() != (tmp_path / "k0" / "imu.csv").read_text()
    assert navbench("simulate", PAPER_BASE, "--out", tmp_path / "x", "--run-index", "-1", env=env).returncode == 2


def test_the_ensemble_table_of_an_experiment_without_rows(two_variants, env):
    """Its one line is the experiment's, as in the main table (ensemble_md matched the runs' empty
    row against the line's name, found no run and raised a TypeError)."""
    proc = navbench("table", folder_of(two_variants[0], NOISE_A), "--consistency", env=env)
    assert proc.returncode == 0, proc.stderr
    assert "| short | 2 |" in proc.stdout.split("**Ensemble consistency")[1], proc.stdout


# 9 ------------------------------------------------------------------ an instant command line


def test_the_commands_that_run_nothing_work_without_jax(two_variants, no_jax, tmp_path):
    """Issue 22 item 4: --version, -h, validate, ls, prune, table, compare, verify and plot import no JAX."""
    root, cfg, _ = two_variants
    a, b = folder_of(root, NOISE_A), folder_of(root, NOISE_B)
    table2 = ROOT / "configs" / "paper" / "table2.yaml"
    for args in (
        ["--version"],
        ["-h"],
        ["validate", table2],
        ["validate", cfg, "--set", NOISE_A],
        ["ls", root],
        ["prune", root],
        ["table", a, "--consistency"],
        ["compare", a, b],
        ["compare", a, b, "--strata", "initial_errors.phi_z_deg=10,30"],
        ["verify", root],
        ["plot", a, "--consistency", "--out", tmp_path / "figures"],
        ["plot", a, "--compare", b, "--out", tmp_path / "compared"],
    ):
        proc = navbench(*args, env=no_jax)
        assert proc.returncode == 0 and "unimportable" not in proc.stderr, (args, proc.stderr)
    masked = navbench("validate", table2, "--set", "beidou.elevation_mask_deg=80", env=no_jax)  # the mask check too
    assert masked.returncode == 2 and masked.stderr.startswith(f"error: {table2}: beidou.satellites.0: "), masked.stderr
    # the shadow hides JAX: a command that simulates needs it
    sim = navbench("simulate", cfg, "--out", tmp_path / "sim", env=no_jax)
    assert sim.returncode != 0 and "jax: made unimportable by the test" in sim.stderr


# 8 ------------------------------------------------------------------ docs and help


def test_every_command_help_has_an_example_and_plain_metavars(env):
    for cmd in ("validate", "run", "table", "plot", "simulate", "view", "ls", "prune", "compare", "verify"):
        proc = navbench(cmd, "-h", env=env)
        assert proc.returncode == 0 and "Example: navbench" in proc.stdout, cmd
        assert "<list[str]>" not in proc.stdout and "{cfg}" not in proc.stdout, cmd
    assert "KEY=VALUE" in navbench("run", "-h", env=env).stdout
    assert "CONFIG" in navbench("validate", "-h", env=env).stdout


def readme_commands():
    """The navbench command lines of README.md (its sh blocks and `navbench ...` in the text), as
    words: comments and the [ ] of optional parts left out, `a; b` as two lines."""
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```sh\n(.*?)```", text, re.S)
    spans = [
        s.replace("\n", " ")
        for s in re.findall(r"(?<!`)`(navbench [^`]+)`", re.sub(r"```.*?```", "", text, flags=re.S))
    ]
    for line in [line for b in blocks for line in b.splitlines()] + spans:
        for part in line.split(";"):
            words = shlex.split(part.replace("[", " ").replace("]", " "), comments=True)
            if words[:1] == ["navbench"]:
                yield words[1:]


def test_every_readme_command_exists_and_its_configs_validate():
    """Each navbench line of README.md names a command and options it has and files of the
    repository that exist, and the run, simulate and validate lines over the repository's configs
    resolve with their --set values (what a reader types first: a renamed key or file fails here)."""
    from typer.main import get_command
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    app = get_command(cli.app)
    validated = 0
    for words in (w for w in readme_commands() if not w[0].isupper()):  # navbench COMMAND -h
        cmd = app if words[0].startswith("-") else app.commands.get(words[0])
        assert cmd is not None, f"README: navbench {words[0]}: no such command"
        if hasattr(cmd, "commands") and cmd is not app:  # a group (navbench import ros2 ...): its sub-command
            cmd = cmd.commands.get(words[1])
            assert cmd is not None, f"README: navbench {' '.join(words[:2])}: no such command"
        opts = {o for p in cmd.params for o in p.opts + p.secondary_opts} | {"-h", "--help"}
        for w in words:
            assert not w.startswith("-") or w.split("=")[0] in opts, f"README: navbench {' '.join(words)}: {w}?"
        paths = [m for w in words if w.startswith(("configs/", "tests/")) for m in sorted(ROOT.glob(w))]
        assert len(paths) >= sum(w.startswith(("configs/", "tests/")) for w in words), (
            f"README: {words}: a missing file"
        )
        sets = [v for flag, v in zip(words, words[1:]) if flag == "--set"]
        for cfg in (p for p in paths if p.suffix == ".yaml") if words[0] in ("run", "simulate", "validate") else ():
            res = CliRunner().invoke(cli.app, ["validate", str(cfg), *[a for s in sets for a in ("--set", s)]])
            assert res.exit_code == 0, (words, res.output)
            validated += 1
    assert validated >= 12, validated  # the parse found the examples (12 today)


def test_the_docs_cite_docs_model_md_not_a_missing_file():
    texts = [p.read_text() for p in [*ROOT.glob("navbench/**/*.py"), *ROOT.glob("docs/*.md"), ROOT / "README.md"]]
    assert not any("MODEL.md" in t for t in texts)
    readme = (ROOT / "README.md").read_text()
    assert "--set duration_s=1200 --set monte_carlo=2" in readme and "log.mcap=false" in readme
    assert "runs/paper/<experiment>" in readme and "navbench ls" in readme
