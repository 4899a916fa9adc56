"""Precedence of --set over a batch (issue 20 item 5): the file, then a row's keys, then a sweep
point's values, then the command line. A --set on a key that a row or a sweep point also sets
wins; where winning would make two rows or points one run, it is refused in one line naming
them and the file. Checked through `navbench validate` in-process (typer's CliRunner)."""

import json

import pytest
import yaml
from typer.testing import CliRunner

from helpers import PAPER_BASE, write_yaml
from navbench import config
from navbench.cli import main as cli
from navbench.config import Experiment
from navbench.pipeline import batch_file
from navbench.recordings import recording
from navbench.sensors import simulation

SHORT = {
    "extends": str(PAPER_BASE),
    "name": "prec",
    "duration_s": 120.0,
    "metrics": {"eval_start_s": 0.0, "record_interval_s": 1.0},
}

# Every key a row may set (the run keys of navbench.config.Experiment but its names): a key path
# in it, the row's value and the command line's (both valid on SHORT).
ROW_KEYS = {
    "duration_s": ("duration_s", 60.0, 90.0),
    "seed": ("seed", 1, 2),
    "earth": ("earth.g0_mps2", 9.8, 9.79),
    "trajectory": ("trajectory.start_lat_deg", 30.0, 40.0),
    "imu": ("imu.gyro_bias_deg_per_h", [0.02, 0.02, 0.02], [0.03, 0.03, 0.03]),
    "beidou": ("beidou.pseudorange_noise_m", 6.0, 7.0),
    "dvl": ("dvl.speed_noise_mps", 0.02, 0.03),
    "bdfix": ("bdfix.noise_m", 20.0, 30.0),
    "sensors": ("sensors", ["bd"], ["dvl"]),
    "initial_errors": ("initial_errors.phi_z_deg", 10.0, 20.0),
    "alignment": ("alignment.duration_s", 200.0, 250.0),
    "monte_carlo_draws": ("monte_carlo_draws", ["imu_biases"], ["initial_errors"]),
    "filter": ("filter.kind", "ekf", "ukf"),
    "fusion": ("fusion.rule", "centralized", "federated"),
    "metrics": ("metrics.divergence_nees", 500.0, 600.0),
    "log": ("log.runs", "all", "none"),
}


def test_the_cases_cover_every_key_a_row_may_set():
    # recording: its own test below (a row replaying a recording needs recording folders)
    assert set(ROW_KEYS) == set(Experiment.model_fields) - {"name", "row", "recording"}


def nested(path: str, value) -> dict:
    """{'a': {'b': value}} for 'a.b'."""
    for part in reversed(path.split(".")):
        value = {part: value}
    return value


def get(data: dict, path: str):
    for part in path.split("."):
        data = data[part]
    return data


def validate(tmp_path, data, *sets):
    cfg = write_yaml(tmp_path / "p.yaml", data)
    args = ["validate", str(cfg)] + [a for s in sets for a in ("--set", s)]
    return cfg, CliRunner().invoke(cli.app, args)


def first_run(res) -> dict:
    assert res.exit_code == 0, (res.stderr, res.exception)
    return yaml.safe_load(res.stdout)


def distinct(key: str) -> dict:
    """Keys that keep two rows apart whatever the key under test sets."""
    return {"seed": 5} if key != "seed" else {"duration_s": 60.0}


@pytest.mark.parametrize("key", ROW_KEYS)
def test_set_wins_over_a_row(tmp_path, key):
    path, row_value, cli_value = ROW_KEYS[key]
    rows = [{"name": "A", **nested(path, row_value)}, {"name": "B", **distinct(key)}]
    _, res = validate(tmp_path, {**SHORT, "rows": rows}, f"{path}={json.dumps(cli_value)}")
    assert get(first_run(res), path) == cli_value  # row A's own value loses to the command line


@pytest.mark.parametrize("key", ROW_KEYS)
def test_set_that_makes_two_rows_one_run_is_refused_naming_them(tmp_path, key):
    path, row_value, cli_value = ROW_KEYS[key]
    rows = [{"name": "A", **nested(path, row_value)}, {"name": "B"}]
    value = json.dumps(cli_value)  # YAML flow
    cfg, res = validate(tmp_path, {**SHORT, "rows": rows}, f"{path}={value}")
    assert res.exit_code == 2 and isinstance(res.exception, SystemExit), (res.stdout, res.stderr)
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    for name in (str(cfg), f"--set {path}={value}", "'A'", "'B'", f"rows.0.{path}"):
        assert name in lines[0], (name, lines[0])


@pytest.mark.parametrize(
    "row,cli_set,expect",
    [
        (
            {"filter": {"kind": "ekf", "feedback": "open"}},
            "filter.kind=ukf",
            {"filter.kind": "ukf", "filter.feedback": "open"},
        ),
        (
            {"filter": {"kind": "ekf"}},
            "filter={kind: ukf, ukf_alpha: 0.5}",
            {"filter.kind": "ukf", "filter.ukf_alpha": 0.5},
        ),
        (
            {"trajectory": {"segments": [{"start_s": 0.0, "end_s": 200.0}]}},
            "trajectory.segments.0.end_s=300",
            {
                "trajectory.segments": [
                    {"start_s": 0.0, "end_s": 300.0, "accel_east_mps2": 0.0, "accel_north_mps2": 0.0}
                ]
            },
        ),
    ],
    ids=["leaf-under-a-row-section", "section-over-a-row-leaf", "list-item-of-a-row-list"],
)
def test_set_wins_over_a_row_at_any_depth(tmp_path, row, cli_set, expect):
    rows = [{"name": "A", **row}, {"name": "B", "seed": 5}]
    _, res = validate(tmp_path, {**SHORT, "rows": rows}, cli_set)
    run = first_run(res)
    for path, value in expect.items():
        assert get(run, path) == value, path


def test_set_wins_over_a_single_sweep_point_and_over_a_swept_key_of_a_zip(tmp_path):
    _, res = validate(tmp_path, {**SHORT, "sweep": {"grid": {"seed": [5]}}}, "seed=7")
    assert first_run(res)["seed"] == 7
    _, res = validate(tmp_path, {**SHORT, "sweep": {"zip": {"seed": [5, 6], "duration_s": [60.0, 90.0]}}}, "seed=7")
    assert first_run(res)["seed"] == 7 and "# 2 runs" in res.stdout  # the points still differ in duration_s


@pytest.mark.parametrize(
    "sweep,cli_set,names",
    [
        ({"grid": {"seed": [5, 6]}}, "seed=7", ["seed=5", "seed=6", "seed is swept"]),
        (
            {"grid": {"filter.kind": ["ekf", "ckf"]}},
            "filter={kind: ukf}",
            ["filter.kind=ekf", "filter.kind=ckf", "filter is swept"],
        ),
        (
            {"grid": {"initial_errors.phi_z_deg": [1.0, 5.0]}},
            "initial_errors.phi_z_deg=30",
            ["initial_errors.phi_z_deg=1.0", "initial_errors.phi_z_deg=5.0", "sweep=null"],
        ),
    ],
)
def test_set_that_makes_two_sweep_points_one_run_is_refused_naming_them(tmp_path, sweep, cli_set, names):
    cfg, res = validate(tmp_path, {**SHORT, "sweep": sweep}, cli_set)
    assert res.exit_code == 2 and isinstance(res.exception, SystemExit), (res.stdout, res.stderr)
    assert len(res.stderr.splitlines()) == 1
    for name in [str(cfg), f"--set {cli_set}"] + names:
        assert name in res.stderr, (name, res.stderr)


def test_table3_with_the_ekf_for_both_rows_is_refused_and_a_row_key_can_be_set():
    """The review's case: `--set filter.kind=ekf` on table3 ran the EKF twice without a word."""
    table3 = PAPER_BASE.parent / "table3.yaml"
    res = CliRunner().invoke(cli.app, ["validate", str(table3), "--set", "filter.kind=ekf"])
    assert res.exit_code == 2 and "'EKF' and 'CKF' one run" in res.stderr and "table3.yaml" in res.stderr, res.stderr
    res = CliRunner().invoke(cli.app, ["validate", str(table3), "--set", "rows.0.filter.kind=ukf"])
    assert first_run(res)["filter"]["kind"] == "ukf"


def test_validate_says_where_the_command_line_wins():
    table2 = PAPER_BASE.parent / "table2.yaml"
    res = CliRunner().invoke(
        cli.app, ["validate", str(table2), "--set", "initial_errors.lat_deg=0.1", "--set", "duration_s=1200"]
    )
    assert res.exit_code == 0, res.stderr
    [line] = [ln for ln in res.stdout.splitlines() if ln.startswith("# the command line wins")]
    assert line.endswith(": --set initial_errors.lat_deg=0.1 (over row 'SINS/DVL')"), line  # duration_s: no row sets it
    dvl = batch_file.rows(table2, ["initial_errors.lat_deg=0.1"])[1]
    assert dvl.row == "SINS/DVL" and dvl.initial_errors.lat_deg == 0.1 and dvl.initial_errors.lon_deg == 0.0


def test_set_row_on_a_file_with_rows_is_refused_not_ignored(tmp_path):
    cfg, res = validate(tmp_path, {**SHORT, "rows": [{"name": "A"}, {"name": "B", "seed": 5}]}, "row=C")
    assert res.exit_code == 2 and str(cfg) in res.stderr and "rows.<i>.name" in res.stderr, res.stderr
    _, res = validate(tmp_path, {**SHORT, "rows": [{"name": "A"}, {"name": "B", "seed": 5}]}, "rows.1.name=C")
    assert "# 2 runs" in res.stdout and "row: A" in res.stdout, res.stderr


def test_rows_that_are_one_run_in_the_file_are_not_blamed_on_a_set(tmp_path):
    """Rows B and C differ in the file's text but not in their config (ckf is the default): a
    --set on another key does not make them one run, so it is not refused."""
    rows = [{"name": "A", "filter": {"kind": "ekf"}}, {"name": "B"}, {"name": "C", "filter": {"kind": "ckf"}}]
    _, res = validate(tmp_path, {**SHORT, "rows": rows}, "seed=3")
    assert first_run(res)["seed"] == 3 and "# 3 runs" in res.stdout


@pytest.fixture(scope="module")
def two_recordings(tmp_path_factory):
    """Runs 0 and 1 of SHORT's scenario as recordings (docs/recordings.md)."""
    exp = config.load(PAPER_BASE, ["duration_s=120", "metrics.eval_start_s=0"])
    folders = []
    for k in (0, 1):
        folder = tmp_path_factory.mktemp(f"rec{k}")
        recording.write(folder, exp, simulation.recording_tables(exp, run_index=k), "tests/test_precedence.py")
        folders.append(str(folder))
    return folders


def test_set_wins_over_a_rows_recording_or_is_refused_naming_the_rows(tmp_path, two_recordings):
    a, b = two_recordings
    _, res = validate(
        tmp_path, {**SHORT, "rows": [{"name": "A", "recording": a}, {"name": "B", "seed": 5}]}, f"recording={b}"
    )
    assert get(first_run(res), "recording") == b
    cfg, res = validate(
        tmp_path, {**SHORT, "rows": [{"name": "A", "recording": a}, {"name": "B", "recording": b}]}, f"recording={b}"
    )
    assert res.exit_code == 2 and len(res.stderr.splitlines()) == 1, (res.stdout, res.stderr)
    for name in (str(cfg), f"--set recording={b}", "'A'", "'B'"):
        assert name in res.stderr, (name, res.stderr)
