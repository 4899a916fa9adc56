"""The A-KIT AUV logs (github.com/ansfl/A-KIT, Snapir AUV: iXblue Phins IMU at 100 Hz, Teledyne RDI
DVL at 1 Hz, post-processed Delph INS as the ground truth at 1 Hz) as a recording (docs/real-data.md,
docs/recordings.md). A trajectory folder holds IMU_trajectoryN.csv (bfab8a0's: the only IMU version
obtainable), GT_trajectoryN.csv and DVL_trajectoryN.csv (42af1b1's: its corrected GT and DVL).

The corrections measured in docs/real-data.md, applied here:
- every file's Time column is linspace(0, 400, rows), not the clock: rows are re-timed at the
  nominal rates (the GT and DVL at 1 s, the IMU at 0.01 s);
- the IMU's y axis is negated (gyro and accelerometer): its axes are x forward, y left, z down;
- the IMU and the DVL lag the GT by amounts that differ between trajectories: each is measured
  here by cross-correlation with the GT (the gyro's z rate against the GT's, the DVL's forward
  velocity against the GT's) unless given;
- the GT is at a point 1.8 m ahead of the IMU: its position and velocity are moved to the IMU's
  (the reference navbench scores against); the DVL's velocity is moved to the IMU's point (the
  gyro's 1 s mean rate times the measured lever arm: navbench's recordings have none) and
  levelled with the GT's roll and pitch into navbench's horizontal speed and drift angle
  (navbench.sensors.dvl): no heading enters it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from navbench.config import ConfigError
from navbench.imports import write_recording
from navbench.physics import earth
from navbench.recordings import recording, recording_csv

IMU_RATE_HZ, GT_INTERVAL_S = 100.0, 1.0
IMU_COLUMNS = (
    "Time [s]",
    "ACC X [m/s^2]",
    "ACC Y [m/s^2]",
    "ACC Z [m/s^2]",
    "GYRO X [rad/s]",
    "GYRO Y [rad/s]",
    "GYRO Z [rad/s]",
)
GT_COLUMNS = (
    "Time [s]",
    "Longitude [rad]",
    "Latitude [rad]",
    "Altitude [m]",
    "V North [m/s]",
    "V East [m/s]",
    "V Down [m/s]",
    "Roll [rad]",
    "Pitch [rad]",
    "Yaw [rad]",
)
DVL_COLUMNS = ("Time [s]", "DVL X [m/s]", "DVL Y [m/s]", "DVL Z [m/s]")
AXIS_SIGNS = np.array([1.0, -1.0, 1.0])  # the IMU's (x, y, z) times these are FRD
# measured (docs/real-data.md), FRD: the IMU from the GT's point (the accelerometers' rotational terms), and
# the DVL from the IMU (its velocity against the IMU's point)
IMU_FROM_GT_M = np.array([-1.79, 0.0, 0.72])
DVL_LEVER_ARM_M = np.array([-0.10, 0.0, -0.16])
MAX_LAG_S, LAG_STEP_S = 3.0, 0.01  # the lags searched: -3 s to +3 s in IMU intervals
MIN_CORRELATION = 0.5  # below it a lag or an axis check is not measured: refused
EVEN_TOLERANCE = 1e-6  # relative spread of the Time column's steps (linspace)
G0 = 9.8


def read_csv(path: Path, columns: tuple[str, ...]) -> np.ndarray:
    """An A-KIT CSV as an array of its columns (in the given order): every cell a finite number
    (recording_csv.read_csv), the Time column evenly spaced and increasing."""
    if not path.is_file():
        raise ConfigError(f"{path}: file not found (an A-KIT trajectory folder)")
    table = recording_csv.read_csv(path)
    for name in columns:
        if name not in table.columns:
            raise ConfigError(f"{path}: column {name}: missing")
    if table.data.shape[0] < 3:
        raise ConfigError(f"{path}: {table.data.shape[0]} rows (an A-KIT trajectory has hundreds)")
    data = table.data[:, [table.columns.index(c) for c in columns]]
    step = np.diff(data[:, 0])
    if (step <= 0).any():
        k = int(np.argmax(step <= 0))
        raise ConfigError(
            f"{path}: column {columns[0]}, row {k + 2}: time goes back or repeats: "
            f"{data[k + 1, 0]!r} after {data[k, 0]!r}"
        )
    if np.ptp(step) > EVEN_TOLERANCE * np.mean(step):
        k = int(np.argmax(np.abs(step - np.mean(step))))
        raise ConfigError(
            f"{path}: column {columns[0]}, row {k + 2}: not evenly spaced (A-KIT's times are "
            "linspace(0, T, rows), re-timed at the nominal rate)"
        )
    return data


def dcm(roll, pitch, yaw):
    """C_b^n (NED, FRD body) of the GT's Euler angles, (N, 3, 3)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.stack(
        [
            np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
            np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
            np.stack([-sp, cp * sr, cp * cr], -1),
        ],
        -2,
    )


def body_rates(t, roll, pitch, yaw):
    """The GT's FRD body rates (rad/s, (N, 3)) from its Euler angles' rates (central differences)."""
    dr, dp, dy = (np.gradient(a, t) for a in (roll, pitch, np.unwrap(yaw)))
    return np.column_stack(
        [
            dr - dy * np.sin(pitch),
            dp * np.cos(roll) + dy * np.sin(roll) * np.cos(pitch),
            -dp * np.sin(roll) + dy * np.cos(roll) * np.cos(pitch),
        ]
    )


def window_mean(t, x, centres, width=GT_INTERVAL_S):
    """The mean of the samples x (N, k) at times t within width/2 of each centre."""
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), x]), 0)
    i0, i1 = np.searchsorted(t, centres - width / 2), np.searchsorted(t, centres + width / 2)
    return (c[i1] - c[i0]) / np.maximum(i1 - i0, 1)[:, None]


def _best_lag(score) -> tuple[float, float]:
    """The lag (s, on the LAG_STEP_S grid within MAX_LAG_S) of the largest score(lag), and that score."""
    lags = np.arange(-round(MAX_LAG_S / LAG_STEP_S), round(MAX_LAG_S / LAG_STEP_S) + 1) * LAG_STEP_S
    scores = np.array([score(lag) for lag in lags])
    k = int(np.nanargmax(scores))
    return round(float(lags[k]), 2), float(scores[k])


def _corr(a, b) -> float:
    return float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else math.nan


def imu_lag(gt_t, gt_rates, imu_t, imu_rates) -> tuple[float, float]:
    """l (s): the IMU sample stamped t + l is the GT's epoch t, by the correlation of the gyro's
    1 s means with the GT's z rate (the first and last 3 s left out); and that correlation."""
    inner = (gt_t > gt_t[0] + MAX_LAG_S) & (gt_t < gt_t[-1] - MAX_LAG_S)
    return _best_lag(
        lambda lag: _corr(window_mean(imu_t, imu_rates[:, 2:], gt_t[inner] + lag)[:, 0], gt_rates[inner, 2])
    )


def dvl_lag(gt_t, gt_forward, dvl_t, dvl_forward) -> tuple[float, float]:
    """L (s): the DVL sample stamped t is the GT's time t + L, by the correlation of the forward
    velocities (the GT's interpolated; dvl_forward(L): the DVL's at the IMU's point); and that
    correlation."""
    inner = (dvl_t > gt_t[0] + MAX_LAG_S) & (dvl_t < gt_t[-1] - MAX_LAG_S)
    return _best_lag(lambda lag: _corr(dvl_forward(lag)[inner], np.interp(dvl_t[inner] + lag, gt_t, gt_forward)))


def at_the_imu(dvl_body, imu_t, gyro, t):
    """The DVL's FRD velocities (N, 3) at times t (the GT's clock) moved to the IMU's point."""
    return dvl_body - np.cross(window_mean(imu_t, gyro, t), DVL_LEVER_ARM_M)


def _check_axes(path: Path, gt_t, imu_t, acc, roll, pitch):
    """Gravity in the corrected accelerometer against the GT's roll and pitch (x: g sin(pitch),
    y: -g sin(roll) cos(pitch)): a positive correlation each, else the wrong file version."""
    f = window_mean(imu_t, acc, gt_t)
    for axis, want, column in ((0, G0 * np.sin(pitch), "ACC X"), (1, -G0 * np.sin(roll) * np.cos(pitch), "ACC Y")):
        c = _corr(f[:, axis], want)
        if not c > MIN_CORRELATION:
            raise ConfigError(
                f"{path}: column {column} [m/s^2]: correlation {c:.2f} with gravity by the GT's attitude "
                "after the axis correction (expected bfab8a0's IMU with 42af1b1's GT)"
            )


def at_imu(lat, lon, h, v_ned, c_bn, rates):
    """The GT's position and NED velocity moved from its point to the IMU's (IMU_FROM_GT_M, turned
    by the GT's attitude; the velocity's rotational term from the GT's own body rates)."""
    d_n = np.einsum("kij,j->ki", c_bn, IMU_FROM_GT_M)
    r_m, r_n = earth.radii(lat, xp=np)
    v = v_ned + np.einsum("kij,kj->ki", c_bn, np.cross(rates, IMU_FROM_GT_M))
    return lat + d_n[:, 0] / (r_m + h), lon + d_n[:, 1] / ((r_n + h) * np.cos(lat)), h - d_n[:, 2], v


def convert(
    folder: Path, imu_lag_s: float | None = None, dvl_lag_s: float | None = None
) -> tuple[dict, dict[str, recording.Table]]:
    """recording.yaml's content and the tables of the A-KIT trajectory folder (its files
    IMU_/GT_/DVL_trajectoryN.csv); the lags measured where not given."""
    name, paths = _files(Path(folder))
    imu = read_csv(paths["IMU"], IMU_COLUMNS)
    gt = read_csv(paths["GT"], GT_COLUMNS)
    dvl = read_csv(paths["DVL"], DVL_COLUMNS)
    gt_t, dvl_t0 = np.arange(len(gt)) * GT_INTERVAL_S, np.arange(len(dvl)) * GT_INTERVAL_S
    imu_t0 = np.arange(len(imu)) / IMU_RATE_HZ
    acc, gyro = imu[:, 1:4] * AXIS_SIGNS, imu[:, 4:7] * AXIS_SIGNS
    lon, lat, h, v_ned, (roll, pitch, yaw) = gt[:, 1], gt[:, 2], gt[:, 3], gt[:, 4:7], gt[:, 7:10].T
    c_bn, rates = dcm(roll, pitch, yaw), body_rates(gt_t, roll, pitch, yaw)
    lat, lon, h, v_ned = at_imu(lat, lon, h, v_ned, c_bn, rates)
    measured = {}
    imu_lag_s, dvl_lag_s = (None if v is None else round(v, 2) for v in (imu_lag_s, dvl_lag_s))
    if imu_lag_s is None:
        imu_lag_s, measured["imu"] = imu_lag(gt_t, rates, imu_t0, gyro)
    imu_t = imu_t0 - imu_lag_s  # on the GT's clock
    if dvl_lag_s is None:
        dvl_lag_s, measured["dvl"] = dvl_lag(
            gt_t,
            np.einsum("kji,kj->ki", c_bn, v_ned)[:, 0],
            dvl_t0,
            lambda lag: at_the_imu(dvl[:, 1:4], imu_t, gyro, dvl_t0 + lag)[:, 0],
        )
    for stream, c in measured.items():
        if not c > MIN_CORRELATION:
            raise ConfigError(
                f"{paths[stream.upper()]}: its lag against the GT is not measurable (best correlation "
                f"{c:.2f}): give --{stream}-lag-s"
            )
    _check_axes(paths["IMU"], gt_t, imu_t, acc, roll, pitch)
    k0 = max(0, math.ceil(round(imu_t[0] - 1.0 / IMU_RATE_HZ, 9)))  # the first GT epoch the IMU covers
    t0 = k0 * GT_INTERVAL_S
    end = gt_t[-1] - t0
    keep = np.flatnonzero(np.round((imu_t - t0) * IMU_RATE_HZ) >= 1)
    imu_table = recording.Table(
        ("t_s", *(f"omega_{a}_radps" for a in "xyz"), *(f"f_{a}_mps2" for a in "xyz")),
        np.column_stack([np.arange(1, len(keep) + 1) / IMU_RATE_HZ, gyro[keep], acc[keep]]),
    )
    g = slice(k0, None)
    reference = recording.Table(
        recording.REFERENCE_COLUMNS,
        np.column_stack(
            [gt_t[g] - t0, lat[g], lon[g], h[g], v_ned[g, 1], v_ned[g, 0], -v_ned[g, 2], pitch[g], roll[g], yaw[g]]
        ),
    )
    d_t = np.round((dvl_t0 + dvl_lag_s - t0) * IMU_RATE_HZ) / IMU_RATE_HZ
    on = (d_t >= 0.0) & (d_t <= end)
    if not on.any():
        raise ConfigError(f"{paths['DVL']}: no sample within the GT's span after the lag of {dvl_lag_s:+.2f} s")
    dvl_table = _dvl_table(dvl[on, 1:4], d_t[on], t0, imu_t, gyro, gt_t, roll, pitch)
    phase = round(float(d_t[on][0] % GT_INTERVAL_S), 2) % GT_INTERVAL_S
    meta = _meta(name, k0, imu_lag_s, dvl_lag_s, measured, phase)
    return meta, {"imu": imu_table, "reference": reference, "dvl": dvl_table}


def _files(folder: Path) -> tuple[str, dict[str, Path]]:
    """The trajectory's name (trajectoryN) and its IMU, GT and DVL files."""
    found = sorted(folder.glob("IMU_trajectory*.csv"))
    if len(found) != 1:
        raise ConfigError(
            f"{folder}: IMU_trajectoryN.csv: file not found (an A-KIT trajectory folder)"
            if not found
            else f"{folder}: more than one IMU_trajectory*.csv"
        )
    name = found[0].stem.removeprefix("IMU_")
    return name, {k: folder / f"{k}_{name}.csv" for k in ("IMU", "GT", "DVL")}


def _dvl_table(v_frd, d_t, t0, imu_t, gyro, gt_t, roll, pitch) -> recording.Table:
    """dvl.csv: the DVL's velocities (FRD) at its times d_t (from t0 on the GT's clock) moved to the
    IMU's point and levelled with the GT's roll and pitch into speed and drift angle."""
    at = lambda x: np.interp(d_t + t0, gt_t, x)  # noqa: E731  the GT's roll and pitch at the DVL's times
    sp, cp, sr, cr = np.sin(at(pitch)), np.cos(at(pitch)), np.sin(at(roll)), np.cos(at(roll))
    vx, vy, vz = at_the_imu(v_frd, imu_t, gyro, d_t + t0).T
    forward = cp * vx + sp * sr * vy + sp * cr * vz  # the FRD velocity levelled: along and across the heading
    right = cr * vy - sr * vz
    speed, angle = np.hypot(forward, right), np.arctan2(right, forward)
    return recording.Table(
        ("t_s", "arrival_s", "speed_mps", "drift_angle_deg", "v_forward_mps", "v_right_mps", "drift_angle_rad"),
        np.column_stack([d_t, d_t, speed, np.rad2deg(angle), forward, right, angle]),
    )


def _meta(name: str, k0: int, imu_lag_s: float, dvl_lag_s: float, measured: dict, phase: float) -> dict:
    """recording.yaml's content: the corrections applied, the lags (given or measured), the streams."""
    how = lambda s, v: f"{v:+.2f} s ({'measured, correlation %.3f' % measured[s] if s in measured else 'given'})"  # noqa: E731
    return {
        "format": recording.FORMAT,
        "time_origin": f"t_s = 0 at the GT's row {k0 + 1} (the rows re-timed at {GT_INTERVAL_S:g} s)",
        "provenance": f"A-KIT (github.com/ansfl/A-KIT) {name}: IMU of commit bfab8a0, GT and DVL of 42af1b1 "
        "expected; imported by navbench import akit with the corrections of docs/real-data.md: rows "
        f"re-timed at {IMU_RATE_HZ:g} Hz and {1 / GT_INTERVAL_S:g} Hz (the Time columns are "
        "linspace(0, 400, rows)); the IMU's y axis negated (gyro and accelerometer); IMU lag "
        f"{how('imu', imu_lag_s)} and DVL lag {how('dvl', dvl_lag_s)} against the GT; the GT moved "
        f"to the IMU by {(0.0 - IMU_FROM_GT_M).tolist()} m and the DVL's velocity by the lever "
        f"arm {DVL_LEVER_ARM_M.tolist()} m (FRD), levelled with the GT's roll and pitch. Reference: "
        "the GT (a post-processed Delph INS of the same vehicle: not independent of the IMU and DVL)",
        "licence": "A-KIT has no licence file: not redistributed by navbench (make real-akit fetches it)",
        "lever_arms_m": {"dvl": [0.0, 0.0, 0.0]},
        "imu": {"rate_hz": IMU_RATE_HZ, "axes": "FRD", "quantity": "rates"},
        "streams": {"dvl": {"interval_s": GT_INTERVAL_S, "phase_s": phase, "latency_s": 0.0}},
    }


def write(
    folder: Path, out: Path, imu_lag_s: float | None = None, dvl_lag_s: float | None = None
) -> tuple[list[Path], list[str]]:
    """Import the trajectory in folder as the new recording folder out (imports.write_recording):
    the paths written, and nothing further measured to print."""
    meta, tables = convert(folder, imu_lag_s, dvl_lag_s)
    return write_recording(folder, out, meta, tables), []
