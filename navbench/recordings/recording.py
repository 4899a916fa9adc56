"""Recordings (docs/recordings.md): a folder of recording.yaml and one CSV per stream (imu.csv,
reference.csv, and <section>.csv of each aiding sensor: beidou.csv, dvl.csv, bdfix.csv), the
format `navbench simulate` writes and a run config's `recording:` replays (navbench.recordings.replay).

Every file is checked when read (recording.yaml by navbench.recordings.recording_meta); a bad one
is one ConfigError line naming the file, the column and the data row (1 = the first line after the
header). JAX-free: `validate` reads recordings.
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml

from navbench import store
from navbench.config import SENSOR_SECTIONS, ConfigError, Experiment
from navbench.config.schedule import (
    TIME_TOLERANCE_S,  # also how far a regular IMU's sample time may be from k / imu.rate_hz
)
from navbench.recordings.recording_csv import fail as _fail
from navbench.recordings.recording_csv import read_csv
from navbench.recordings.recording_meta import FORMAT, IMU_COLUMNS, META, NOISE_KEYS, ImuMeta, Meta, read_meta
from navbench.sensors.aiding import MissingColumn, Table, column

IMU, REFERENCE = "imu", "reference"  # imu.csv, reference.csv
MAX_INTERVAL_SAMPLES = 2.5  # the longest IMU interval accepted, in nominal intervals (imu.max_interval_s unset)
REFERENCE_COLUMNS = (
    "t_s",
    "lat_rad",
    "lon_rad",
    "h_m",
    "vE_mps",
    "vN_mps",
    "vU_mps",
    "pitch_rad",
    "roll_rad",
    "heading_rad",
)  # each angle as _rad or _deg (truth.csv's layout)
MAX_RATE_RADPS, MAX_FORCE_MPS2 = 35.0, 500.0  # a 2000 deg/s gyro, a 50 g accelerometer
# (column name pattern, lowest, highest, what): values outside cannot be right (wrong units, or garbage)
PLAUSIBLE = (
    (r"t_s|arrival_s", 0.0, math.inf, "a time since the time origin"),
    (r"lat_deg", -90.0, 90.0, "a latitude in degrees"),
    (r"lat_rad", -math.pi / 2, math.pi / 2, "a latitude in radians"),
    (r"lon_deg", -180.0, 360.0, "a longitude in degrees"),
    (r"lon_rad", -math.pi, 2 * math.pi, "a longitude in radians"),
    (r"h_m", -12_000.0, 100_000.0, "a height in metres"),
    (r"v[ENU]_mps|speed_mps|v_forward_mps|v_right_mps", -300.0, 300.0, "a vehicle's speed in m/s"),
    (r"pitch_deg", -90.0, 90.0, "a pitch in degrees"),
    (r"pitch_rad", -math.pi / 2, math.pi / 2, "a pitch in radians"),
    (r"roll_deg|drift_angle_deg", -180.0, 180.0, "an angle in degrees"),
    (r"roll_rad|drift_angle_rad", -math.pi, math.pi, "an angle in radians"),
    (r"heading_deg", -360.0, 360.0, "a heading in degrees"),
    (r"rho_\d+_m", 1e6, 1e8, "a satellite pseudo-range in metres"),
    (r"rhodot_\d+_mps", -1e5, 1e5, "a pseudo-range rate in m/s"),
    (r"omega_[xyz]_radps", -MAX_RATE_RADPS, MAX_RATE_RADPS, "an angular rate in rad/s"),
    (r"f_[xyz]_mps2", -MAX_FORCE_MPS2, MAX_FORCE_MPS2, "a specific force in m/s^2"),
)


class Recording(NamedTuple):
    """A checked recording: its folder, recording.yaml and every CSV by name (imu, reference, beidou, ...)."""

    folder: Path
    meta: Meta
    tables: dict[str, Table]


def _check_times(path: Path, table: Table) -> None:
    """t_s strictly increasing; arrival_s not before t_s; every column in its plausible range."""
    if "t_s" not in table.columns:
        raise ConfigError(f"{path}: column t_s: missing")
    if len(table.data) == 0:
        raise ConfigError(f"{path}: no rows")
    t = table.data[:, table.columns.index("t_s")]
    step = np.diff(t)
    if (step <= 0).any():
        k = int(np.argmax(step <= 0))
        what = "duplicated time" if step[k] == 0 else "time goes back"
        _fail(path, "t_s", k + 2, f"{what}: {float(t[k + 1])!r} after {float(t[k])!r} (times must increase)")
    for j, name in enumerate(table.columns):
        for pattern, lo, hi, what in PLAUSIBLE:
            if re.fullmatch(pattern, name):
                out = (table.data[:, j] < lo) | (table.data[:, j] > hi)
                if out.any():
                    k = int(np.argmax(out))
                    _fail(
                        path,
                        name,
                        k + 1,
                        f"{float(table.data[k, j])!r} cannot be {what} ([{lo:g}, {hi:g}]): wrong units?",
                    )
    if "arrival_s" in table.columns:
        late = table.data[:, table.columns.index("arrival_s")] < t
        if late.any():
            _fail(path, "arrival_s", int(np.argmax(late)) + 1, "arrives before its sample time t_s")


def regular(t: np.ndarray, rate_hz: float) -> bool:
    """Whether IMU sample times are k / rate_hz (k = 1, 2, ...) within TIME_TOLERANCE_S."""
    return bool(np.all(np.abs(t - np.arange(1, len(t) + 1) / rate_hz) <= TIME_TOLERANCE_S))


def intervals(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """The interval each IMU sample covers: since the previous sample, the first one nominal interval."""
    return np.diff(t, prepend=t[0] - 1.0 / rate_hz)


def _check_imu(path: Path, table: Table, imu: ImuMeta) -> None:
    """The IMU's columns; its times k / rate_hz, or irregular from the first interval starting by
    t = 0 with no gap (no interval above imu.max_interval_s); the gravity it senses."""
    dt = 1.0 / imu.rate_hz
    rot, force = IMU_COLUMNS[imu.quantity]
    for name in [c.format(a) for c in (rot, force) for a in "xyz"]:
        if name not in table.columns:
            raise ConfigError(f"{path}: column {name}: missing (imu.quantity is {imu.quantity})")
    t = table.data[:, table.columns.index("t_s")]
    step = intervals(t, imu.rate_hz)
    if not regular(t, imu.rate_hz):
        longest = imu.max_interval_s or MAX_INTERVAL_SAMPLES * dt
        if t[0] > dt + TIME_TOLERANCE_S:
            _fail(
                path,
                "t_s",
                1,
                f"the first sample at t = {float(t[0])!r} s covers the {dt:g} s (1 / imu.rate_hz) "
                "before it, which must start by t = 0 s",
            )
        if (step > longest + TIME_TOLERANCE_S).any():
            k = int(np.argmax(step > longest + TIME_TOLERANCE_S))
            _fail(
                path,
                "t_s",
                k + 1,
                f"a gap of {step[k]:.6g} s before t = {float(t[k])!r} s (longer than "
                f"imu.max_interval_s, {longest:g} s)",
            )
    scale = step if imu.quantity == "increments" else np.ones_like(t)
    for kind, bound in ((rot, MAX_RATE_RADPS), (force, MAX_FORCE_MPS2)):
        for a in "xyz":
            name = kind.format(a)
            v = table.data[:, table.columns.index(name)] / scale
            if (np.abs(v) > bound).any():
                k = int(np.argmax(np.abs(v) > bound))
                _fail(
                    path,
                    name,
                    k + 1,
                    f"{v[k]:.6g} per second exceeds {bound:g} ({'rad/s' if kind == rot else 'm/s^2'}): "
                    f"wrong units, or not imu.quantity {imu.quantity}?",
                )
    f = np.linalg.norm(table.data[:, [table.columns.index(force.format(a)) for a in "xyz"]], axis=1) / scale
    if not 5.0 <= float(np.mean(f)) <= 15.0:
        name = force.format("x").replace("_x_", "_*_")
        raise ConfigError(
            f"{path}: columns {name}: the mean specific force is {np.mean(f):.4g} m/s^2, not gravity's "
            f"(about 9.8): wrong units, or not imu.quantity {imu.quantity}?"
        )


def read(folder) -> Recording:
    """A recording folder read and checked: recording.yaml, imu.csv (required), reference.csv and
    the streams recording.yaml lists (each with its <section>.csv); kept for the next read while
    its files are unchanged."""
    folder = Path(folder).resolve()
    stamp = (
        tuple((p.name, p.stat().st_mtime_ns, p.stat().st_size) for p in sorted(folder.glob("*")))
        if folder.is_dir()
        else ()
    )
    return _read(folder, stamp)


@functools.lru_cache(maxsize=2)  # the recording of the runs at hand, read once per process
def _read(folder: Path, stamp: tuple) -> Recording:
    meta = read_meta(folder)
    tables = {}
    for name in (IMU, REFERENCE, *meta.streams):
        path = folder / f"{name}.csv"
        if not path.is_file():
            if name == REFERENCE:
                continue
            raise ConfigError(
                f"{path}: file not found" + (f" (recording.yaml lists streams.{name})" if name != IMU else "")
            )
        tables[name] = read_csv(path)
        _check_times(path, tables[name])
    _check_imu(folder / f"{IMU}.csv", tables[IMU], meta.imu)
    if REFERENCE in tables:
        _check_reference(folder / f"{REFERENCE}.csv", tables[REFERENCE])
    return Recording(folder, meta, tables)


def _check_reference(path: Path, table: Table) -> None:
    for name in REFERENCE_COLUMNS:
        try:
            column(table, name)
        except MissingColumn:
            raise ConfigError(
                f"{path}: column {name}: missing"
                + (f" (or give it as {name.removesuffix('_rad')}_deg)" if name.endswith("_rad") else "")
            ) from None
    if table.data[0, table.columns.index("t_s")] != 0.0:
        _fail(path, "t_s", 1, "the reference must start at t = 0 s (a replay starts from it)")


def reference(rec: Recording, duration_s: float, use: str) -> tuple[np.ndarray, ...]:
    """The reference's t_s, lat, lon, h (rad, m), v_n (N, 3: ENU) and Euler angles (N, 3: pitch,
    roll, heading), or a one-line ConfigError naming reference.csv: absent (`use`: what it is
    needed for), or ending before duration_s."""
    path = rec.folder / f"{REFERENCE}.csv"
    table = rec.tables.get(REFERENCE)
    if table is None:
        raise ConfigError(f"{path}: file not found ({use})")
    t, lat, lon, h, ve, vn, vu, pitch, roll, heading = (column(table, c) for c in REFERENCE_COLUMNS)
    if t[-1] < duration_s - 1e-9:
        raise ConfigError(f"{path}: ends at t = {t[-1]:g} s, before duration_s ({duration_s:g} s)")
    return t, lat, lon, h, np.column_stack([ve, vn, vu]), np.column_stack([pitch, roll, heading])


def run_keys(meta: Meta) -> dict[str, Any]:
    """What a recording sets in the config of a run replaying it: imu.rate_hz, each stream's
    sampling (interval_s, phase_s, latency_s; Beidou's satellites) and the lever arms of the fix
    antenna and the DVL (lever_arms_m.gnss as bdfix.lever_arm_m, .dvl as dvl.lever_arm_m), by key path."""
    out = {"imu.rate_hz": meta.imu.rate_hz}
    for stream, device in (("bdfix", "gnss"), ("dvl", "dvl")):
        if stream in meta.streams and device in meta.lever_arms_m:
            out[f"{stream}.lever_arm_m"] = meta.lever_arms_m[device]
    for name, s in meta.streams.items():
        out |= {f"{name}.interval_s": s.interval_s, f"{name}.phase_s": s.phase_s, f"{name}.latency_s": s.latency_s}
        if s.satellites is not None:
            out[f"{name}.satellites"] = s.satellites
    return out


def stated_noise(meta: Meta) -> dict[str, Any]:
    """The recording's stated noise and its streams' clock offsets by key path (a run takes each
    where its config does not set it: a sweep of clock_offset_s can look for the right one)."""
    return (
        {f"imu.{k}": v for k, v in meta.imu.noise.items()}
        | {f"{name}.{k}": v for name, s in meta.streams.items() for k, v in s.noise.items()}
        | {f"{name}.clock_offset_s": s.clock_offset_s for name, s in meta.streams.items() if s.clock_offset_s}
    )


def describe(exp: Experiment, streams: list[str], provenance: str, licence: str) -> dict:
    """recording.yaml of a simulated run (its streams: the config sections of the aiding CSVs)."""
    imu = exp.imu.model_dump(mode="json")
    out = {
        "format": FORMAT,
        "time_origin": "t_s = 0 s at the start of the simulated run",
        "provenance": provenance,
        "licence": licence,
        "lever_arms_m": {"gnss": list(exp.bdfix.lever_arm_m), "dvl": list(exp.dvl.lever_arm_m)},
        "imu": {
            "rate_hz": exp.imu.rate_hz,
            "axes": "RFU",
            "quantity": "increments",
            "noise": {k: imu[k] for k in NOISE_KEYS["imu"]},
        },
        "streams": {},
    }
    for name in streams:
        cfg = getattr(exp, name).model_dump(mode="json", exclude_none=True)
        s = {k: cfg[k] for k in ("interval_s", "phase_s", "latency_s")}
        s["noise"] = {k: cfg[k] for k in NOISE_KEYS.get(name, ())}
        if "satellites" in cfg:
            s["satellites"] = cfg["satellites"]
        out["streams"][name] = s
    return out


def write(folder: Path, exp: Experiment, tables: dict[str, Table], provenance: str, licence: str = "") -> list[Path]:
    """Write a recording: each table as <name>.csv (store.write_csv) and recording.yaml."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, table in tables.items():
        store.write_csv(folder / f"{name}.csv", table.columns, table.data)
        paths.append(folder / f"{name}.csv")
    aiding = [n for n in tables if n in SENSOR_SECTIONS.values()]
    store.atomic_write_bytes(
        folder / META, yaml.safe_dump(describe(exp, aiding, provenance, licence), sort_keys=False).encode()
    )
    return paths + [folder / META]
