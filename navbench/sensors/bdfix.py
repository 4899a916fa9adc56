"""A Beidou position fix (RDSS-like active positioning), loosely coupled: latitude and longitude.

Measured at the antenna, lever_arm_m (l, RFU body axes) from the IMU: lat = lat_true + (n_N + a_N) / (R_M + h),
lon = lon_true + (n_E + a_E) / ((R_N + h) cos lat_true), a = C_b^n l, with n_N, n_E white
N(0, noise_m^2) (stream navbench.sensors.noise.BDFIX) plus, with gm_sigma_m, a first-order
Gauss-Markov error per axis (component 1 of that stream; the filters' R holds its variance, not
its correlation). In the filter the fix is the North/East
offset (m) of the fix from the SINS position less the lever arm turned by the SINS attitude
(C_b^n l; the attitude error's part, phi x l, is left out: 2.4 cm for 1 deg and 1.4 m),
predicted from the error states as -(dlat R_M, dlon R_N cos lat) (the estimate is SINS minus X,
eq. 17's position part).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from navbench.config import schedule
from navbench.models import error_state as es
from navbench.physics import attitude, earth
from navbench.sensors import noise
from navbench.sensors.aiding import LogTopic, Measurement, Samples, Table, column, unknown

NOISE_SIGMA_FLOOR_M = 1e-3  # the least North and East noise std R assumes
COLUMNS = ("t_s", "arrival_s", "lat_deg", "lon_deg", "lat_rad", "lon_rad")


@dataclass(frozen=True)
class FixRecord:
    """One fix stream: sample times t_s (M,), arrival_s, the measured lat, lon (rad), and the
    true North/East errors of the fixes (m; for analysis, a filter must not read them)."""

    t_s: np.ndarray
    arrival_s: np.ndarray
    lat_rad: np.ndarray
    lon_rad: np.ndarray
    north_error_m: np.ndarray
    east_error_m: np.ndarray

    columns = COLUMNS

    def data(self):
        return np.column_stack(
            [self.t_s, self.arrival_s, np.rad2deg(self.lat_rad), np.rad2deg(self.lon_rad), self.lat_rad, self.lon_rad]
        )


def simulate(cfg, motion, duration_s: float, seed: int, run_index: int = 0) -> FixRecord:
    """The fixes of one run along the truth trajectory.

    The draws are made on the full grid, then the outage samples are removed.

    Parameters
    ----------
    cfg : navbench.config.BeidouFix
    motion : navbench.physics.trajectory.Motion
    duration_s : float, s
    seed, run_index : int
        The random streams' keys (navbench.sensors.noise.rng).

    Returns
    -------
    FixRecord
        M samples: lat_rad, lon_rad (M,), rad; the true North/East errors (M,), m.
    """
    t = schedule.sample_times(cfg.interval_s, cfg.phase_s, duration_s)
    lat, lon, _, _, euler, _ = motion.state_at(t)
    lat, lon = np.asarray(lat), np.asarray(lon)
    r_m, r_n = (np.asarray(r) + motion.height_m for r in earth.radii(lat))
    err = noise.rng(seed, run_index, noise.BDFIX, 0).standard_normal((len(t), 2)) * cfg.noise_m
    if cfg.gm_sigma_m:  # slow fix errors (their own stream: the white draws stay as they were)
        err = err + noise.gauss_markov(
            noise.rng(seed, run_index, noise.BDFIX, 1), len(t), cfg.interval_s, np.full(2, cfg.gm_sigma_m), cfg.gm_tau_s
        )
    keep = noise.outside_outages(t, cfg.outages_s)
    offset = err
    if any(cfg.lever_arm_m):
        euler = np.asarray(euler)
        arm = np.asarray(attitude.euler_to_dcm(euler[:, 0], euler[:, 1], euler[:, 2])) @ np.asarray(cfg.lever_arm_m)
        offset = err + arm[:, [1, 0]]  # North, East
    lat_m = lat + offset[:, 0] / r_m
    lon_m = lon + offset[:, 1] / (r_n * np.cos(lat))
    return FixRecord(t[keep], t[keep] + cfg.latency_s, lat_m[keep], lon_m[keep], err[keep, 0], err[keep, 1])


def fix_predicted(x, nom, scale):
    """The predicted North/East offset of the true position from the SINS position (eq. 17's position part).

    Parameters
    ----------
    x : (17,)
        The error states.
    nom : navbench.models.error_state.Nominal
    scale : (2,), m/rad
        R_M + h and (R_N + h) cos lat.

    Returns
    -------
    (2,), m
    """
    lat, lon, _ = es.corrected(x, nom.lat, nom.lon, nom.v)
    return jnp.array([(lat - nom.lat) * scale[0], (lon - nom.lon) * scale[1]])


class FixParams(NamedTuple):
    """The filters' fix numbers: R (2, 2), the antenna's lever arm (3,: RFU body axes, m)."""

    r: jax.Array
    lever_arm: jax.Array


@dataclass(frozen=True)
class BeidouFixAiding:
    """The Beidou position fix as an aiding sensor (navbench.sensors.aiding)."""

    key: ClassVar[str] = "bdfix"
    dim: ClassVar[int] = 2

    @classmethod
    def from_config(cls, exp) -> "BeidouFixAiding":
        return cls()

    def simulate(self, exp, motion, run_index: int) -> FixRecord:
        return simulate(exp.bdfix, motion, exp.duration_s, exp.seed, run_index)

    def samples(self, rec: FixRecord) -> Samples:
        return Samples(rec.t_s, rec.arrival_s, np.column_stack([rec.lat_rad, rec.lon_rad]))

    def params(self, exp) -> FixParams:
        variance = (
            max(exp.bdfix.noise_m, NOISE_SIGMA_FLOOR_M) ** 2 + exp.bdfix.gm_sigma_m**2
        )  # the GM error's variance, not its correlation
        return FixParams(jnp.eye(2) * variance, jnp.asarray(exp.bdfix.lever_arm_m, jnp.float64))

    def error_model(self, exp) -> dict:
        return {}  # white errors: no error states

    def true_errors(self, rec: FixRecord, t) -> dict:
        return {}

    def table(self, exp, motion, rec: FixRecord) -> Table:
        return Table(rec.columns, rec.data())

    def from_table(self, exp, table: Table) -> FixRecord:
        t = column(table, "t_s")
        return FixRecord(
            t,
            column(table, "arrival_s"),
            column(table, "lat_rad"),
            column(table, "lon_rad"),
            unknown(len(t)),
            unknown(len(t)),
        )

    def log_topic(self, rec: FixRecord) -> LogTopic:
        return LogTopic(
            "/bdfix/raw",
            "navbench.BeidouFix",
            "A Beidou position fix (deg) of one sample",
            (("lat_deg", np.rad2deg(rec.lat_rad), "lat_lon"), ("lon_deg", np.rad2deg(rec.lon_rad), "lat_lon")),
        )

    def measurement(self, p: FixParams, nom, t, z) -> Measurement:
        r_m, r_n = earth.radii(nom.lat)
        scale = jnp.array([r_m + nom.h, (r_n + nom.h) * jnp.cos(nom.lat)])
        dlon = jnp.mod(z[1] - nom.lon + jnp.pi, 2.0 * jnp.pi) - jnp.pi
        arm = nom.c_bn @ p.lever_arm  # ENU
        offset = jnp.array([(z[0] - nom.lat) * scale[0] - arm[1], dlon * scale[1] - arm[0]])
        return Measurement(offset, fix_predicted, p.r, (scale,))
