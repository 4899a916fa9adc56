"""Recordings (docs/recordings.md, issue 21 items 1-2): every bad-recording class refused in one
line naming the file, the column and the row; the IMU's axes; the stated noise; and the round
trip: a simulated run written as a recording and replayed scores as the run itself, for every
filter kind, fusion rule, sensor set and latency mode of tests/golden/short.json."""

import shutil

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from helpers import GOLDEN_CASES, GOLDEN_RUNS, GOLDEN_SHORT, PAPER_BASE, edit_recording_yaml, scored
from navbench import config
from navbench.cli import main as cli
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording, recording_csv, recording_meta, replay
from navbench.scoring import golden
from navbench.sensors import simulation

REPLAY = [o for o in GOLDEN_SHORT if not o.startswith("monte_carlo_draws")] + ["monte_carlo_draws=[initial_errors]"]


def _edit(path, change):
    """Rewrite a CSV through change(header list, rows list of lists of str)."""
    lines = path.read_text().splitlines()
    head, rows = lines[0].split(","), [line.split(",") for line in lines[1:]]
    head, rows = change(head, rows)
    path.write_text("\n".join([",".join(head)] + [",".join(r) for r in rows]) + "\n")


def _drop(name):
    def change(head, rows):
        j = head.index(name)
        return head[:j] + head[j + 1 :], [r[:j] + r[j + 1 :] for r in rows]

    return change


def _cell(name, row, value):
    def change(head, rows):
        rows[row - 1][head.index(name)] = value(rows[row - 1][head.index(name)])
        return head, rows

    return change


def _rows(fn):
    return lambda head, rows: (head, fn(rows))


def _rates(folder):  # increments declared as rates: the columns renamed, not converted
    edit_recording_yaml(lambda m: m["imu"].update(quantity="rates"))(folder)
    _edit(
        folder / "imu.csv",
        lambda h, r: (
            [
                c.replace("dtheta", "omega").replace("_rad", "_radps").replace("dv", "f").replace("_mps", "_mps2")
                for c in h
            ],
            r,
        ),
    )


BAD = {  # class: (damage to the folder, words of the one line)
    "missing column": (lambda f: _edit(f / "imu.csv", _drop("dv_z_mps")), ["imu.csv", "column dv_z_mps", "missing"]),
    "time goes back": (
        lambda f: _edit(f / "beidou.csv", _rows(lambda r: r[:3] + [r[4], r[3]] + r[5:])),
        ["beidou.csv", "column t_s, row 5", "time goes back"],
    ),
    "duplicated time": (
        lambda f: _edit(f / "dvl.csv", _rows(lambda r: r[:5] + [r[4]] + r[5:])),
        ["dvl.csv", "column t_s, row 6", "duplicated time"],
    ),
    "NaN": (
        lambda f: _edit(f / "dvl.csv", _cell("speed_mps", 7, lambda v: "nan")),
        ["dvl.csv", "column speed_mps, row 7", "not a finite number"],
    ),
    "not a number": (
        lambda f: _edit(f / "reference.csv", _cell("h_m", 3, lambda v: "abc")),
        ["reference.csv", "column h_m, row 3", "'abc' is not a number"],
    ),
    "short row": (
        lambda f: _edit(f / "beidou.csv", _rows(lambda r: r[:8] + [r[8][:-1]] + r[9:])),
        ["beidou.csv", "row 9", "values for"],
    ),
    "pseudo-range in km": (
        lambda f: _edit(f / "beidou.csv", _cell("rho_0_m", 2, lambda v: repr(float(v) / 1e3))),
        ["beidou.csv", "column rho_0_m, row 2", "cannot be a satellite pseudo-range in metres"],
    ),
    "latitude in degrees as radians": (
        lambda f: _edit(f / "reference.csv", _cell("lat_rad", 1, lambda v: "45.7796")),
        ["reference.csv", "column lat_rad, row 1", "cannot be a latitude in radians"],
    ),
    "rates as increments": (
        lambda f: _edit(f / "imu.csv", _cell("dv_z_mps", 4, lambda v: repr(float(v) * 100))),
        ["imu.csv", "column dv_z_mps, row 4", "wrong units"],
    ),
    "increments as rates": (_rates, ["imu.csv", "columns f_*_mps2", "mean specific force"]),
    "IMU gap": (
        lambda f: _edit(f / "imu.csv", _rows(lambda r: r[:99] + r[102:])),
        ["imu.csv", "column t_s, row 100", "a gap of 0.04 s", "longer than imu.max_interval_s, 0.025 s"],
    ),
    "IMU gap beyond a set bound": (
        lambda f: (
            edit_recording_yaml(lambda m: m["imu"].update(max_interval_s=0.015))(f),
            _edit(f / "imu.csv", _rows(lambda r: r[:99] + r[100:])),
        ),
        ["imu.csv", "column t_s, row 100", "a gap of 0.02 s", "imu.max_interval_s, 0.015 s"],
    ),
    "IMU starting late": (
        lambda f: _edit(f / "imu.csv", _rows(lambda r: r[2:])),
        ["imu.csv", "column t_s, row 1", "0.03 s", "must start by t = 0 s"],
    ),
    "arrival before sample": (
        lambda f: _edit(f / "dvl.csv", _cell("arrival_s", 2, lambda v: "0.0")),
        ["dvl.csv", "column arrival_s, row 2", "before its sample time"],
    ),
    "DVL lever arm of two numbers": (
        edit_recording_yaml(lambda m: m["lever_arms_m"].update(dvl=[0.5, 1.2])),
        ["recording.yaml", "lever_arms_m.dvl"],
    ),
    "unknown key": (edit_recording_yaml(lambda m: m.update(colour="red")), ["recording.yaml", "colour", "unknown key"]),
    "missing stream file": (lambda f: (f / "dvl.csv").unlink(), ["dvl.csv", "file not found"]),
    "unlisted stream": (
        edit_recording_yaml(lambda m: m["streams"].pop("dvl")),
        ["dvl.csv", "not in recording.yaml's streams"],
    ),
    "a sensor's column": (
        lambda f: _edit(f / "beidou.csv", _drop("rho_3_m")),
        ["beidou.csv", "column rho_3_m", "missing"],
    ),
    "short reference": (
        lambda f: _edit(f / "reference.csv", _rows(lambda r: r[:600])),
        ["reference.csv", "ends at t = 29.95 s"],
    ),
    "reference after t = 0": (
        lambda f: _edit(f / "reference.csv", _rows(lambda r: r[1:])),
        ["reference.csv", "column t_s, row 1", "must start at t = 0"],
    ),
}


@pytest.mark.parametrize("fast", [False, True], ids=["numpy", "pandas"])  # both readers of recording_csv
@pytest.mark.parametrize("case", BAD)
def test_a_bad_recording_is_refused_in_one_line(small, case, fast, monkeypatch):
    if fast:
        monkeypatch.setattr(recording_csv, "FAST_READ_BYTES", 0)
    folder, cfg = small
    damage, words = BAD[case]
    res = CliRunner().invoke(cli.app, ["validate", str(cfg)])
    assert res.exit_code == 0, res.output  # the recording is good before the damage
    damage(folder)
    res = CliRunner().invoke(cli.app, ["validate", str(cfg)])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1, res.output
    assert all(w in res.output for w in words), res.output
    assert "Traceback" not in res.output


def test_both_readers_read_the_same_floats(small, monkeypatch):
    """pandas' C parser (large files) and numpy's read every file of a recording to the same bits."""
    folder, _ = small
    for path in sorted(folder.glob("*.csv")):
        slow = recording.read_csv(path)
        monkeypatch.setattr(recording_csv, "FAST_READ_BYTES", 0)
        fast = recording.read_csv(path)
        monkeypatch.undo()
        assert fast.columns == slow.columns and fast.data.dtype == slow.data.dtype, path
        np.testing.assert_array_equal(fast.data, slow.data)


def test_an_imu_in_frd_or_a_mounting_rotation_replays_as_its_rfu_twin(small):
    folder, cfg = small
    exp = batch_file.load(cfg)[0].exp
    _, rfu = replay.streams(exp)
    frd = {"x": "y", "y": "x"}  # FRD: x forward, y right, z down

    def to_frd(head, rows):
        cols = {c: [r[head.index(c)] for r in rows] for c in head}
        for q, u in (("dtheta", "rad"), ("dv", "mps")):
            for a, b in frd.items():
                cols[f"{q}_{a}_{u}"] = [r[head.index(f"{q}_{b}_{u}")] for r in rows]
            cols[f"{q}_z_{u}"] = [repr(-float(v)) for v in cols[f"{q}_z_{u}"]]
        return head, [[cols[c][i] for c in head] for i in range(len(rows))]

    _edit(folder / "imu.csv", to_frd)
    for change in (
        lambda m: m["imu"].update(axes="FRD"),
        lambda m: m["imu"].update(axes="RFU", mounting_rotation=recording_meta.AXES["FRD"].tolist()),
    ):
        edit_recording_yaml(change)(folder)
        _, twin = replay.streams(exp)
        np.testing.assert_array_equal(twin.dtheta_rad, rfu.dtheta_rad)
        np.testing.assert_array_equal(twin.dv_mps, rfu.dv_mps)


def test_the_recording_sets_the_sampling_and_its_stated_noise_where_the_config_does_not(small, tmp_path):
    folder, cfg = small
    edit_recording_yaml(
        lambda m: (
            m["streams"]["beidou"]["noise"].update(pseudorange_noise_m=7.0),
            m["streams"]["dvl"].update(interval_s=0.2),
        )
    )(folder)
    _edit(folder / "dvl.csv", _rows(lambda r: r[::2]))
    exp = batch_file.load(cfg)[0].exp  # extends the paper's base, which sets the noise
    assert exp.beidou.pseudorange_noise_m == 5.0 and exp.dvl.interval_s == 0.2 and exp.trajectory is not None
    bare = tmp_path / "bare.yaml"  # no trajectory, no noise keys: the recording's
    bare.write_text(
        yaml.safe_dump({"name": "bare", "recording": "rec", "duration_s": 60.0, "metrics": {"eval_start_s": 0.0}})
    )
    exp = batch_file.load(bare)[0].exp
    assert exp.beidou.pseudorange_noise_m == 7.0 and exp.dvl.interval_s == 0.2 and exp.trajectory is None
    assert CliRunner().invoke(cli.app, ["validate", str(bare)]).exit_code == 0
    for args, words in (
        (["--set", "monte_carlo_draws=[imu_biases]"], "only initial_errors and outage_start can be drawn"),
        (["--set", f"recording={tmp_path / 'nope'}"], "nope: recording: not a folder"),
    ):
        res = CliRunner().invoke(cli.app, ["validate", str(bare), *args])
        assert res.exit_code == 2 and words in res.output and len(res.output.strip().splitlines()) == 1, res.output


def test_a_simulated_run_keeps_its_config_dump_and_identity(small):
    """recording: and an absent trajectory stay out of dumps: config.yaml and the run identity
    (runs.config_key) of a simulated run are what they were before recordings (measured: the
    paper base's key 31ca9e88ddefdd7f at a434f3d and after); a replay's config.yaml reads back."""
    exp = config.load(PAPER_BASE)
    assert "recording" not in exp.model_dump() and "recording" not in exp.model_dump_json()
    replayed = batch_file.load(small[1])[0].exp
    assert replayed.model_dump()["recording"] == str(small[0])
    assert config.validate(yaml.safe_load(config.dump(replayed)), "config.yaml") == replayed


ROUND_TRIP = [c for c in GOLDEN_CASES if c not in ("bd", "dvl", "bdfix")]  # every kind, rule and latency mode; the fix


@pytest.mark.parametrize(
    "case",
    [pytest.param(c, marks=[] if c in ("ckf", "latency-compensate") else [pytest.mark.slow]) for c in ROUND_TRIP],
)
def test_a_simulated_run_replayed_from_its_recording_scores_as_the_run(recorded, case):
    """The direct run and its replay (one compiled loop for both), both Monte Carlo runs of the
    golden cases (but the single-sensor rows bdfix-dvl covers): every scored metric within 1e-6 m
    (measured: equal, docs/recordings.md)."""
    exp = config.load(PAPER_BASE, GOLDEN_SHORT + GOLDEN_CASES[case])
    motion = Motion(exp.trajectory)
    for k in GOLDEN_RUNS:
        direct = scored(exp, k, motion, simulation.streams(exp, motion, k))
        rexp = batch_file.load(
            PAPER_BASE, REPLAY + GOLDEN_CASES[case] + [f"recording={recorded(GOLDEN_CASES[case], k)}"]
        )[0].exp
        replayed = scored(rexp, k, *execute.run_inputs(rexp, k))
        assert set(replayed) == set(direct) and len(direct) >= 8
        d = golden.distance({case: replayed}, {case: direct})
        assert d.within(1e-6), d.summary(1e-6)


def test_a_recording_in_degrees_without_true_errors_replays_within_rounding(recorded, tmp_path):
    """A log as a real one comes: the reference and the DVL's angle in degrees only, no true error
    states. It replays through series and metrics (after the ckf round trip: its compiled loop);
    no 17-state NEES; the degrees move the scores by rounding only."""
    folder = shutil.copytree(recorded([]), tmp_path / "rec")
    for name in ("reference", "dvl"):
        _edit(
            folder / f"{name}.csv",
            lambda head, rows: (
                [c for c in head if not (c.endswith("_rad") or c.startswith("true_"))],
                [[v for c, v in zip(head, r) if not (c.endswith("_rad") or c.startswith("true_"))] for r in rows],
            ),
        )
    exp = config.load(PAPER_BASE, GOLDEN_SHORT)
    motion = Motion(exp.trajectory)
    direct = scored(exp, 0, motion, simulation.streams(exp, motion, 0))
    rexp = batch_file.load(PAPER_BASE, REPLAY + [f"recording={folder}"])[0].exp
    replayed = scored(rexp, 0, *execute.run_inputs(rexp, 0))
    assert set(direct) - set(replayed) == {"mean_nees_17"} and set(replayed) < set(direct)
    d = golden.distance({"r": replayed}, {"r": {k: v for k, v in direct.items() if k in replayed}})
    assert d.within(1e-6, 1e-12), d.summary(1e-6)  # measured: lengths equal, NEES 7 within 4e-16 relative
