"""A recorded track drives the simulator (issue 21 item 7, docs/recordings.md): `trajectory:
{recording: PATH}` simulates the configured sensors along a recording's reference. The track is
the Table 1 truth where that is what was recorded, it is consistent with itself (error-free
increments along it reproduce it through the SINS), a run along its own recorded track scores as
the run, and a track the simulator cannot follow is one line naming the file."""

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from helpers import GOLDEN_SHORT, PAPER_BASE, scored
from navbench import config, store
from navbench.cli import main as cli
from navbench.physics import attitude, earth, sins
from navbench.physics.trajectory import Motion, Track
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording
from navbench.scoring import golden
from navbench.sensors import simulation
from navbench.sensors.imu import ideal_increments

MOVING = [
    "trajectory.segments=[{start_s: 0.0, end_s: 60.0, accel_east_mps2: 0.1, accel_north_mps2: 0.05}, "
    "{start_s: 60.0, end_s: 11000.0}]"
]  # under way from the start


def _track_of(truth, xp=np):
    return Track(truth.t_s, truth.lat, truth.lon, truth.h, truth.v_n, truth.euler, xp)


def test_a_track_through_the_table_1_truth_is_that_truth():
    """The paper's 10,800 s truth sampled at 10 Hz as a track: position within 1e-4 m, attitude
    within 1e-7 rad everywhere; the velocity within 1e-3 m/s (a spline rounds Table 1's kinks in
    velocity, where its accelerations jump), within 1e-6 m/s away from them."""
    exp = config.load(PAPER_BASE)
    motion = Motion(exp.trajectory, np)
    track = _track_of(motion.truth(np.arange(0.0, 10800.0 + 1e-9, 0.1)))
    t = np.linspace(0.0, 10800.0, 400_001)
    a, b = motion.truth(t), track.truth(t)
    dn, de = earth.north_east_error_m(b.lat, b.lon, a.lat, a.lon)
    assert np.hypot(dn, de).max() < 1e-4
    assert np.abs(b.euler - a.euler).max() < 1e-7 and np.abs(b.euler_rate - a.euler_rate).max() < 1e-5
    assert np.abs(b.v_n - a.v_n).max() < 1e-3
    kinks = np.array([s.start_s for s in exp.trajectory.segments[1:]])
    away = np.abs(t[:, None] - kinks).min(axis=1) > 2.0
    assert np.abs(b.v_n - a.v_n)[away].max() < 1e-6


def _turning_ship(duration_s=600.0, rate_hz=10.0):
    """A reference as a log gives it: a ship speeding up to 6 m/s, turning at 1.5 deg/s from
    200 s to 320 s, pitching and rolling; latitude and longitude from its own velocity."""
    t = np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    speed = 6.0 * np.clip(t / 150.0, 0.0, 1.0)
    heading = np.deg2rad(30.0 + 1.5 * np.clip(t - 200.0, 0.0, 120.0))
    euler = np.column_stack([np.deg2rad(2.0) * np.sin(t / 8.0), np.deg2rad(4.0) * np.sin(t / 6.0), heading])
    v_n = np.column_stack([speed * np.sin(heading), speed * np.cos(heading), np.zeros_like(t)])
    lat = np.deg2rad(30.0) + np.cumsum(v_n[:, 1]) / rate_hz / earth.A_M
    lon = np.deg2rad(120.0) + np.cumsum(v_n[:, 0]) / rate_hz / (earth.A_M * np.cos(lat))
    return t, lat, lon, np.zeros_like(t), v_n, euler


def test_error_free_increments_along_a_recorded_track_reproduce_it():
    """The ideal IMU of a turning ship's track through the SINS follows the track over 600 s
    (measured: 1.8 mm, 1.0e-5 m/s, 5e-9 rad): the track's position, velocity, acceleration,
    attitude and rates are one motion, as Table 1's are (tests/test_strapdown.py)."""
    track = Track(*_turning_ship())
    t, dtheta, dv = ideal_increments(track, 100.0, 600.0)
    t0 = track.truth(np.array([0.0]))
    states = sins.propagate(sins.initial_state(t0.lat[0], t0.lon[0], 0.0, t0.v_n[0], *t0.euler[0]), dtheta, dv, 0.01)
    truth = track.truth(t)
    dn, de = earth.north_east_error_m(states.lat, states.lon, truth.lat, truth.lon)
    euler = np.stack(attitude.dcm_to_euler(attitude.quat_to_dcm(states.q)), -1)
    assert np.hypot(dn, de).max() < 0.01
    assert np.abs(np.asarray(states.v) - truth.v_n).max() < 5e-5
    assert np.abs(np.mod(euler - truth.euler + np.pi, 2 * np.pi) - np.pi).max() < 1e-7


@pytest.fixture(scope="module")
def moving_recording(tmp_path_factory):
    """A 60 s recording of a ship under way (GOLDEN_SHORT's draws), and the run config it was made with."""
    exp = config.load(PAPER_BASE, GOLDEN_SHORT + MOVING)
    folder = tmp_path_factory.mktemp("track")
    recording.write(folder, exp, simulation.recording_tables(exp), "tests/test_track.py")
    return folder, exp


def test_a_run_along_its_own_recorded_track_scores_as_the_run(moving_recording):
    """The sensors simulated along the recording's reference (its own run's truth at the fusion
    ticks) with the run's seed: every scored metric within 1e-5 m of the run along Table 1's
    segments (measured over 1200 s of the paper's run: 5e-8 m on position, 5e-6 on the NEES)."""
    folder, exp = moving_recording
    direct = scored(exp, 0, *execute.run_inputs(exp, 0))
    along = batch_file.load(PAPER_BASE, GOLDEN_SHORT + [f"trajectory.recording={folder}"])[0].exp
    motion, s = execute.run_inputs(along, 0)
    assert isinstance(motion, Track) and along.unused()["trajectory.segments"].startswith("trajectory.recording is set")
    d = golden.distance({"track": scored(along, 0, motion, s)}, {"track": direct})
    assert d.within(1e-5), d.summary(1e-5)


def _validate(tmp_path, *keys):
    cfg = tmp_path / "track.yaml"
    cfg.write_text(
        yaml.safe_dump({"extends": str(PAPER_BASE), "name": "track", "metrics": {"eval_start_s": 0.0}, **dict(keys)})
    )
    return CliRunner().invoke(cli.app, ["validate", str(cfg)])


def _edited(src, folder, values: dict, row: int):
    """A copy of the recording src whose reference.csv holds values (column: value) from data row `row` on."""
    folder.mkdir()
    for p in src.iterdir():
        (folder / p.name).write_bytes(p.read_bytes())
    table = recording.read_csv(folder / "reference.csv")
    data = table.data.copy()
    for column, value in values.items():
        data[row - 1 :, table.columns.index(column)] = value
    store.write_csv(folder / "reference.csv", table.columns, data)
    return folder


@pytest.mark.parametrize(
    "values,message",
    [
        (
            {"pitch_rad": np.deg2rad(89.5)},
            "reference.csv: column pitch_rad, row 300: at t = 14.95 s the pitch reaches 89 deg",
        ),
        (
            {"vE_mps": 250.0, "vN_mps": 250.0},
            "reference.csv: column vE_mps, row 300: at t = 14.95 s the speed exceeds 300 m/s",
        ),
        (
            {"lat_rad": np.deg2rad(89.5)},
            "reference.csv: column lat_rad, row 300: at t = 14.95 s the latitude reaches 89 deg",
        ),
    ],
    ids=["pitched-up", "too-fast", "polar"],
)
def test_a_track_beyond_what_a_ship_does_is_one_line_naming_the_column_and_row(
    moving_recording, tmp_path, values, message
):
    """Each bound of tracks._check (the recording's own checks take what no vehicle's reference can be)."""
    folder = _edited(moving_recording[0], tmp_path / "rec", values, 300)
    result = _validate(tmp_path, ("trajectory", {"recording": str(folder)}), ("duration_s", 60.0))
    assert result.exit_code == 2 and message in result.output, result.output
    assert len(result.output.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "keys,message",
    [
        ({"duration_s": 120.0}, "reference.csv: ends at t = 60 s, before duration_s (120 s)"),
        (
            {"duration_s": 60.0, "alignment": {"kind": "coarse", "duration_s": 30.0}},
            "reference.csv: column vE_mps, row 10: at t = 0.45 s the track moves faster than 0.05 m/s within "
            "alignment.duration_s (30 s)",
        ),
        (
            {"duration_s": 60.0, "no_reference": True},
            "reference.csv: file not found (trajectory.recording: the track is",
        ),
    ],
    ids=["too-short", "under-way-while-aligning", "no-reference"],
)
def test_a_track_the_simulator_cannot_follow_is_one_line_naming_the_file(moving_recording, tmp_path, keys, message):
    folder, _ = moving_recording
    if keys.pop("no_reference", False):
        folder = tmp_path / "rec"
        folder.mkdir()
        for p in moving_recording[0].iterdir():
            if p.name != "reference.csv":
                (folder / p.name).write_bytes(p.read_bytes())
    result = _validate(tmp_path, ("trajectory", {"recording": str(folder)}), *keys.items())
    assert result.exit_code == 2 and message in result.output and "Traceback" not in result.output, result.output
    assert len(result.output.strip().splitlines()) == 1


def test_a_trajectory_without_a_recording_needs_its_table_1_keys(tmp_path):
    cfg = tmp_path / "bare.yaml"
    raw = yaml.safe_load(PAPER_BASE.read_text())
    del raw["trajectory"]["pitch"]
    cfg.write_text(yaml.safe_dump(raw))
    result = CliRunner().invoke(cli.app, ["validate", str(cfg)])
    assert result.exit_code == 2 and "trajectory.pitch: required key is missing (or name a recording:" in result.output
    with pytest.raises(ValueError, match="navbench.recordings.tracks.motion"):
        Motion(config.load(PAPER_BASE, ["trajectory.recording=somewhere"]).trajectory)
