"""`navbench import akit` (issue 21 item 5, docs/real-data.md) on a small synthetic trajectory in
A-KIT's own CSV format, written here from a simulated recording with A-KIT's distortions (times
linspace(0, T, rows), the IMU's y axis negated, the GT 1.8 m ahead of the IMU, the DVL's body
velocity at its lever arm): the
import replays as the recording it was made from; the lags are measured; every bad trajectory is
refused in one line and leaves nothing."""

import numpy as np
import pytest
import yaml

from helpers import PAPER_BASE, assert_import_refused, navbench, scored
from navbench import config, store
from navbench.imports import akit
from navbench.physics import attitude
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording
from navbench.sensors import simulation

MOVING = [
    "duration_s=61",
    "metrics.eval_start_s=0",
    "dvl.interval_s=1.0",  # from rest, a new acceleration every 10 s
    "trajectory.segments=[{start_s: 0, end_s: 10, accel_east_mps2: 0.1, accel_north_mps2: 0.1},"
    "{start_s: 10, end_s: 20, accel_east_mps2: -0.05, accel_north_mps2: 0.02},"
    "{start_s: 20, end_s: 30, accel_east_mps2: 0.02, accel_north_mps2: -0.08},"
    "{start_s: 30, end_s: 40, accel_east_mps2: 0.06, accel_north_mps2: 0.04},"
    "{start_s: 40, end_s: 50, accel_east_mps2: -0.08, accel_north_mps2: -0.03},"
    "{start_s: 50, end_s: 61, accel_east_mps2: 0.01, accel_north_mps2: 0.05}]",
]
FRD = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])  # FRD = FRD @ RFU (and back)


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """A 61 s recording whose reference is cut to A-KIT's whole seconds (the epochs an import has)."""
    folder = tmp_path_factory.mktemp("rec")
    exp = config.load(PAPER_BASE, MOVING)
    recording.write(folder, exp, simulation.recording_tables(exp), "tests/test_import_akit.py")
    ref = recording.read_csv(folder / "reference.csv")
    keep = np.flatnonzero(np.abs(ref.data[:, 0] - np.round(ref.data[:, 0])) < 1e-9)
    data = ref.data[keep]
    data[:, 0] = np.round(data[:, 0])
    store.write_csv(folder / "reference.csv", ref.columns, data)
    return folder


def _linspace(rows, interval):
    return np.linspace(0.0, rows * interval, rows)  # A-KIT's Time column: not the clock


def _write(path, head, columns):
    lines = [",".join(head)] + [",".join(repr(float(v)) for v in row) for row in np.column_stack(columns)]
    path.write_text("\n".join(lines) + "\n")


def _at_gt(r):
    """The reference (at the IMU) moved to A-KIT's GT point: akit.at_imu inverted by fixed-point
    iteration (its position step depends on the latitude and height it starts from)."""
    euler = (r["roll_rad"], r["pitch_rad"], r["heading_rad"])
    c_bn, rates = akit.dcm(*euler), akit.body_rates(r["t_s"], *euler)
    want = (r["lat_rad"], r["lon_rad"], r["h_m"], np.column_stack([r["vN_mps"], r["vE_mps"], -r["vU_mps"]]))
    gt = want
    for _ in range(4):
        gt = tuple(g - (moved - w) for g, moved, w in zip(gt, akit.at_imu(*gt, c_bn, rates), want))
    return gt


def _akit(rec, folder, imu_lag_s=0.0, dvl_lag_samples=0):
    """The recording rec as an A-KIT trajectory folder: the IMU sample stamped t + imu_lag_s is
    the reference's t (a multiple of 0.01 s, <= 0), the DVL row k is the recording's sample k +
    dvl_lag_samples."""
    ref, imu, dvl = (recording.read_csv(rec / f"{n}.csv") for n in ("reference", "imu", "dvl"))
    r = {c: ref.data[:, j] for j, c in enumerate(ref.columns)}
    folder.mkdir()
    lat, lon, h, v_ned = _at_gt(r)
    _write(
        folder / "GT_trajectory1.csv",
        akit.GT_COLUMNS,
        [_linspace(len(ref.data), 1.0), lon, lat, h, *v_ned.T, r["roll_rad"], r["pitch_rad"], r["heading_rad"]],
    )
    rates = imu.data[:, 1:] * 100.0  # the increments' rates, RFU
    rates = np.vstack([rates[:1], rates])[round(-imu_lag_s * 100) :]  # row 0 covers the interval before t = 0
    gyro, acc = rates[:, :3] @ FRD.T, rates[:, 3:] @ FRD.T
    _write(
        folder / "IMU_trajectory1.csv",
        akit.IMU_COLUMNS,
        [_linspace(len(rates), 0.01), *(acc * akit.AXIS_SIGNS).T, *(gyro * akit.AXIS_SIGNS).T],
    )
    d = {c: dvl.data[dvl_lag_samples:, j] for j, c in enumerate(dvl.columns)}
    at = {k: np.interp(d["t_s"], r["t_s"], r[f"{k}_rad"]) for k in ("pitch", "roll", "heading")}
    course = at["heading"] + d["drift_angle_rad"]
    v_n = np.column_stack([d["speed_mps"] * np.sin(course), d["speed_mps"] * np.cos(course), 0.0 * course])
    c_bn = np.asarray(attitude.euler_to_dcm(at["pitch"], at["roll"], at["heading"]))
    v_b = np.einsum("kji,kj->ki", c_bn, v_n) @ FRD.T  # FRD body velocity at the IMU
    imu_t = np.arange(len(gyro)) / 100.0 - imu_lag_s
    v_b += np.cross(akit.window_mean(imu_t, gyro, d["t_s"]), akit.DVL_LEVER_ARM_M)  # at the DVL
    _write(folder / "DVL_trajectory1.csv", akit.DVL_COLUMNS, [_linspace(len(v_b), 1.0), *v_b.T])
    return folder


def _replay(folder):
    over = [
        "duration_s=59",
        "metrics.eval_start_s=0",
        "sensors=[dvl]",
        "monte_carlo_draws=[initial_errors]",
        f"recording={folder}",
        "initial_errors.lat_deg=0",
        "initial_errors.lon_deg=0",
    ]
    exp = batch_file.load(PAPER_BASE, over)[0].exp
    return scored(exp, 0, *execute.run_inputs(exp, 0))


def test_an_imported_trajectory_replays_as_the_recording_it_was_made_from(simulated, tmp_path, no_jax):
    """The import runs without JAX and, given the lags (0: measured, they come out within 0.01 s,
    test_the_import_measures_the_lags), replays as the original within 1e-6 m (the rates times
    0.01 s, the GT moved to the IMU, the DVL's velocity turned, moved and levelled: rounding only;
    measured, 0 m on every scored length)."""
    folder = _akit(simulated, tmp_path / "Trajectory1")
    proc = navbench(
        "import", "akit", folder, "--out", tmp_path / "imported", "--imu-lag-s", "0", "--dvl-lag-s", "0", env=no_jax
    )
    assert proc.returncode == 0 and proc.stdout.count("wrote ") == 4, proc.stderr
    meta = yaml.safe_load((tmp_path / "imported" / "recording.yaml").read_text())
    assert "IMU lag +0.00 s (given)" in meta["provenance"] and "DVL lag +0.00 s (given)" in meta["provenance"]
    assert meta["imu"] == {"rate_hz": 100.0, "axes": "FRD", "quantity": "rates"} and "no licence" in meta["licence"]
    imported, original = _replay(tmp_path / "imported"), _replay(simulated)
    assert set(imported) == set(original) - {"mean_nees_17"}  # no true sensor errors in a real log
    diff = {k: abs(imported[k] - original[k]) for k in imported if k.endswith("_m")}
    assert max(diff.values()) < 1e-6, diff


def test_the_import_measures_the_lags(simulated, tmp_path):
    """An IMU stamped 0.42 s early and a DVL one sample late are found as such: measured -0.41 s
    (the rate of the interval ending at t against 1 s windows centred on the GT's epochs: half a
    sample, rounded up) and +0.97 s (the DVL's noise, 0.01 m/s, moves its correlation peak); the
    reference then starts at the first whole second the IMU covers."""
    folder = _akit(simulated, tmp_path / "Trajectory1", imu_lag_s=-0.42, dvl_lag_samples=1)
    meta, tables = akit.convert(folder)
    imu, dvl = (float(meta["provenance"].split(f"{s} lag ")[1].split(" s")[0]) for s in ("IMU", "DVL"))
    assert abs(imu + 0.42) <= 0.0101 and abs(dvl - 1.0) <= 0.035, meta["provenance"]
    assert tables["reference"].data[0, 0] == 0.0 and tables["imu"].data[0, 0] == 0.01
    assert "row 2" in meta["time_origin"]  # the GT's t = 1 s: the IMU starts at 0.42 s


def _edit(name, fn):
    def damage(folder):
        path = folder / f"{name}_trajectory1.csv"
        path.write_text(fn(path.read_text())) if fn else path.unlink()

    return damage


def _cell(row, col, fn):
    """A change of the text of a CSV: cell (data row, column index) through fn."""

    def change(text):
        lines = text.splitlines()
        cells = lines[row].split(",")
        cells[col] = fn(cells[col], lines[row + 1].split(",")[col])
        lines[row] = ",".join(cells)
        return "\n".join(lines) + "\n"

    return change


BAD = {  # class: (damage, words of the one line)
    "a missing file": (_edit("DVL", None), ["DVL_trajectory1.csv: file not found"]),
    "a missing column": (
        _edit("GT", lambda s: s.replace("V East [m/s]", "V East")),
        ["GT_trajectory1.csv: column V East [m/s]: missing"],
    ),
    "not a number": (
        _edit("IMU", _cell(3, 2, lambda v, _: "abc")),
        ["IMU_trajectory1.csv: column ACC Y [m/s^2], row 3: 'abc' is not a number"],
    ),
    "times going back": (
        _edit("DVL", _cell(5, 0, lambda v, after: after)),
        ["DVL_trajectory1.csv: column Time [s], row 6", "time goes back or repeats"],
    ),
    "uneven times": (
        _edit("GT", _cell(3, 0, lambda v, _: repr(float(v) + 0.01))),
        ["GT_trajectory1.csv: column Time [s], row", "not evenly spaced"],
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_trajectory_is_refused_in_one_line_and_leaves_nothing(simulated, tmp_path, case):
    damage, words = BAD[case]
    folder = _akit(simulated, tmp_path / "Trajectory1")
    damage(folder)
    assert_import_refused("akit", folder, tmp_path / "imported", words)


def test_bfab8a0s_gt_is_refused(simulated, tmp_path):
    """The GT of commit bfab8a0 (pitch of the other sign) fails the gravity check in one line."""
    folder = _akit(simulated, tmp_path / "Trajectory1")
    gt = akit.read_csv(folder / "GT_trajectory1.csv", akit.GT_COLUMNS)
    gt[:, 8] = -gt[:, 8]
    _write(folder / "GT_trajectory1.csv", akit.GT_COLUMNS, gt.T)
    with pytest.raises(config.ConfigError, match=r"IMU_trajectory1.csv: column ACC X \[m/s\^2\]: correlation -"):
        akit.convert(folder, 0.0, 0.0)


def test_a_sweep_over_recordings_names_them_relative_to_its_file(simulated, tmp_path):
    """configs/real/akit_dvl.yaml sweeps `recording`: its folders are relative to the config file,
    as a top-level `recording:` is."""
    (tmp_path / "configs").mkdir()
    cfg = tmp_path / "configs" / "sweep.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "extends": str(PAPER_BASE),
                "name": "s",
                "duration_s": 30.0,
                "sensors": ["dvl"],
                "monte_carlo_draws": ["initial_errors"],
                "metrics": {"eval_start_s": 0.0},
                "sweep": {"grid": {"recording": [f"../{simulated.name}"]}},
            }
        )
    )
    (tmp_path / simulated.name).symlink_to(simulated)
    runs = batch_file.load(cfg, [])
    assert [r.exp.recording for r in runs] == [str(tmp_path / "configs" / f"../{simulated.name}")]


def test_a_sweep_over_recordings_is_plotted_by_their_folder_names():
    from navbench.report import figures
    from navbench.report.records import AggregatedLine, MetricStatistics

    metrics = dict.fromkeys(figures.SWEPT, MetricStatistics(1.0, 0.0, 1.0, 1.0))
    groups = [
        AggregatedLine(
            "s",
            "EKF",
            {"recording": f"/x/configs/real/../../data/real/akit-traj{n}"},
            runs=1,
            diverged=0,
            metrics=metrics,
        )
        for n in (1, 2)
    ]
    fig = figures.sweep_figure(groups)
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["akit-traj1", "akit-traj2"]
