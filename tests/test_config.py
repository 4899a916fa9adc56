"""Experiment configs: loading, overrides, and one-line errors that name the key."""

import re
import shutil
import subprocess
import sys

import pytest
import yaml

from helpers import PAPER_BASE, write_yaml
from navbench import config


def test_paper_base_loads_with_section4_values():
    exp = config.load(PAPER_BASE)
    assert exp.duration_s == 10800.0
    assert exp.trajectory.start_lat_deg == 45.7796 and exp.trajectory.heading.mean_deg == 30.0
    assert [s.start_s for s in exp.trajectory.segments] == [0, 300, 620, 1620, 2100, 3100, 3700, 5200, 6200]
    assert exp.imu.rate_hz == 100.0


def test_set_overrides_any_key_including_list_items():
    exp = config.load(PAPER_BASE, ["imu.rate_hz=200", "trajectory.segments.1.accel_east_mps2=0.03", "name=x"])
    assert exp.imu.rate_hz == 200.0 and exp.trajectory.segments[1].accel_east_mps2 == 0.03 and exp.name == "x"


def test_extends_merges_over_the_parent(tmp_path):
    child = write_yaml(tmp_path / "child.yaml", {"extends": str(PAPER_BASE), "imu": {"rate_hz": 200.0}})
    exp = config.load(child)
    assert exp.imu.rate_hz == 200.0 and exp.trajectory.roll.period_s == 6.0


def _error(base_raw, tmp_path, mutate) -> str:
    mutate(base_raw)
    path = write_yaml(tmp_path / "bad.yaml", base_raw)
    with pytest.raises(config.ConfigError) as info:
        config.load(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(path))
    return msg


def _set(path, value):
    def mutate(raw):
        node = raw
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        node[int(last) if last.isdigit() else last] = value

    return mutate


CASES = {
    "unknown key": ("imu.rate", 10.0, "imu.rate: unknown key"),
    "unknown top-level key": ("filters", {}, "filters: unknown key"),
    "wrong type": ("trajectory.pitch.period_s", "eight", "trajectory.pitch.period_s"),
    "string number is not coerced": ("imu.rate_hz", "100", "imu.rate_hz"),
    "rate zero": ("imu.rate_hz", 0.0, "imu.rate_hz"),
    "rate negative": ("imu.rate_hz", -5.0, "imu.rate_hz"),
    "period zero": ("trajectory.roll.period_s", 0.0, "trajectory.roll.period_s"),
    "duration zero": ("duration_s", 0.0, "duration_s"),
    "latitude out of range": ("trajectory.start_lat_deg", 95.0, "trajectory.start_lat_deg"),
    "segment end before start": ("trajectory.segments.2.end_s", 500.0, "trajectory.segments.2.end_s"),
    "segments not contiguous": ("trajectory.segments.3.start_s", 1600.0, "trajectory.segments.3.start_s"),
    "segments do not cover the run": ("duration_s", 20000.0, "trajectory.segments.8.end_s"),
    "first segment not at zero": ("trajectory.segments.0.start_s", 10.0, "trajectory.segments.0"),
    "missing key": ("trajectory.heading", None, "trajectory.heading"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_rejected_config_names_the_key(base_raw, tmp_path, case):
    key, value, expected = CASES[case]
    mutate = _set(key, value)
    if value is None:
        mutate = lambda raw: raw["trajectory"].pop("heading")  # noqa: E731
    assert expected in _error(base_raw, tmp_path, mutate)


def test_bad_override_and_bad_file(tmp_path):
    with pytest.raises(config.ConfigError, match="expected KEY=VALUE"):
        config.load(PAPER_BASE, ["imu.rate_hz"])
    with pytest.raises(config.ConfigError, match="no such list item"):
        config.load(PAPER_BASE, ["trajectory.segments.42.end_s=1"])
    with pytest.raises(config.ConfigError, match="file not found"):
        config.load(tmp_path / "nope.yaml")
    (tmp_path / "broken.yaml").write_text("a: [1, 2\n")
    with pytest.raises(config.ConfigError, match="not valid YAML"):
        config.load(tmp_path / "broken.yaml")


def test_cli_reports_one_line_exit_2_and_no_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "navbench", "validate", str(PAPER_BASE), "--set", "imu.rate_hz=0"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
    assert "imu.rate_hz" in proc.stderr


def test_cli_validate_prints_resolved_config():
    proc = subprocess.run(
        [sys.executable, "-m", "navbench", "validate", str(PAPER_BASE)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert "start_lat_deg: 45.7796" in proc.stdout and "rate_hz: 100.0" in proc.stdout


CONFIGS_DIR = PAPER_BASE.parents[1]
CONFIGS = sorted(CONFIGS_DIR.rglob("*.yaml"))


@pytest.fixture(scope="module")
def stand_in_data(tmp_path_factory):
    """configs/ beside a data/real/ whose every recording a config names (configs/real/: logs that
    make real downloads) is one simulated 600 s recording, so that those configs load anywhere."""
    from navbench.recordings import recording
    from navbench.sensors import simulation

    root = tmp_path_factory.mktemp("repo")
    shutil.copytree(CONFIGS_DIR, root / "configs")
    rec = root / "stand-in"
    exp = config.load(PAPER_BASE, ["duration_s=600", "metrics.eval_start_s=0"])
    recording.write(rec, exp, simulation.recording_tables(exp), "tests/test_config.py: a stand-in for data/real/")
    for name in {m for p in CONFIGS for m in re.findall(r"data/real/([\w.-]+)", p.read_text())}:
        (root / "data" / "real").mkdir(parents=True, exist_ok=True)
        (root / "data" / "real" / name).symlink_to(rec)
    return root


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: str(p.relative_to(CONFIGS_DIR)))
def test_every_run_config_navbench_writes_loads_back(path, stand_in_data):
    """The class of a config navbench wrote itself (a run's config.yaml, validate's output) that it
    then refuses: every row and point of every shipped config, dumped, validates to the same run
    (a one-sensor row's dump holds the two-share default of fusion.federated_betas); configs/real/
    on a stand-in recording."""
    from navbench.pipeline import batch_file

    for exp in batch_file.rows(stand_in_data / "configs" / path.relative_to(CONFIGS_DIR)):
        assert config.validate(yaml.safe_load(config.dump(exp)), "config.yaml") == exp
