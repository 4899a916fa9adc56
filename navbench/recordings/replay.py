"""Replaying a recording (docs/recordings.md): the streams of a run config with `recording:` read
from its folder (navbench.recordings.recording) instead of simulated, and its reference as the truth.

The recorded streams are the same in every Monte Carlo run; the run's draws of initial errors and
outage starts (the only draws a replay allows) and the config's outages (samples dropped) apply to them.
"""

from __future__ import annotations

import numpy as np

from navbench.config import SENSOR_SECTIONS, ConfigError, Experiment
from navbench.physics.trajectory import Reference
from navbench.recordings import recording, recording_meta
from navbench.sensors import draws, noise, registry, simulation
from navbench.sensors.aiding import MissingColumn, Table, column, rows
from navbench.sensors.simulation import Streams


def on_the_grid(t: np.ndarray, inc: np.ndarray, rate_hz: float, n: int) -> np.ndarray:
    """Increments over ((k - 1) / rate_hz, k / rate_hz], k = 1..n, from increments inc over the
    irregular intervals ending at t (recording.intervals): their running sum, linear between
    sample times (the rate held over each interval), differenced on the grid."""
    knots = np.concatenate([[t[0] - 1.0 / rate_hz], t])
    total = np.vstack([np.zeros(3), np.cumsum(inc, axis=0)])
    grid = np.arange(n + 1) / rate_hz
    return np.diff(np.column_stack([np.interp(grid, knots, total[:, a]) for a in range(3)]), axis=0)


def _imu(rec: recording.Recording, exp: Experiment):
    """The IMU's sample times k / rate_hz and increments in the RFU body axes, over duration_s;
    an irregular IMU's increments moved onto that grid (on_the_grid)."""
    imu, table = rec.meta.imu, rec.tables[recording.IMU]
    n = int(round(exp.duration_s * imu.rate_hz))
    t = column(table, "t_s")
    if t[-1] < n / imu.rate_hz - recording.TIME_TOLERANCE_S:
        raise ConfigError(
            f"{rec.folder / 'imu.csv'}: {len(table.data)} samples ({t[-1]:g} s), fewer than "
            f"duration_s ({exp.duration_s:g} s) needs"
        )
    rot, force = recording_meta.IMU_COLUMNS[imu.quantity]
    axes = np.asarray(imu.mounting_rotation if imu.mounting_rotation is not None else recording_meta.AXES[imu.axes])
    regular = recording.regular(t, imu.rate_hz)
    scale = (
        1.0
        if imu.quantity == "increments"
        else (1.0 / imu.rate_hz if regular else recording.intervals(t, imu.rate_hz)[:, None])
    )
    rows = slice(n) if regular else slice(None)
    dtheta, dv = (
        np.column_stack([column(table, q.format(a)) for a in "xyz"])[rows] * scale @ axes.T for q in (rot, force)
    )
    if regular:
        return t[:n], dtheta, dv
    return np.arange(1, n + 1) / imu.rate_hz, *(on_the_grid(t, inc, imu.rate_hz, n) for inc in (dtheta, dv))


def _reference(rec: recording.Recording, exp: Experiment) -> tuple[Reference, Table]:
    """The reference trajectory, and its true error states (t_s, true_<state>...: only t_s where
    it has none)."""
    ref = Reference(
        *recording.reference(
            rec, exp.duration_s, "a replay starts from the reference at t = 0 and is scored against it"
        )
    )
    table = rec.tables[recording.REFERENCE]
    true = [j for j, c in enumerate(table.columns) if c.startswith("true_")]
    return ref, Table(("t_s",) + tuple(table.columns[j] for j in true), table.data[:, [0] + true])


def _records(rec: recording.Recording, exp: Experiment) -> dict:
    """The record of each sensor of the row, from its CSV, without the samples of the config's outages."""
    out = {}
    for sensor in registry.aiding(exp):
        section = SENSOR_SECTIONS[sensor.key]
        path = rec.folder / f"{section}.csv"
        if section not in rec.tables:
            what = "not in recording.yaml's streams" if path.is_file() else "file not found"
            raise ConfigError(
                f"{path}: {what} (the row's sensors list {sensor.key}; recording.yaml streams: "
                f"{', '.join(rec.meta.streams) or 'none'})"
            )
        if not hasattr(sensor, "from_table"):
            raise ConfigError(f"{path}: the sensor {sensor.key} cannot be replayed (it has no from_table)")
        try:
            record = sensor.from_table(exp, rec.tables[section])
        except MissingColumn as exc:
            raise ConfigError(f"{path}: column {exc.args[0]}: missing") from None
        out[sensor.key] = rows(record, noise.outside_outages(record.t_s, exp.stream(sensor.key).outages_s))
    return out


def streams(exp: Experiment, run_index: int = 0) -> tuple[Reference, Streams]:
    """The reference and the streams of Monte Carlo run run_index replaying exp.recording (every
    file checked first), without the samples of its outages (drawn ones included)."""
    rec = recording.read(exp.recording)
    ref, true_errors = _reference(rec, exp)
    t, dtheta, dv = _imu(rec, exp)
    unknown = np.full_like(dtheta, np.nan)
    drawn = draws.apply(exp, run_index)
    records = simulation.with_imu(drawn, _records(rec, drawn), t, dtheta, dv)
    return ref, Streams(t, dtheta, dv, unknown, unknown, records, exp.imu_si, true_errors)
