"""The Beidou receiver's pseudo-range / pseudo-range-rate stream (the elevation-mask check is
navbench.sensors.visibility).

The geometry (orbits, ECEF, light time, Sagnac, elevation) is navbench.physics.gnss, the same pure
JAX functions the filters' measurement models call: pseudo-ranges are the geometric ranges
(with the light time unless `beidou.light_time: false`) plus the receiver clock bias and white
noise, pseudo-range rates the range rates plus the clock drift and white noise. Optional, off
by default: a per-satellite first-order Gauss-Markov pseudo-range error (pseudorange_gm_sigma_m,
pseudorange_gm_tau_s: ionosphere, troposphere, multipath residuals; its rate is not added to
the pseudo-range rates) and a constant satellite position (ephemeris) error per satellite
(ephemeris_error_sigma_m per ECEF axis), seen as its projection on the line of sight.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from navbench.config import Beidou, schedule
from navbench.models import measurements
from navbench.physics.gnss import (
    Constellation,
    constellation,
    emission_state,
    geometric_range,
    geometric_range_instant,
    light_time,
    receiver_ecef,
    satellite_ecef,
)
from navbench.sensors import noise
from navbench.sensors.aiding import LogTopic, Measurement, Samples, Table, column, true_at, unknown

PSEUDORANGE_VAR_FLOOR_M2 = 1e-6  # the least pseudorange variance R assumes
PSEUDORANGE_RATE_SIGMA_FLOOR_MPS = 1e-4  # the least pseudorange-rate noise std R assumes


def names(cfg: Beidou) -> list[str]:
    """The satellites' names, in the order of the pseudo-range rows.

    Parameters
    ----------
    cfg : navbench.config.Beidou

    Returns
    -------
    list of str
        S names.
    """
    return [s.name for s in cfg.satellites]


@dataclass(frozen=True)
class BeidouRecord:
    """One Beidou stream. Measurements at sample times t_s (M,), available at arrival_s (M,);
    rho_m, rhodot_mps (M, S) in satellite config order. clock_bias_m, clock_drift_mps (M,):
    the true receiver clock (for analysis; a filter must not read them)."""

    names: tuple[str, ...]
    t_s: np.ndarray
    arrival_s: np.ndarray
    rho_m: np.ndarray
    rhodot_mps: np.ndarray
    clock_bias_m: np.ndarray
    clock_drift_mps: np.ndarray

    def columns(self):
        cols = ["t_s", "arrival_s"]
        for i in range(len(self.names)):
            cols += [f"rho_{i}_m", f"rhodot_{i}_mps"]
        return tuple(cols)

    def data(self):
        s = len(self.names)
        inter = np.empty((len(self.t_s), 2 * s))
        inter[:, 0::2], inter[:, 1::2] = self.rho_m, self.rhodot_mps
        return np.column_stack([self.t_s, self.arrival_s, inter])


def simulate(cfg: Beidou, motion, duration_s: float, seed: int, run_index: int = 0) -> BeidouRecord:
    """The Beidou record of one run along the truth trajectory.

    Random draws happen on the full sample grid before outages are removed, so outages do not
    change the other samples.

    Parameters
    ----------
    cfg : navbench.config.Beidou
    motion : navbench.physics.trajectory.Motion
    duration_s : float, s
    seed, run_index : int
        The random streams' keys (navbench.sensors.noise.rng).

    Returns
    -------
    BeidouRecord
        rho_m (M, S), m; rhodot_mps (M, S), m/s.
    """
    t = schedule.sample_times(cfg.interval_s, cfg.phase_s, duration_s)
    n, s = len(t), len(cfg.satellites)
    lat, lon, v_n, *_ = motion.state_at(t)
    r, v = receiver_ecef(lat, lon, jnp.full_like(lat, motion.height_m), v_n)
    const = constellation(cfg)
    rng_fn = geometric_range if cfg.light_time else geometric_range_instant
    rho, rhodot = (np.asarray(x) for x in rng_fn(const, jnp.asarray(t), r, v))
    c = cfg.clock
    bias, drift = noise.clock(
        noise.rng(seed, run_index, noise.BEIDOU, 0), t, c.bias_m, c.drift_mps, c.drift_sigma_mps, c.drift_tau_s
    )
    n_rho = noise.rng(seed, run_index, noise.BEIDOU, 1).standard_normal((n, s)) * cfg.pseudorange_noise_m
    n_rate = noise.rng(seed, run_index, noise.BEIDOU, 2).standard_normal((n, s)) * cfg.pseudorange_rate_noise_mps
    rho = rho + bias[:, None] + n_rho + correlated_errors(cfg, seed, run_index, t, r)
    rhodot = rhodot + drift[:, None] + n_rate
    keep = noise.outside_outages(t, cfg.outages_s)
    return BeidouRecord(
        tuple(names(cfg)), t[keep], t[keep] + cfg.latency_s, rho[keep], rhodot[keep], bias[keep], drift[keep]
    )


def correlated_errors(cfg: Beidou, seed: int, run_index: int, t, r_rx) -> np.ndarray:
    """The pseudo-range errors beyond white noise.

    Per-satellite Gauss-Markov processes (stream component 3) and the line-of-sight projection of a
    constant satellite position error per satellite (component 4), each 0 when its sigma is 0.

    Parameters
    ----------
    cfg : navbench.config.Beidou
    seed, run_index : int
    t : (N,), s
    r_rx : (N, 3), m
        Receiver ECEF positions.

    Returns
    -------
    (N, S), m
    """
    n, s = len(t), len(cfg.satellites)
    out = np.zeros((n, s))
    if cfg.pseudorange_gm_sigma_m > 0.0:
        out += noise.gauss_markov(
            noise.rng(seed, run_index, noise.BEIDOU, 3),
            n,
            cfg.interval_s,
            np.full(s, cfg.pseudorange_gm_sigma_m),
            cfg.pseudorange_gm_tau_s,
        )
    if cfg.ephemeris_error_sigma_m > 0.0:
        d_sat = noise.rng(seed, run_index, noise.BEIDOU, 4).standard_normal((s, 3)) * cfg.ephemeris_error_sigma_m
        los = np.asarray(satellite_ecef(constellation(cfg), jnp.asarray(t))[0]) - np.asarray(r_rx)[:, None, :]
        out += np.einsum("nsk,sk->ns", los / np.linalg.norm(los, axis=-1, keepdims=True), d_sat)
    return out


def satellite_columns(cfg: Beidou, motion, t_s) -> tuple[tuple[str, ...], np.ndarray]:
    """Each satellite's ECEF state at the transmit time of the signal received at t_s.

    At t - tau (tau: the light time, 0 with beidou.light_time: false), in the ECEF axes of the
    reception time (Earth rotation during the flight applied, eq. 17): the noise-free pseudo-range
    is |sat - receiver| + the clock bias.

    Parameters
    ----------
    cfg : navbench.config.Beidou
    motion : navbench.physics.trajectory.Motion
    t_s : (N,), s

    Returns
    -------
    columns : tuple of str
        sat_<i>_x_m ... sat_<i>_vz_mps, 6 S names.
    data : (N, 6 S), m and m/s
    """
    const = constellation(cfg)
    t = np.asarray(t_s, dtype=float)
    lat, lon, v_n, *_ = motion.state_at(t)
    r_rx, _ = receiver_ecef(lat, lon, np.full_like(lat, motion.height_m), v_n)
    tau = light_time(const, t, r_rx) if cfg.light_time else np.zeros((len(t), len(cfg.satellites)))
    pos, vel = (np.asarray(v) for v in emission_state(const, t, tau))
    cols = tuple(
        f"sat_{i}_{c}" for i in range(len(cfg.satellites)) for c in ("x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps")
    )
    return cols, np.concatenate([pos, vel], axis=-1).reshape(len(t), -1)


class BeidouParams(NamedTuple):
    """The filters' Beidou numbers: the satellites' orbits and R (2S, 2S)."""

    constellation: Constellation
    r: jax.Array


@dataclass(frozen=True)
class BeidouAiding:
    """Beidou as an aiding sensor (navbench.sensors.aiding): [rho_1..rho_S, rhodot_1..rhodot_S]
    predicted by eq. (17) with the light time, or without it (beidou.light_time: false)."""

    n_satellites: int
    light_time: bool
    key: ClassVar[str] = "bd"

    @classmethod
    def from_config(cls, exp) -> "BeidouAiding":
        return cls(len(exp.beidou.satellites), exp.beidou.light_time)

    @property
    def dim(self) -> int:
        return 2 * self.n_satellites

    def simulate(self, exp, motion, run_index: int) -> BeidouRecord:
        return simulate(exp.beidou, motion, exp.duration_s, exp.seed, run_index)

    def samples(self, rec: BeidouRecord) -> Samples:
        return Samples(rec.t_s, rec.arrival_s, np.hstack([rec.rho_m, rec.rhodot_mps]))

    def params(self, exp) -> BeidouParams:
        bd, n = exp.beidou, self.n_satellites
        # the errors beyond white noise are not states: R takes their variance as if white
        rho_var = bd.pseudorange_noise_m**2 + bd.pseudorange_gm_sigma_m**2 + bd.ephemeris_error_sigma_m**2
        r = np.diag(
            [max(rho_var, PSEUDORANGE_VAR_FLOOR_M2)] * n
            + [max(bd.pseudorange_rate_noise_mps, PSEUDORANGE_RATE_SIGMA_FLOOR_MPS) ** 2] * n
        )
        return BeidouParams(constellation(bd), jnp.asarray(r))

    def error_model(self, exp) -> dict:
        """The receiver clock's drift (eq. 8): its correlation time and white-noise density."""
        c = exp.beidou.clock
        return {"clock_tau_s": c.drift_tau_s, "clock_drift_m2ps3": 2.0 * c.drift_sigma_mps**2 / c.drift_tau_s}

    def true_errors(self, rec: BeidouRecord, t) -> dict:
        return {
            "clock_bias_m": true_at(t, rec.t_s, rec.clock_bias_m),
            "clock_drift_mps": true_at(t, rec.t_s, rec.clock_drift_mps),
        }

    def table(self, exp, motion, rec: BeidouRecord) -> Table:
        """beidou.csv: the pseudo-ranges and rates with each satellite's state at transmit time
        (satellite_columns), so that they can be used without navbench."""
        sat_cols, sat = satellite_columns(exp.beidou, motion, rec.t_s)
        return Table(rec.columns() + sat_cols, np.column_stack([rec.data(), sat]))

    def from_table(self, exp, table: Table) -> BeidouRecord:
        """The pseudo-ranges and rates of beidou.csv (satellite i: rho_i_m, rhodot_i_mps), the
        satellites those of exp.beidou (the recording's, navbench.recordings.recording)."""
        t, n = column(table, "t_s"), self.n_satellites
        rho, rhodot = (
            np.column_stack([column(table, f"{q}_{i}_{u}") for i in range(n)])
            for q, u in (("rho", "m"), ("rhodot", "mps"))
        )
        return BeidouRecord(
            tuple(names(exp.beidou)), t, column(table, "arrival_s"), rho, rhodot, unknown(len(t)), unknown(len(t))
        )

    def log_topic(self, rec: BeidouRecord) -> LogTopic:
        return LogTopic(
            "/beidou/raw",
            "navbench.BeidouMeasurement",
            "Pseudo-ranges and pseudo-range rates of one epoch, in satellite config order",
            (("satellites", rec.names), ("rho_m", rec.rho_m, "range"), ("rhodot_mps", rec.rhodot_mps)),
        )

    def measurement(self, p: BeidouParams, nom, t, z) -> Measurement:
        if self.light_time:  # the light times seen from the SINS position, at a Beidou update only
            light_time = lambda: (measurements.sins_light_time(nom, p.constellation, t),)  # noqa: E731
            return Measurement(z, measurements.beidou_predicted, p.r, (p.constellation, t), light_time)
        return Measurement(z, measurements.beidou_predicted_instant, p.r, (p.constellation, t))
