"""One simulated experiment as named tables (no I/O): truth, IMU and every aiding sensor's stream."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from navbench.config import SENSOR_SECTIONS, Experiment, ImuSI
from navbench.physics.trajectory import Motion, Truth
from navbench.sensors import draws, registry, visibility
from navbench.sensors.aiding import Table
from navbench.sensors.imu import corrupt_increments, ideal_increments

TRUTH_COLUMNS = (
    "t_s",
    "lat_deg",
    "lon_deg",
    "h_m",
    "vE_mps",
    "vN_mps",
    "vU_mps",
    "pitch_deg",
    "roll_deg",
    "heading_deg",
)
REFERENCE_RAD = ("lat_rad", "lon_rad", "pitch_rad", "roll_rad", "heading_rad")  # reference.csv's exact angles
IMU_COLUMNS = ("t_s", "dtheta_x_rad", "dtheta_y_rad", "dtheta_z_rad", "dv_x_mps", "dv_y_mps", "dv_z_mps")


@dataclass(frozen=True)
class Streams:
    """The sensor records of one Monte Carlo run: IMU sample times t (N,), measured and ideal
    increments (N, 3); the record of every registered aiding sensor by key (navbench.sensors);
    the IMU error model the increments were simulated with (the run's draws applied). A replayed
    recording (navbench.recordings.replay) has the row's sensors only, no ideal increments (NaN), and the
    true error states its reference gives (true_errors: t_s, then true_<state> columns)."""

    imu_t_s: np.ndarray
    dtheta_rad: np.ndarray
    dv_mps: np.ndarray
    dtheta_ideal_rad: np.ndarray
    dv_ideal_mps: np.ndarray
    aiding: dict
    imu_si: ImuSI
    true_errors: Optional[Table] = None


def truth_table(truth: Truth) -> Table:
    """truth.csv of navbench simulate: time, position, ENU velocity and Euler angles.

    Parameters
    ----------
    truth : navbench.physics.trajectory.Truth
        N samples.

    Returns
    -------
    Table
        (N, 10): t_s (s), lat, lon (deg), h (m), vE, vN, vU (m/s), pitch, roll, heading (deg, heading
        in [0, 360)).
    """
    euler = np.rad2deg(truth.euler)
    euler[:, 2] = np.mod(euler[:, 2], 360.0)
    cols = [truth.t_s, np.rad2deg(truth.lat), np.rad2deg(truth.lon), truth.h, *truth.v_n.T, *euler.T]
    return Table(TRUTH_COLUMNS, np.column_stack(cols))


def true_error_states(exp: Experiment, s: Streams, t: np.ndarray) -> dict[str, np.ndarray]:
    """The true values of the sensor error states at times t.

    The constant parts of the IMU errors the run was simulated with, and each aiding sensor's
    true_errors from its record; for a replay, those its reference gives (interpolated; exact at
    its epochs).

    Parameters
    ----------
    exp : navbench.config.Experiment
    s : Streams
    t : (N,), s

    Returns
    -------
    dict of str to (N,)
        By state name, in its unit (the name's suffix).
    """
    if s.true_errors is not None:
        ref_t = s.true_errors.data[:, 0]
        return {
            name.removeprefix("true_"): np.interp(t, ref_t, s.true_errors.data[:, j])
            for j, name in enumerate(s.true_errors.columns)
            if j
        }
    ones = np.ones_like(t)
    acc, gyro = s.imu_si.accel_bias_mps2, s.imu_si.gyro_bias_radps
    out = {
        "accel_bias_x_mps2": acc[0] * ones,
        "accel_bias_y_mps2": acc[1] * ones,
        "gyro_drift_x_radps": gyro[0] * ones,
        "gyro_drift_y_radps": gyro[1] * ones,
        "gyro_drift_z_radps": gyro[2] * ones,
    }
    for sensor in registry.registered(exp):
        out.update(sensor.true_errors(s.aiding[sensor.key], t))
    return out


def reference_table(exp: Experiment, motion: Motion, s: Streams) -> Table:
    """A recording's reference.csv, so that a replay scores as the run itself (docs/recordings.md).

    The truth at every fusion tick of the run from t = 0 (truth.csv's columns, the angles also in
    radians, which read back exactly) and the true error states (true_<state>).

    Parameters
    ----------
    exp : navbench.config.Experiment
    motion : navbench.physics.trajectory.Motion
    s : Streams

    Returns
    -------
    Table
        One row per tick, each column's unit in its name.
    """
    tick = float(exp.fusion_tick())
    t = np.arange(int(round(exp.duration_s / tick)) + 1) * tick  # the loop's tick times k * tick
    truth = motion.truth(t)
    true = true_error_states(exp, s, t)
    return Table(
        TRUTH_COLUMNS + REFERENCE_RAD + tuple(f"true_{k}" for k in true),
        np.column_stack([truth_table(truth).data, truth.lat, truth.lon, truth.euler, *true.values()]),
    )


def aiding_streams(exp: Experiment, motion: Motion, run_index: int = 0) -> dict:
    """The record of every registered aiding sensor in run `run_index` (no mask check).

    All are simulated, used or not, so that the true sensor errors are known to every row.

    Parameters
    ----------
    exp : navbench.config.Experiment
    motion : navbench.physics.trajectory.Motion
    run_index : int

    Returns
    -------
    dict
        Records by sensor key.
    """
    return {sensor.key: sensor.simulate(exp, motion, run_index) for sensor in registry.registered(exp)}


def with_imu(exp: Experiment, records: dict, imu_t_s, dtheta_rad, dv_mps) -> dict:
    """Each record given what the IMU measured, where its sensor takes it.

    An optional with_imu of the sensor: the DVL's, for its lever arm.

    Parameters
    ----------
    exp : navbench.config.Experiment
    records : dict
        Records by sensor key.
    imu_t_s : (N,), s
    dtheta_rad : (N, 3), rad
    dv_mps : (N, 3), m/s

    Returns
    -------
    dict
    """
    sensors = {sensor.key: sensor for sensor in registry.registered(exp)}
    return {
        k: sensors[k].with_imu(r, imu_t_s, dtheta_rad, dv_mps) if hasattr(sensors[k], "with_imu") else r
        for k, r in records.items()
    }


def streams(
    exp: Experiment, motion: Motion | None = None, run_index: int = 0, ideal=None, source: str = "<config>"
) -> Streams:
    """All sensor records of Monte Carlo run `run_index` of an experiment, with the run's draws.

    The random streams come from (exp.seed, run_index) only (navbench.sensors.noise); the draws are
    navbench.sensors.draws'.

    Parameters
    ----------
    exp : navbench.config.Experiment
    motion : navbench.physics.trajectory.Motion, optional
        Default Motion(exp.trajectory).
    run_index : int
    ideal : (t (N,), dtheta (N, 3), dv (N, 3)), optional
        Ideal increments computed before (s, rad, m/s; they do not depend on the run).
    source : str
        The config's name in error messages.

    Returns
    -------
    Streams
    """
    motion = Motion(exp.trajectory) if motion is None else motion
    visibility.check(exp, motion, source)
    if ideal is None:
        ideal = ideal_increments(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)
    t, dtheta, dv = ideal
    drawn = draws.apply(exp, run_index)
    dtheta_m, dv_m = corrupt_increments(drawn.imu_si, t, dtheta, dv, exp.seed, run_index)
    records = with_imu(drawn, aiding_streams(drawn, motion, run_index), t, dtheta_m, dv_m)
    return Streams(t, dtheta_m, dv_m, dtheta, dv, records, drawn.imu_si)


def recording_tables(
    exp: Experiment,
    truth_rate_hz: float = 10.0,
    run_index: int = 0,
    include_ideal_imu: bool = False,
    source: str = "<config>",
    motion: Motion | None = None,
) -> dict[str, Table]:
    """The tables of a recording of Monte Carlo run `run_index`.

    The truth ("truth", sampled at truth_rate_hz), the measured IMU record ("imu"; the error-free one
    as "imu_ideal" if asked), the record of every registered aiding sensor under its config
    section's name ("beidou", "dvl", ...: its table()) and the reference ("reference",
    reference_table).

    Parameters
    ----------
    exp : navbench.config.Experiment
    truth_rate_hz : float, Hz
    run_index : int
    include_ideal_imu : bool
    source : str
        The config's name in error messages.
    motion : navbench.physics.trajectory.Motion, optional
        The truth (default Motion(exp.trajectory); navbench.recordings.tracks.motion for a recorded
        track).

    Returns
    -------
    dict of str to Table
    """
    motion = Motion(exp.trajectory) if motion is None else motion
    s = streams(exp, motion, run_index, source=source)
    t_truth = np.arange(0.0, exp.duration_s + 1e-9, 1.0 / truth_rate_hz)
    out = {
        "truth": truth_table(motion.truth(t_truth)),
        "imu": Table(IMU_COLUMNS, np.column_stack([s.imu_t_s, s.dtheta_rad, s.dv_mps])),
        "reference": reference_table(exp, motion, s),
    }
    if include_ideal_imu:
        out["imu_ideal"] = Table(IMU_COLUMNS, np.column_stack([s.imu_t_s, s.dtheta_ideal_rad, s.dv_ideal_mps]))
    for sensor in registry.registered(exp):
        out[SENSOR_SECTIONS[sensor.key]] = sensor.table(exp, motion, s.aiding[sensor.key])
    return out


def monte_carlo_streams(exp: Experiment, run_indices, motion: Motion | None = None) -> list[Streams]:
    """The sensor records of several Monte Carlo runs (the truth and ideal IMU computed once).

    Run k's records are the same whichever other runs are in the batch.

    Parameters
    ----------
    exp : navbench.config.Experiment
    run_indices : iterable of int
    motion : navbench.physics.trajectory.Motion, optional

    Returns
    -------
    list of Streams
    """
    motion = Motion(exp.trajectory) if motion is None else motion
    ideal = ideal_increments(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)
    return [streams(exp, motion, k, ideal=ideal) for k in run_indices]
