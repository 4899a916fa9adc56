"""ROS 2 bags in and out (docs/recordings.md "ROS 2 bags", issue 21 item 4): a simulated recording
exported and imported back to float precision; a bag written here with mcap_ros2's writer imported,
read by recording.read and validated as a replay; the frame conventions on a non-trivial
attitude; every bad bag or topic map refused in one line with nothing left in --out."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
import yaml
from mcap_ros2.writer import Writer
from typer.testing import CliRunner

from helpers import PAPER_BASE, jitter_imu, navbench, write_yaml
from navbench import config
from navbench.cli import main as cli
from navbench.cli import viewer
from navbench.fusion.runner import run_experiment
from navbench.imports import ros2
from navbench.imports import ros2_frames as frames
from navbench.imports import ros2_msgs as msgs
from navbench.physics import attitude
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording
from navbench.scoring import golden, series
from navbench.sensors import bdfix, dvl, simulation
from navbench.sensors.aiding import column

NS = 10**9
T0 = 1_700_000_000 * NS + 250_000_000  # the written bag's first IMU stamp (ns)
DT = 10_000_000  # its IMU interval (ns): 100 Hz
MCAP_JS = PAPER_BASE.parents[2] / "tests" / "mcap_js"  # @mcap/core's indexed reader (make mcap-js)
ORIGIN = {"lat_deg": 30.0, "lon_deg": 120.0, "h_m": 5.0}


def invoke(*args):
    return CliRunner().invoke(cli.app, [str(a) for a in args])


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    """A 20 s simulated recording, exported as a bag and imported back: (sim, bag, rec folders)."""
    root = tmp_path_factory.mktemp("ros2")
    exp = config.load(PAPER_BASE, ["duration_s=20", "metrics.eval_start_s=0"])
    recording.write(root / "sim", exp, simulation.recording_tables(exp), "tests/test_import_ros2.py")
    exported = invoke("export", "ros2", root / "sim", "--out", root / "sim.mcap")
    assert exported.exit_code == 0, exported.output
    assert "beidou.csv left out: Beidou pseudo-ranges have no standard ROS 2 message" in exported.output
    imported = invoke("import", "ros2", root / "sim.mcap", "--topics", root / "sim.topics.yaml", "--out", root / "rec")
    assert imported.exit_code == 0, imported.output
    return root / "sim", root / "sim.mcap", root / "rec"


def test_an_exported_recording_imports_back_to_float_precision(round_trip):
    a, b = (recording.read(f) for f in round_trip[::2])
    assert set(b.tables) == {"imu", "reference", "bdfix", "dvl"} and "beidou" in a.tables
    ia, ib = a.tables["imu"], b.tables["imu"]
    assert np.abs(column(ia, "t_s") - column(ib, "t_s")).max() < 1e-9  # stamps in ns
    assert (b.meta.imu.axes, b.meta.imu.quantity) == ("FLU", "rates")
    for inc, rate in zip(*recording.IMU_COLUMNS.values()):
        x = np.column_stack([column(ia, inc.format(c)) for c in "xyz"])
        y = np.column_stack([column(ib, rate.format(c)) for c in "xyz"]) / a.meta.imu.rate_hz @ frames.FLU.T
        np.testing.assert_allclose(y, x, rtol=1e-14, atol=1e-19)
    for name, cols in (
        ("bdfix", ("lat_rad", "lon_rad")),
        ("dvl", ("v_forward_mps", "v_right_mps")),
        ("reference", ("lat_rad", "lon_rad", "vE_mps", "vN_mps", "vU_mps", "pitch_rad", "roll_rad")),
    ):
        np.testing.assert_allclose(column(b.tables[name], "t_s"), column(a.tables[name], "t_s"), rtol=0, atol=1e-9)
        for c in cols:
            np.testing.assert_allclose(column(b.tables[name], c), column(a.tables[name], c), rtol=0, atol=1e-14)
    ra, rb = a.tables["reference"], b.tables["reference"]
    assert np.abs(column(rb, "h_m") - column(ra, "h_m")).max() < 1e-8
    assert (
        np.abs(np.mod(column(rb, "heading_rad") - column(ra, "heading_rad") + np.pi, 2 * np.pi) - np.pi).max() < 1e-14
    )
    assert (column(a.tables["dvl"], "speed_mps") < 0).any()  # at the mooring: noise makes some speeds negative
    for c in ("speed_mps", "drift_angle_rad"):
        np.testing.assert_allclose(column(b.tables["dvl"], c), column(a.tables["dvl"], c), rtol=0, atol=1e-14)
    for name in ("bdfix", "dvl"):
        sa, sb = a.meta.streams[name], b.meta.streams[name]
        assert (sb.interval_s, sb.phase_s, sb.latency_s) == (sa.interval_s, sa.phase_s, sa.latency_s)
        assert sb.noise == {k: v for k, v in sa.noise.items() if k != "drift_angle_noise_deg"}
    for key, value in a.meta.imu.noise.items():
        np.testing.assert_allclose(b.meta.imu.noise[key], value, rtol=1e-14)
    assert ros2.BDFIX_COLUMNS == bdfix.COLUMNS and ros2.DVL_COLUMNS == dvl.COLUMNS


def test_other_readers_read_the_exported_bag(round_trip):
    """Rerun's MCAP check, decoding every message's ROS 2 header stamp with its own cdr reader
    (the ros2_timestamp timeline), and the Foxglove app's indexed reader (where node and
    tests/mcap_js/node_modules are) read every topic of the exported bag."""
    bag = round_trip[1]
    res = subprocess.run(
        [viewer.rerun_executable(), "mcap", "check", "--full", str(bag)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "CI": "1"},
    )
    assert res.returncode == 0 and "ros2_timestamp" in res.stdout, res.stdout + res.stderr
    for topic in ros2.TOPICS.values():
        assert re.search(rf"^ok\s+\d+\s+\d+\s+{re.escape(topic)}\s", res.stdout, re.M), res.stdout
    if shutil.which("node") and (MCAP_JS / "node_modules" / "@mcap" / "core").is_dir():
        res = subprocess.run(
            [shutil.which("node"), MCAP_JS / "read_indexed.mjs", bag], capture_output=True, text=True, timeout=120
        )
        assert res.returncode == 0, res.stderr
        assert json.loads(res.stdout)["topics"] == {
            "/imu/data": 2000,
            "/bdfix/fix": 21,
            "/dvl/twist": 201,
            "/odom": 401,
        }


def test_the_imported_recording_replays(round_trip, tmp_path):
    cfg = write_yaml(
        tmp_path / "replay.yaml",
        {
            "extends": str(PAPER_BASE),
            "name": "ros2-replay",
            "recording": str(round_trip[2]),
            "duration_s": 20.0,
            "metrics": {"eval_start_s": 0.0},
            "rows": [{"name": "SINS/BDfix/DVL", "sensors": ["bdfix", "dvl"]}],
        },
    )
    res = invoke("validate", cfg)
    assert res.exit_code == 0, res.output


def test_the_imported_recording_scores_as_the_recording(round_trip):
    """A replay of the bag's recording scores as the replay of the recording it was exported from
    (SINS/BDfix/DVL, 20 s): measured, lengths within 5e-9 m and NEES, NIS within 6e-10 relative
    (the bag's nanosecond stamps and degrees move the numbers by rounding only)."""
    scored = {}
    for folder in round_trip[::2]:
        exp = batch_file.load(
            PAPER_BASE,
            [
                "duration_s=20",
                "metrics.eval_start_s=0",
                "monte_carlo_draws=[initial_errors]",
                "sensors=[bdfix, dvl]",
                f"recording={folder}",
            ],
        )[0].exp
        motion, s = execute.run_inputs(exp, 0)
        r = run_experiment(exp, 0, motion, s)
        scored[folder.name] = golden.scored(series.run_metrics(exp, r, series.series(exp, r, s))["metrics"])
    assert set(scored["sim"]) - set(scored["rec"]) == {"mean_nees_17"}  # no true error states in a bag
    d = golden.distance({"r": scored["rec"]}, {"r": {k: v for k, v in scored["sim"].items() if k in scored["rec"]}})
    assert d.within(1e-6, 1e-8), d.summary(1e-6)


def test_the_body_attitude_is_ros_flu_in_enu():
    """REP-103: a heading of 30 deg (clockwise from North) is a ROS yaw of 60 deg (from East,
    anticlockwise); the FLU x axis is the nose. Quaternion and back on random attitudes, away
    from the plane's origin (its ENU axes turn against the local level)."""
    pitch, roll, heading = np.deg2rad([10.0]), np.deg2rad([5.0]), np.deg2rad([30.0])
    c = np.asarray(attitude.euler_to_dcm(pitch, roll, heading))
    np.testing.assert_allclose(frames.euler_to_dcm(pitch, roll, heading), c, atol=1e-15)
    plane = frames.TangentPlane(np.deg2rad(30.0), np.deg2rad(120.0), 0.0)
    flu = frames.body_to_plane(plane, np.deg2rad([30.0]), np.deg2rad([120.0]), pitch, roll, heading)
    np.testing.assert_allclose(
        flu[0, :, 0],
        [np.sin(heading[0]) * np.cos(pitch[0]), np.cos(heading[0]) * np.cos(pitch[0]), np.sin(pitch[0])],
        atol=1e-15,
    )  # the nose
    x, y, z, w = frames.quaternion(flu)[0]
    assert np.rad2deg(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))) == pytest.approx(60.0, abs=1e-12)
    rng = np.random.default_rng(7)
    n = 200
    p, r, h = rng.uniform(-1.5, 1.5, n), rng.uniform(-3.1, 3.1, n), rng.uniform(0, 2 * np.pi, n)
    lat, lon = np.deg2rad(30.0 + rng.uniform(-1, 1, n)), np.deg2rad(120.0 + rng.uniform(-1, 1, n))
    q = frames.quaternion(frames.body_to_plane(plane, lat, lon, p, r, h))
    back = frames.attitude_of(plane, lat, lon, frames.rotation(q))
    np.testing.assert_allclose(
        np.asarray(attitude.euler_to_dcm(*back)), np.asarray(attitude.euler_to_dcm(p, r, h)), atol=1e-14
    )
    enu = plane.to_enu(lat, lon, np.full(n, 12.0))
    np.testing.assert_allclose(np.column_stack(plane.to_geodetic(enu))[:, :2], np.column_stack([lat, lon]), atol=1e-15)


def _stamp(ns: int) -> dict:
    return {"stamp": {"sec": ns // NS, "nanosec": ns % NS}, "frame_id": "base_link"}


def write_bag(path, imu_ns=None, odom_from=0):
    """A 4 s bag: a level IMU at rest at 100 Hz, fixes at 1 Hz (the first without a fix), a DVL
    body velocity at 5 Hz, Odometry at 10 Hz from 0.05 s before the IMU, at a heading of 30 deg."""
    imu_ns = [T0 + k * DT for k in range(400)] if imu_ns is None else imu_ns
    yaw = np.deg2rad(60.0)  # ROS yaw: heading 30 deg
    q = {"x": 0.0, "y": 0.0, "z": np.sin(yaw / 2), "w": np.cos(yaw / 2)}
    v = {"x": 2.0, "y": -0.1, "z": 0.0}
    messages = [
        (
            T0 + k * DT,
            "/imu",
            msgs.IMU,
            {  # logged in order, whatever the stamps
                "header": _stamp(ns),
                "orientation_covariance": [-1.0] + [0.0] * 8,
                "angular_velocity": {"x": 0.0, "y": 0.0, "z": 1e-5},
                "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 9.79},
            },
        )
        for k, ns in enumerate(imu_ns)
    ]
    messages += [
        (
            ns,
            "/fix",
            msgs.NAVSATFIX,
            {
                "header": _stamp(ns),
                "status": {"status": -1 if k == 0 else 0, "service": 1},
                "latitude": 30.0 + 1e-6 * k,
                "longitude": 120.0,
                "altitude": 5.0,
                "position_covariance": [4.0, 0, 0, 0, 4.0, 0, 0, 0, 9.0],
                "position_covariance_type": 2,
            },
        )
        for k, ns in enumerate(T0 - DT + k * NS for k in range(4))
    ]
    messages += [
        (ns, "/dvl", msgs.TWIST, {"header": _stamp(ns), "twist": {"twist": {"linear": v}}})
        for ns in (T0 - DT + k * 200_000_000 for k in range(20))
    ]
    messages += [
        (
            ns,
            "/odom",
            msgs.ODOMETRY,
            {
                "header": {**_stamp(ns), "frame_id": "odom"},
                "child_frame_id": "base_link",
                "pose": {"pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": q}},
                "twist": {"twist": {"linear": {"x": 0.0, "y": 0.0, "z": 0.0}}},
            },
        )
        for ns in (T0 - DT - 50_000_000 + k * 100_000_000 for k in range(odom_from, 41))
    ]
    with open(path, "wb") as fh, Writer(fh) as writer:
        schemas = {t: writer.register_msgdef(t, msgs.SCHEMAS[t]) for t in msgs.SCHEMAS}
        for ns, topic, t, m in sorted(messages, key=lambda m: m[0]):
            writer.write_message(topic, schemas[t], m, log_time=ns, publish_time=ns)
    return path


TOPIC_MAP = {
    "imu": {"topic": "/imu", "rate_hz": 100},
    "bdfix": {"topic": "/fix"},
    "dvl": {"topic": "/dvl"},
    "reference": {"topic": "/odom", "origin": ORIGIN},
    "provenance": "tests/test_import_ros2.py",
    "licence": "CC0",
}


def test_a_bag_written_with_the_ros2_schemas_imports(tmp_path):
    bag, tmap = write_bag(tmp_path / "b.mcap"), write_yaml(tmp_path / "map.yaml", TOPIC_MAP)
    res = invoke("import", "ros2", bag, "--topics", tmap, "--out", tmp_path / "rec")
    assert res.exit_code == 0, res.output
    rec = recording.read(tmp_path / "rec")
    imu, fix, ref, vel = (rec.tables[n] for n in ("imu", "bdfix", "reference", "dvl"))
    np.testing.assert_allclose(
        column(imu, "t_s"), np.arange(1, 401) / 100.0, atol=1e-12
    )  # origin: the first IMU stamp - 10 ms
    np.testing.assert_allclose(column(fix, "t_s"), [1.0, 2.0, 3.0], atol=1e-12)  # the no-fix message left out
    np.testing.assert_allclose(column(fix, "lat_deg"), [30.000001, 30.000002, 30.000003], rtol=0, atol=1e-12)
    assert rec.meta.streams["bdfix"].noise == {"noise_m": 2.0} and rec.meta.streams["bdfix"].interval_s == 1.0
    assert rec.meta.streams["dvl"].interval_s == 0.2 and rec.meta.streams["dvl"].phase_s == 0.0
    assert column(ref, "t_s")[0] == 0.0 and column(ref, "t_s")[1] == pytest.approx(0.05)  # interpolated at t = 0
    np.testing.assert_allclose(column(ref, "heading_rad"), np.deg2rad(30.0), atol=1e-12)
    np.testing.assert_allclose(column(ref, "lat_rad"), np.deg2rad(30.0), atol=1e-15)
    np.testing.assert_allclose(column(ref, "h_m"), 5.0, atol=1e-8)
    np.testing.assert_allclose(column(vel, "v_right_mps"), 0.1)  # FLU y -0.1 (to the right)
    np.testing.assert_allclose(column(vel, "drift_angle_rad"), np.arctan2(0.1, 2.0))
    cfg = write_yaml(
        tmp_path / "replay.yaml",
        {
            "extends": str(PAPER_BASE),
            "name": "bag",
            "recording": "rec",
            "duration_s": 3.0,
            "metrics": {"eval_start_s": 0.0},
            "rows": [{"name": "SINS/BDfix/DVL", "sensors": ["bdfix", "dvl"]}],
        },
    )
    res = invoke("validate", cfg)
    assert res.exit_code == 0, res.output


def test_a_reference_starting_after_the_imu_moves_the_time_origin(tmp_path):
    """t = 0 is the reference's first stamp (here 0.34 s after the first IMU stamp) where the next
    IMU message is within one IMU interval: the IMU messages and the streams before it are left out."""
    bag, tmap = write_bag(tmp_path / "b.mcap", odom_from=4), write_yaml(tmp_path / "map.yaml", TOPIC_MAP)
    res = invoke("import", "ros2", bag, "--topics", tmap, "--out", tmp_path / "rec")
    assert res.exit_code == 0, res.output
    rec = recording.read(tmp_path / "rec")
    np.testing.assert_allclose(column(rec.tables["imu"], "t_s"), np.arange(1, 366) / 100.0, atol=1e-12)
    np.testing.assert_allclose(column(rec.tables["bdfix"], "t_s"), [0.65, 1.65, 2.65], atol=1e-12)
    assert column(rec.tables["reference"], "t_s")[0] == 0.0 and rec.meta.streams["dvl"].phase_s == 0.05
    assert "ROS time 1700000000.590000000 s" in rec.meta.time_origin


def test_irregular_imu_stamps_import_and_export_back(round_trip, tmp_path):
    """Jittered IMU stamps (and a dropped message) import as an irregular IMU (docs/recordings.md,
    "Irregular IMU intervals"); an irregular recording exports its increments over their own
    intervals as rates, and imports back within the stamps' nanosecond."""
    rng = np.random.default_rng(3)
    stamps = T0 + np.cumsum(rng.integers(4_000_000, 16_000_000, 400)) - 4_000_000
    bag = write_bag(tmp_path / "b.mcap", np.delete(stamps, 100).tolist())
    res = invoke(
        "import", "ros2", bag, "--topics", write_yaml(tmp_path / "map.yaml", TOPIC_MAP), "--out", tmp_path / "rec"
    )
    assert res.exit_code == 0, res.output
    t = column(recording.read(tmp_path / "rec").tables["imu"], "t_s")
    assert not recording.regular(t, 100.0) and t[0] == 0.01
    jittered = shutil.copytree(round_trip[0], tmp_path / "jittered")
    jitter_imu(jittered, np.random.default_rng(2))
    a = recording.read(jittered)
    assert invoke("export", "ros2", jittered, "--out", tmp_path / "j.mcap").exit_code == 0
    res = invoke(
        "import", "ros2", tmp_path / "j.mcap", "--topics", tmp_path / "j.topics.yaml", "--out", tmp_path / "back"
    )
    assert res.exit_code == 0, res.output
    b = recording.read(tmp_path / "back")
    ta, tb = column(a.tables["imu"], "t_s"), column(b.tables["imu"], "t_s")
    assert np.abs(ta - tb).max() < 1e-9 and not recording.regular(tb, 100.0)
    for inc, rate in zip(*recording.IMU_COLUMNS.values()):
        x = np.column_stack([column(a.tables["imu"], inc.format(c)) for c in "xyz"])
        y = (
            np.column_stack([column(b.tables["imu"], rate.format(c)) for c in "xyz"])
            * recording.intervals(tb, 100.0)[:, None]
        )
        np.testing.assert_allclose(y @ frames.FLU.T, x, rtol=1e-6, atol=1e-20)  # 1 ns in 4 ms: 2.5e-7


BAD = {  # case: (make the bag, change the map, what the line says)
    "not an MCAP file": (lambda p: (p.write_text("not a bag\n"), p)[1], None, ["b.mcap: not an MCAP file"]),
    "a truncated bag": (
        lambda p: (p.write_bytes(write_bag(p).read_bytes()[: p.stat().st_size // 2]), p)[1],
        None,
        ["b.mcap: not a readable MCAP file"],
    ),
    "a mapped topic absent": (
        write_bag,
        lambda m: m["dvl"].update(topic="/nope"),
        ["topic /nope: not in the bag", "dvl"],
    ),
    "a topic of the wrong type": (
        write_bag,
        lambda m: m.pop("dvl") and m["bdfix"].update(topic="/dvl"),
        ["topic /dvl: geometry_msgs/msg/TwistWithCovarianceStamped, not sensor_msgs/msg/NavSatFix"],
    ),
    "a topic mapped twice": (
        write_bag,
        lambda m: m["dvl"].update(topic="/imu"),
        ["map.yaml: dvl.topic: /imu is also imu's"],
    ),
    "a bad map key": (write_bag, lambda m: m["imu"].update(rate_hz=-100), ["map.yaml: imu.rate_hz:", "greater than 0"]),
    "an unknown key": (write_bag, lambda m: m.update(colour="red"), ["map.yaml: colour: unknown key"]),
    "a missing key": (write_bag, lambda m: m["reference"].pop("origin"), ["map.yaml: reference.origin: required key"]),
    "stamps going back": (
        lambda p: write_bag(p, [T0 + k * DT for k in range(400) if k != 5] + [T0 + 5 * DT]),
        None,
        ["topic /imu, message 400: stamp", "stamps must increase"],
    ),
    "an IMU gap": (
        lambda p: write_bag(p, [T0 + k * DT for k in range(400) if k not in (7, 8)]),
        None,
        ["topic /imu, message 8: a gap of 0.03 s before it (longer than imu.max_interval_s, 0.025 s)"],
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_bag_or_map_is_one_line_and_leaves_nothing(tmp_path, case):
    make, change, words = BAD[case]
    bag = make(tmp_path / "b.mcap")
    topic_map = {k: dict(v) if isinstance(v, dict) else v for k, v in TOPIC_MAP.items()}
    if change:
        change(topic_map)
    res = invoke(
        "import", "ros2", bag, "--topics", write_yaml(tmp_path / "map.yaml", topic_map), "--out", tmp_path / "rec"
    )
    lines = res.output.strip().splitlines()
    assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert all(w in lines[0] for w in words), lines[0]
    assert not (tmp_path / "rec").exists(), res.output
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folder left


def test_an_out_folder_with_files_is_refused(round_trip, tmp_path):
    (tmp_path / "rec").mkdir()
    (tmp_path / "rec" / "x.txt").write_text("mine")
    res = invoke(
        "import",
        "ros2",
        round_trip[1],
        "--topics",
        round_trip[1].with_name("sim.topics.yaml"),
        "--out",
        tmp_path / "rec",
    )
    assert res.exit_code == 2 and "exists and is not an empty folder" in res.output
    assert [p.name for p in (tmp_path / "rec").iterdir()] == ["x.txt"]


@pytest.mark.parametrize("case", ["not a recording", "a folder as --out"])
def test_a_bad_export_is_one_line(round_trip, tmp_path, case):
    rec, out = (tmp_path, tmp_path / "b.mcap") if case == "not a recording" else (round_trip[0], tmp_path)
    res = invoke("export", "ros2", rec, "--out", out)
    lines = res.output.strip().splitlines()
    assert (
        res.exit_code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {rec if out != tmp_path else '--out'}")
    )
    assert not (tmp_path / "b.mcap").exists()


def test_import_and_export_ros2_import_no_jax(round_trip, no_jax, tmp_path):
    sim, bag, _ = round_trip
    out = navbench("export", "ros2", sim, "--out", tmp_path / "b.mcap", env=no_jax)
    assert out.returncode == 0 and "unimportable" not in out.stderr, out.stderr
    back = navbench(
        "import",
        "ros2",
        tmp_path / "b.mcap",
        "--topics",
        tmp_path / "b.topics.yaml",
        "--out",
        tmp_path / "r",
        env=no_jax,
    )
    assert back.returncode == 0 and "unimportable" not in back.stderr, back.stderr
    assert (tmp_path / "b.mcap").read_bytes() == bag.read_bytes()  # the export is deterministic
    assert yaml.safe_load((tmp_path / "r" / "recording.yaml").read_text())["imu"]["axes"] == "FLU"
