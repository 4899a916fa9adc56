"""Golden numbers (the numbers policy, docs/performance.md#the-numbers-policy): short runs of every
filter kind, fusion rule, sensor set and latency mode, two Monte Carlo runs each, scored against
tests/golden/short.json. They are scored from inside the convergence transient, so the policy's
transient tolerance applies (1e-4 m; NEES and NIS to 1e-4 relative).

A deliberate change of the science updates the file in the same commit, with the reason in the
message: `NAVBENCH_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/test_golden.py` rewrites it.
"""

import json
import os
from pathlib import Path

import pytest

from helpers import GOLDEN_CASES, GOLDEN_RUNS, GOLDEN_SHORT, PAPER_BASE
from navbench import config
from navbench.fusion.runner import run_experiment
from navbench.physics.trajectory import Motion
from navbench.scoring import golden, series
from navbench.sensors.simulation import streams

GOLDEN = Path(__file__).parent / "golden" / "short.json"
UPDATE = os.environ.get("NAVBENCH_UPDATE_GOLDEN") == "1"


def _scored(case: str) -> dict[str, dict]:
    exp = config.load(PAPER_BASE, GOLDEN_SHORT + GOLDEN_CASES[case])
    motion = Motion(exp.trajectory)
    out = {}
    for k in GOLDEN_RUNS:
        s = streams(exp, motion, k)
        r = run_experiment(exp, k, motion, s)
        assert r.failure == "" or case == "paper", r.failure  # the printed rule's collapse is part of its numbers
        out[f"{case}/r{k}"] = golden.scored(series.run_metrics(exp, r, series.series(exp, r, s))["metrics"])
    return out


def _write(runs: dict[str, dict]) -> None:
    kept = golden.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
    kept = {k: v for k, v in kept.items() if k.split("/")[0] in GOLDEN_CASES}
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(
        golden.dumps(
            {**kept, **runs},
            "short runs of tests/test_golden.py (60 s of the paper "
            "scenario from a 55 km initial error, scored from 0 s), run indices 0 and 1",
        )
    )


@pytest.mark.parametrize(
    "case", [pytest.param(c, marks=[] if c in ("ckf", "bd") else [pytest.mark.slow]) for c in GOLDEN_CASES]
)
def test_short_runs_keep_their_golden_numbers(case):
    runs = _scored(case)
    if UPDATE:
        _write(runs)
    want = {k: v for k, v in golden.loads(GOLDEN.read_text()).items() if k.split("/")[0] == case}
    assert set(want) == set(runs), f"{GOLDEN} lacks {case}: NAVBENCH_UPDATE_GOLDEN=1 adds it"
    d = golden.distance(runs, want)
    assert d.within(golden.TRANSIENT_TOLERANCE_M), d.summary(golden.TRANSIENT_TOLERANCE_M)
    assert all(len(v) >= 7 for v in want.values())  # the five lengths and the two mean NEES at least


def test_the_golden_file_covers_every_case_and_nothing_else():
    keys = golden.loads(GOLDEN.read_text())
    assert {k.split("/")[0] for k in keys} == set(GOLDEN_CASES)
    assert {k.split("/")[1] for k in keys} == {f"r{k}" for k in GOLDEN_RUNS}


def test_distance_finds_a_moved_metric_a_missing_run_and_a_nan():
    base = {"a/r0": {"max_position_error_m": 2.0, "mean_nees_7": 7.0}, "a/r1": {"max_position_error_m": 3.0}}
    assert golden.distance(base, base).within(0.0)
    moved = json.loads(json.dumps(base))
    moved["a/r0"]["max_position_error_m"] += 2e-6
    d = golden.distance(moved, base)
    assert d.within(1e-5) and not d.within(1e-6) and d.length_at == "a/r0 max_position_error_m"
    moved["a/r0"]["mean_nees_7"] *= 1 + 1e-3
    assert not golden.distance(moved, base).within(1e-5)
    assert golden.distance({"a/r0": base["a/r0"]}, base).missing == ("a/r1",)
    nan = {"a/r0": {"max_position_error_m": float("nan"), "mean_nees_7": 7.0}, "a/r1": base["a/r1"]}
    assert not golden.distance(nan, base).within(1.0)
    assert golden.distance(nan, nan).within(0.0)  # a diverged golden run stays diverged


def test_a_collapsed_covariance_s_nees_compares_as_collapsed_only():
    """A NEES whose P has collapsed (5.5e34 on the printed rule) has the rounding of a singular P for
    digits: two such compare equal, but not one such against a finite-band value, nor lengths."""
    base = {"a/r0": {"max_position_error_m": 2.0, "mean_nees_17": 5.5e34, "mean_nis_dvl": 2.0}}
    moved = {"a/r0": {"max_position_error_m": 2.0, "mean_nees_17": 5.5e34 * 1.01, "mean_nis_dvl": 2.0}}
    assert golden.distance(moved, base).within(0.0)
    for name, value in (("mean_nees_17", 17.0), ("mean_nis_dvl", 2.0 * golden.COLLAPSED)):
        other = {"a/r0": {**base["a/r0"], name: value}}
        assert not golden.distance(other, base).within(1e-5), name
    big = {"a/r0": {**base["a/r0"], "max_position_error_m": 2e13}}
    assert not golden.distance(big, {"a/r0": {**base["a/r0"], "max_position_error_m": 3e13}}).within(1.0)


def test_the_golden_command_compares_writes_and_refuses_bad_input_in_one_line(tmp_path):
    """navbench golden on fake run folders: --write then compare (within, exit 0), a moved metric
    (outside, exit 1, naming the run), and bad input in one line with exit 2: a missing folder,
    a folder without runs, a golden file that is a folder, not JSON or not a golden file."""
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    exp = tmp_path / "table3"
    for k in range(2):
        d = exp / f"ckf_r{k:03d}"
        d.mkdir(parents=True)
        m = {
            "max_north_error_m": 1.0 + k,
            "max_east_error_m": 1.0,
            "max_position_error_m": 2.0,
            "rmse_position_m": 1.0,
            "final_position_error_m": 1.0,
            "mean_nees_7": 7.0,
            "mean_nees_17": 17.0,
        }
        (d / "metrics.json").write_text(
            json.dumps(
                {"experiment": "table3", "run_id": d.name, "row": "CKF", "run_index": k, "point": {}, "metrics": m}
            )
        )
    gold = tmp_path / "gold.json"
    run = CliRunner().invoke
    res = run(cli.app, ["golden", str(exp), "--against", str(gold), "--write"])
    assert res.exit_code == 0 and "(2 runs)" in res.output, res.output
    res = run(cli.app, ["golden", str(exp), "--against", str(gold)])
    assert res.exit_code == 0 and "within the tolerance" in res.output, res.output
    data = json.loads(gold.read_text())
    data["runs"]["table3/ckf_r001"]["max_north_error_m"] += 1e-3
    gold.write_text(json.dumps(data))
    res = run(cli.app, ["golden", str(exp), "--against", str(gold)])
    assert res.exit_code == 1 and "OUTSIDE" in res.output and "table3/ckf_r001 max_north_error_m" in res.output
    (tmp_path / "empty").mkdir()
    (tmp_path / "bad.json").write_text("{")
    (tmp_path / "other.json").write_text("[1]")
    for args, words in (
        ([str(tmp_path / "nope")], "not a folder"),
        ([str(tmp_path / "empty")], "no complete runs"),
        ([str(exp), "--against", str(tmp_path)], "is a folder"),
        ([str(exp), "--against", str(tmp_path / "bad.json")], "bad.json"),
        ([str(exp), "--against", str(tmp_path / "other.json")], "not a navbench golden file"),
    ):
        if "--against" not in args:
            args = args + ["--against", str(gold)]
        res = run(cli.app, ["golden", *args])
        assert res.exit_code == 2 and words in res.output and len(res.output.strip().splitlines()) == 1, res.output
