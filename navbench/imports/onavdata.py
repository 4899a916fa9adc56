"""The HGuide n380 drives of the onavdata package (pip `onavdata` 0.2.5, data/HGuide n380/<drive>/:
n380-imu-nav, -gnss-pvt, -position, -velocity, -attitude .csv(.zip)) as a recording
(docs/real-data.md, docs/recordings.md).

- imu.csv: DeltaTheta, DeltaVelocity as logged (increments, the IMU's own axes; recording.yaml
  gives MOUNTING, measured), at their SystemTov times (irregular: the IMU's clock is not the system's).
- reference.csv: the n380's own INS/GNSS solution (InsMode 4 = navigation), from its first epoch
  whose heading sigma is at most max_heading_sigma_deg; it fuses the same GNSS, so it is not an
  independent reference. NED velocity and Euler angles (roll, pitch, heading) in navbench's ENU.
- bdfix.csv: the receiver's PVT fixes (latitude, longitude) with their stated sigmas; the stated
  noise is their median horizontal sigma.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np

from navbench.config import ConfigError
from navbench.imports import write_recording
from navbench.physics import earth
from navbench.recordings import recording
from navbench.sensors.aiding import column

FILES = ("imu-nav", "gnss-pvt", "position", "velocity", "attitude")
# RFU body axes = MOUNTING @ the n380 IMU's axes: onavdata's sensor-to-case rotation (its n380-meta.toml)
# followed by the case's FRD to RFU; measured: gravity along +U at rest, the velocity along +F when driving
MOUNTING = (np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]]) @ np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]])).tolist()
NAVIGATION_MODE = 4  # InsGnssBIT.InsMode of the n380's aligned INS/GNSS solution
GNSS_INTERVAL_S, IMU_RATE_HZ = 1.0, 100.0


def read_table(folder: Path, name: str) -> dict[str, np.ndarray]:
    """n380-<name>.csv (or .csv.zip) as {column: values}, every cell a number."""
    path = next((p for p in (folder / f"n380-{name}.csv", folder / f"n380-{name}.csv.zip") if p.is_file()), None)
    if path is None:
        raise ConfigError(f"{folder}: n380-{name}.csv(.zip): file not found (an HGuide n380 drive of onavdata)")
    try:
        if path.suffix == ".zip":
            with zipfile.ZipFile(path) as z:
                text = z.read(z.namelist()[0]).decode()
        else:
            text = path.read_text(encoding="utf-8")
        head, _, body = text.partition("\n")
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
    except (OSError, zipfile.BadZipFile, UnicodeDecodeError, ValueError, IndexError) as exc:
        raise ConfigError(f"{path}: cannot read as the n380's CSV ({exc})") from None
    names = [c.strip() for c in head.split(",")]
    if data.shape[1] != len(names):
        raise ConfigError(f"{path}: {data.shape[1]} values a row for {len(names)} columns")
    return dict(zip(names, data.T))


def _need(table: dict, path: str, *names: str) -> list[np.ndarray]:
    missing = [n for n in names if n not in table]
    if missing:
        raise ConfigError(f"{path}: column {missing[0]}: missing")
    return [table[n] for n in names]


def convert(folder: Path, max_heading_sigma_deg: float = 0.2) -> tuple[dict, dict[str, recording.Table]]:
    """recording.yaml's content and the tables of the drive in folder."""
    folder = Path(folder)
    t = {name: read_table(folder, name) for name in FILES}
    sys_t, mode = _need(t["attitude"], "n380-attitude", "SystemTov", "InsGnssBIT.InsMode")
    roll, pitch, heading, heading_sigma = _need(
        t["attitude"], "n380-attitude", *(f"EulerAttitude[{i}]" for i in range(3)), "EulerAttitudeStdv[2]"
    )
    lat, lon, h = _need(t["position"], "n380-position", "Latitude", "Longitude", "AltitudeAboveEllipsoid")
    v_ned = _need(t["velocity"], "n380-velocity", *(f"VelocityNED[{i}]" for i in range(3)))
    for name in ("position", "velocity"):
        if not np.array_equal(t[name]["SystemTov"], sys_t):
            raise ConfigError(f"{folder / f'n380-{name}.csv'}: column SystemTov: not the attitude file's epochs")
    keep = _navigation_epochs(folder, sys_t, mode, heading_sigma, max_heading_sigma_deg)
    t0 = float(sys_t[keep[0]])
    reference = recording.Table(
        ("t_s", "lat_rad", "lon_rad", "h_m", "vE_mps", "vN_mps", "vU_mps", "pitch_rad", "roll_rad", "heading_rad"),
        np.column_stack(
            [
                sys_t[keep] - t0,
                lat[keep],
                lon[keep],
                h[keep],
                v_ned[1][keep],
                v_ned[0][keep],
                -v_ned[2][keep],
                pitch[keep],
                roll[keep],
                heading[keep],
            ]
        ),
    )
    imu = _imu(t["imu-nav"], t0)
    fixes, noise_m = _fixes(t["gnss-pvt"], t0, reference.data[-1, 0])
    arm, spread = lever_arm(reference, fixes)
    gps_t = float(t["attitude"].get("GpsTov", np.full_like(sys_t, np.nan))[keep[0]])
    phase = round(float(np.median(np.mod(fixes.data[:, 0], GNSS_INTERVAL_S))), 2) % GNSS_INTERVAL_S
    meta = _meta(folder, t0, gps_t, arm, spread, len(fixes.data), phase, noise_m)
    return meta, {"imu": imu, "reference": reference, "bdfix": fixes}


def _navigation_epochs(folder: Path, sys_t, mode, heading_sigma, max_heading_sigma_deg: float) -> np.ndarray:
    """The epochs kept: in navigation mode, from the first with a heading sigma of at most
    max_heading_sigma_deg on, each after the one before."""
    good = np.flatnonzero((mode == NAVIGATION_MODE) & (np.rad2deg(heading_sigma) <= max_heading_sigma_deg))
    if not len(good):
        raise ConfigError(
            f"{folder}: no navigation epoch (InsMode {NAVIGATION_MODE}) with a heading sigma of at most "
            f"{max_heading_sigma_deg:g} deg"
        )
    keep = np.arange(good[0], len(sys_t))
    keep = keep[mode[keep] == NAVIGATION_MODE]
    return keep[np.concatenate([[True], np.diff(sys_t[keep]) > 0])]


def _imu(table: dict, t0: float) -> recording.Table:
    """imu.csv: the increments after t0."""
    it, *inc = _need(
        table,
        "n380-imu-nav",
        "SystemTov",
        *(f"DeltaTheta[{i}]" for i in range(3)),
        *(f"DeltaVelocity[{i}]" for i in range(3)),
    )
    on = it - t0 > 0.0
    return recording.Table(
        ("t_s", *(f"dtheta_{a}_rad" for a in "xyz"), *(f"dv_{a}_mps" for a in "xyz")),
        np.column_stack([it[on] - t0, *(c[on] for c in inc)]),
    )


def _fixes(table: dict, t0: float, end_s: float) -> tuple[recording.Table, float]:
    """bdfix.csv (the GNSS fixes after t0, up to end_s) and the fixes' median stated noise (m)."""
    gt, glat, glon, s_n, s_e = _need(
        table, "n380-gnss-pvt", "SystemTov", "GnssLatitude", "GnssLongitude", "GnssStdvLat", "GnssStdvLon"
    )
    on = (gt - t0 > 0.0) & (gt - t0 <= end_s)
    fixes = recording.Table(
        ("t_s", "arrival_s", "lat_rad", "lon_rad", "lat_deg", "lon_deg", "sigma_north_m", "sigma_east_m"),
        np.column_stack(
            [gt[on] - t0, gt[on] - t0, glat[on], glon[on], np.rad2deg(glat[on]), np.rad2deg(glon[on]), s_n[on], s_e[on]]
        ),
    )
    return fixes, round(float(np.median(np.hypot(s_n[on], s_e[on]) / np.sqrt(2))), 3)


def _meta(folder: Path, t0: float, gps_t: float, arm, spread, n_fixes: int, phase: float, noise_m: float) -> dict:
    """recording.yaml's content: the time origin, the provenance with the lever arm measured, the fix stream."""
    return {
        "format": recording.FORMAT,
        "time_origin": f"t_s = 0 at the n380's SystemTov {t0!r} s (GPS time of week {gps_t!r} s)",
        "provenance": f"onavdata 0.2.5 (pip), HGuide n380 drive {folder.name}, imported by navbench import onavdata; "
        "reference: the n380's own INS/GNSS solution (it fuses the same GNSS fixes: not independent); "
        f"lever_arms_m.gnss measured by the import: the fixes' mean offset from the reference in the "
        f"body's right and forward axes (std {spread[0]:.2f}, {spread[1]:.2f} m over {n_fixes} "
        "fixes; the height's part is not observed)",
        "licence": "the onavdata package states no licence for its data: not redistributed by navbench "
        "(make real downloads it)",
        "lever_arms_m": {"gnss": arm},
        "imu": {"rate_hz": IMU_RATE_HZ, "mounting_rotation": MOUNTING, "quantity": "increments"},
        "streams": {
            "bdfix": {
                "interval_s": GNSS_INTERVAL_S,
                "phase_s": phase,
                "latency_s": 0.0,
                "noise": {"noise_m": noise_m},
            }
        },
    }


def _right_forward(east, north, heading):
    """ENU horizontal components in the body's right and forward axes, by the heading alone (the
    few degrees of pitch and roll neglected)."""
    return east * np.cos(heading) - north * np.sin(heading), east * np.sin(heading) + north * np.cos(heading)


def lever_arm(reference: recording.Table, fixes: recording.Table) -> tuple[list[float], np.ndarray]:
    """The fixes' mean offset from the reference in the body's right and forward axes (m) as
    [right, forward, 0], and its standard deviation: the antenna's lever arm where the reference
    is at the IMU."""
    t, lat_f, lon_f = fixes.data[:, 0], fixes.data[:, 2], fixes.data[:, 3]
    t_ref = column(reference, "t_s")
    lat, lon = (np.interp(t, t_ref, column(reference, k)) for k in ("lat_rad", "lon_rad"))
    heading = np.interp(t, t_ref, np.unwrap(column(reference, "heading_rad")))
    h = column(reference, "h_m")[0]
    r_m, r_n = earth.radii(lat, np)
    body = np.column_stack(_right_forward((lon_f - lon) * (r_n + h) * np.cos(lat), (lat_f - lat) * (r_m + h), heading))
    return [round(float(v), 2) for v in body.mean(axis=0)] + [0.0], body.std(axis=0)


def frame_checks(imu: recording.Table, reference: recording.Table) -> list[str]:
    """What the frames and timing measure on the imported drive (docs/real-data.md): the specific
    force at rest in the RFU axes, the reference's velocity in the body's axes when driving, and the
    heading rate against the gyros' up axis at lags of -0.05 to +0.05 s (pitch and roll neglected)."""
    t, v_e, v_n = (column(reference, k) for k in ("t_s", "vE_mps", "vN_mps"))
    speed = np.hypot(v_e, v_n)
    ti = imu.data[:, 0]
    rfu = imu.data[:, 1:].reshape(-1, 2, 3) @ np.array(MOUNTING).T / recording.intervals(ti, IMU_RATE_HZ)[:, None, None]
    rest = np.interp(ti, t, speed) < 0.05
    heading = np.unwrap(column(reference, "heading_rad"))
    right, fwd = _right_forward(v_e, v_n, heading)
    moving = speed > 3.0
    rate = np.gradient(heading, t)
    corr = {
        lag: float(np.corrcoef(rate, -np.interp(t + lag, ti, rfu[:, 0, 2]))[0, 1]) for lag in (-0.05, 0.0, 0.01, 0.05)
    }
    return [
        f"specific force at rest (RFU, {rest.sum()} samples): {np.round(rfu[rest, 1].mean(axis=0), 3).tolist()} m/s^2",
        f"velocity when driving (body right, forward; {moving.sum()} epochs): {np.mean(right[moving]):.2f}, "
        f"{np.mean(fwd[moving]):.2f} m/s",
        "heading rate against the up gyro: correlation "
        + ", ".join(f"{c:.5f} at {lag:+g} s" for lag, c in corr.items()),
    ]


def write(folder: Path, out: Path, max_heading_sigma_deg: float = 0.2) -> tuple[list[Path], list[str]]:
    """Import the drive in folder as the new recording folder out (imports.write_recording):
    the paths written and what the import measured (frame_checks, the lever arm)."""
    meta, tables = convert(folder, max_heading_sigma_deg)
    paths = write_recording(folder, out, meta, tables)
    return paths, frame_checks(tables["imu"], tables["reference"]) + [
        f"the fixes' mean offset from the reference (body right, forward, up): {meta['lever_arms_m']['gnss']} m, "
        "written as lever_arms_m.gnss"
    ]
