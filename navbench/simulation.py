"""One simulated experiment as named tables (no I/O): truth, IMU and sensor streams."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navbench.config import Experiment
from navbench.sensors.imu import ideal_increments
from navbench.trajectory import Motion, Truth


@dataclass(frozen=True)
class Table:
    """Columns named with their units, and a (rows, columns) array."""

    columns: tuple[str, ...]
    data: np.ndarray


TRUTH_COLUMNS = ("t_s", "lat_deg", "lon_deg", "h_m", "vE_mps", "vN_mps", "vU_mps", "pitch_deg", "roll_deg", "heading_deg")
IMU_COLUMNS = ("t_s", "dtheta_x_rad", "dtheta_y_rad", "dtheta_z_rad", "dv_x_mps", "dv_y_mps", "dv_z_mps")


def truth_table(truth: Truth) -> Table:
    euler = np.rad2deg(truth.euler)
    euler[:, 2] = np.mod(euler[:, 2], 360.0)
    cols = [truth.t_s, np.rad2deg(truth.lat), np.rad2deg(truth.lon), truth.h, *truth.v_n.T, *euler.T]
    return Table(TRUTH_COLUMNS, np.column_stack(cols))


def simulate(exp: Experiment, truth_rate_hz: float = 10.0) -> dict[str, Table]:
    """The truth (sampled at truth_rate_hz) and the IMU record of an experiment."""
    motion = Motion(exp.trajectory)
    t_truth = np.arange(0.0, exp.duration_s + 1e-9, 1.0 / truth_rate_hz)
    t, dtheta, dv = ideal_increments(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)
    return {
        "truth": truth_table(motion.truth(t_truth)),
        "imu": Table(IMU_COLUMNS, np.column_stack([t, dtheta, dv])),
    }
