"""Doppler velocity log: speed over ground and drift angle with the paper's errors (eqs. 9-13).

Truth: V_d = |v_horizontal| = hypot(vE, vN) and drift angle Delta = course - heading, with the
course atan2(vE, vN) clockwise from North like the heading, wrapped to (-180, 180] deg.
When V_d < min_speed_mps (at rest, e.g. the mooring of Table 1) the course is undefined and
Delta is defined as 0.

Measured: speed = (1 + dC)(V_d + dVd) + n_v,  drift angle = Delta + dDelta + n_a, with dVd and
dDelta first-order Gauss-Markov processes (eq. 13; started from their stationary law), dC a
constant (scale_factor_ppm), n_v, n_a white; with across_track_noise_mps a white velocity n_c
across the measured direction is added (speed and angle of the sum). The measured speed is
signed (noise at rest may make it negative). The level-frame components v_forward = speed
cos(angle) and v_right = speed sin(angle) are eq. (10) resolved along and across the heading.

A DVL at lever_arm_m l (RFU body axes) from the IMU measures, besides, the velocity its mount
has from the turning of the hull, C_b^n (w_eb^b x l) with w_eb^b = w_ib^b - C_n^b w_ie^n: added
to the vessel's velocity as measured with eq. (10)'s errors (the paper's DVL errors are those of
the vessel's velocity). The filters predict the DVL at its mount (measurements._at_mount) with
the gyro's rate at the sample (the record's body_rate_radps, from the IMU) and the corrected
attitude.

The speed, drift angle, across-track and lever-arm geometry of a reading is
navbench.sensors.dvl_geometry's.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from navbench.config import Dvl, schedule
from navbench.models import measurements
from navbench.physics import attitude, earth
from navbench.sensors import noise
from navbench.sensors.aiding import LogTopic, Measurement, Samples, Table, column, true_at, unknown
from navbench.sensors.dvl_geometry import (
    lever_arm_velocity_n,
    truth_speed_drift_angle,
    with_across_track,
    with_lever_arm,
)

VELOCITY_SIGMA_FLOOR_MPS = 1e-4  # the least speed-noise std R assumes
COLUMNS = ("t_s", "arrival_s", "speed_mps", "drift_angle_deg", "v_forward_mps", "v_right_mps", "drift_angle_rad")


@dataclass(frozen=True)
class DvlRecord:
    """One DVL stream: sample times t_s (M,), arrival_s, measured speed (m/s) and drift angle
    (rad); velocity_drift_mps, drift_angle_error_rad (M,) and scale_factor: the true errors
    (for analysis; a filter must not read them)."""

    t_s: np.ndarray
    arrival_s: np.ndarray
    speed_mps: np.ndarray
    drift_angle_rad: np.ndarray
    velocity_drift_mps: np.ndarray
    drift_angle_error_rad: np.ndarray
    scale_factor: float
    body_rate_radps: np.ndarray | None = None  # (M, 3): the IMU's w_ib^b at each sample (DvlAiding.with_imu)
    mount_level_mps: np.ndarray | None = None  # (M, 2): the mount's velocity, right and forward of the level heading

    columns = COLUMNS

    def data(self):
        a = self.drift_angle_rad
        return np.column_stack(
            [
                self.t_s,
                self.arrival_s,
                self.speed_mps,
                np.rad2deg(a),
                self.speed_mps * np.cos(a),
                self.speed_mps * np.sin(a),
                a,
            ]
        )


def simulate(cfg: Dvl, motion, duration_s: float, seed: int, run_index: int = 0) -> DvlRecord:
    """The DVL record of one run along the truth trajectory.

    The draws are made on the full grid, then the outage samples are removed.

    Parameters
    ----------
    cfg : navbench.config.Dvl
    motion : navbench.physics.trajectory.Motion
    duration_s : float, s
    seed, run_index : int
        The random streams' keys (navbench.sensors.noise.rng).

    Returns
    -------
    DvlRecord
        speed_mps (M,), m/s; drift_angle_rad (M,), rad.
    """
    t = schedule.sample_times(cfg.interval_s, cfg.phase_s, duration_s)
    n = len(t)
    _, _, v_n, _, euler, _ = motion.state_at(t)
    speed, delta = truth_speed_drift_angle(np.asarray(v_n), np.asarray(euler)[:, 2], cfg.min_speed_mps)
    dvd = noise.gauss_markov(
        noise.rng(seed, run_index, noise.DVL, 0),
        n,
        cfg.interval_s,
        cfg.velocity_drift_sigma_mps,
        cfg.velocity_drift_tau_s,
    )
    dda = noise.gauss_markov(
        noise.rng(seed, run_index, noise.DVL, 1), n, cfg.interval_s, cfg.drift_angle_sigma_rad, cfg.drift_angle_tau_s
    )
    white = noise.rng(seed, run_index, noise.DVL, 2).standard_normal((n, 2))
    dc = cfg.scale_factor
    speed_m = (1.0 + dc) * (speed + dvd) + cfg.speed_noise_mps * white[:, 0]
    angle_m = delta + dda + cfg.drift_angle_noise_rad * white[:, 1]
    if cfg.across_track_noise_mps > 0.0:
        across = cfg.across_track_noise_mps * noise.rng(seed, run_index, noise.DVL, 3).standard_normal(n)
        speed_m, angle_m = with_across_track(speed_m, angle_m, across)
    if any(cfg.lever_arm_m):
        speed_m, angle_m = with_lever_arm(
            speed_m, angle_m, np.asarray(euler)[:, 2], lever_arm_velocity_n(motion, t, cfg.lever_arm_m)
        )
    keep = noise.outside_outages(t, cfg.outages_s)
    return DvlRecord(t[keep], t[keep] + cfg.latency_s, speed_m[keep], angle_m[keep], dvd[keep], dda[keep], dc)


def _window_sums(t_s, values, window_s: float):
    """The sums of values (N, k) over the samples in [t - window_s, t) of each sample, and their
    counts; a sample within schedule.TIME_TOLERANCE_S of the window's start is inside it (on a
    regular grid t - window_s falls on an earlier sample; rounded stamps must not move it)."""
    total = np.vstack([np.zeros((1, values.shape[1])), np.cumsum(values, axis=0)])
    first = np.searchsorted(t_s, t_s - window_s - schedule.TIME_TOLERANCE_S, side="left")
    i = np.arange(len(t_s))
    return total[i] - total[first], i - first


def _recent_mean(t_s, speed_mps, drift_angle_rad, window_s: float) -> np.ndarray:
    """The mean DVL velocity (right, forward; m/s) of each sample's earlier samples in
    [t - window_s, t) (_window_sums), 0 where there is none."""
    direction = np.column_stack([np.sin(drift_angle_rad), np.cos(drift_angle_rad)])
    velocity, count = _window_sums(t_s, speed_mps[:, None] * direction, window_s)
    return velocity / np.maximum(count, 1)[:, None]


def reference_angle_rad(t_s, speed_mps, drift_angle_rad, window_s: float) -> np.ndarray:
    """Each sample's reference drift angle: the axis of the samples in [t - window_s, t).

    Their axial mean weighted by |speed| (the doubled angles' mean, halved), so that it carries none
    of the sample's own noise and is the same whether a reading is a signed speed or a speed >= 0
    with its angle turned by 180 deg (an imported velocity). The axis points towards the bow (the
    drift at rest lies along the body), or astern where the samples' mean velocity points there at
    the under-way speed (measurements.UNDER_WAY_MPS[0]: a ship going astern); 0 (the body's axis)
    where no earlier sample is that recent.

    Parameters
    ----------
    t_s : (M,), s
    speed_mps : (M,), m/s
    drift_angle_rad : (M,), rad
    window_s : float, s

    Returns
    -------
    (M,), rad
    """
    t_s, speed_mps, drift_angle_rad = np.asarray(t_s), np.asarray(speed_mps), np.asarray(drift_angle_rad)
    doubled = np.abs(speed_mps)[:, None] * np.column_stack(
        [np.sin(2.0 * drift_angle_rad), np.cos(2.0 * drift_angle_rad)]
    )
    axial, _ = _window_sums(t_s, doubled, window_s)
    bow = np.where(np.hypot(axial[:, 0], axial[:, 1]) > 0.0, 0.5 * np.arctan2(axial[:, 0], axial[:, 1]), 0.0)
    mean = _recent_mean(t_s, speed_mps, drift_angle_rad, window_s)
    astern = (np.hypot(mean[:, 0], mean[:, 1]) >= measurements.UNDER_WAY_MPS[0]) & (
        mean[:, 0] * np.sin(bow) + mean[:, 1] * np.cos(bow) < 0.0
    )
    return np.where(astern, bow - np.copysign(np.pi, bow), bow)


class DvlParams(NamedTuple):
    """The filters' DVL numbers: the variances of the speed, drift-angle and across-track white
    noise, and the least across-track variance (dvl.across_track_sigma_floor_mps^2)."""

    speed_var: jax.Array
    angle_var: jax.Array
    across_var: jax.Array
    across_floor_var: jax.Array


@dataclass(frozen=True)
class DvlAiding:
    """The DVL as an aiding sensor (navbench.sensors.aiding): its speed and drift angle as an
    n' velocity (eqs. 10, 18), resolved with the SINS heading."""

    key: ClassVar[str] = "dvl"
    dim: ClassVar[int] = 2
    measured_heading: bool = False  # dvl.heading_linearisation: measurement
    reference_window_s: float = 1.0  # dvl.reference_window_s
    lever_arm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # dvl.lever_arm_m: nonzero, z carries the body rate

    @classmethod
    def from_config(cls, exp) -> "DvlAiding":
        return cls(
            exp.dvl.heading_linearisation == "measurement", exp.dvl.reference_window_s, tuple(exp.dvl.lever_arm_m)
        )

    def simulate(self, exp, motion, run_index: int) -> DvlRecord:
        return simulate(exp.dvl, motion, exp.duration_s, exp.seed, run_index)

    def samples(self, rec: DvlRecord) -> Samples:
        """z: the measured speed and drift angle, the reference drift angle of the earlier samples
        (reference_angle_rad), the direction of the velocity drift at low speed, and their mean
        velocity (right, forward: _recent_mean), the velocity the measured-heading form turns at rest."""
        speed, angle, rate = rec.speed_mps, rec.drift_angle_rad, []
        if any(self.lever_arm):  # z[5:8]: the gyro's rate (measurement); the windows: the vessel's velocity
            rate = [rec.body_rate_radps]
            right = speed * np.sin(angle) - rec.mount_level_mps[:, 0]
            forward = speed * np.cos(angle) - rec.mount_level_mps[:, 1]
            speed, angle = np.hypot(right, forward), np.arctan2(right, forward)
        window = (rec.t_s, speed, angle, self.reference_window_s)
        return Samples(
            rec.t_s,
            rec.arrival_s,
            np.column_stack(
                [rec.speed_mps, rec.drift_angle_rad, reference_angle_rad(*window), _recent_mean(*window), *rate]
            ),
        )

    def with_imu(self, rec: DvlRecord, imu_t_s, dtheta_rad, dv_mps) -> DvlRecord:
        """The record with what the lever arm's compensation needs of the IMU at each sample: the
        body rate (the increments' rates, linear between the intervals' midpoints) for the
        filters, and for the samples' windows the mount's velocity in the level frame of the
        heading, levelled by the specific force (the pitch and roll it gives at rest)."""
        if not any(self.lever_arm):
            return rec
        dt = np.diff(np.concatenate([[2.0 * imu_t_s[0] - imu_t_s[1]], imu_t_s]))
        mid = imu_t_s - 0.5 * dt
        w, f = (
            np.column_stack([np.interp(rec.t_s, mid, inc[:, a] / dt) for a in range(3)]) for inc in (dtheta_rad, dv_mps)
        )
        up = f / np.linalg.norm(
            f, axis=1, keepdims=True
        )  # C_b^n's third row at rest: (-cos p sin r, sin p, cos p cos r)
        level = np.asarray(
            attitude.euler_to_dcm(
                np.arcsin(np.clip(up[:, 1], -1.0, 1.0)), np.arctan2(-up[:, 0], up[:, 2]), np.zeros(len(up))
            )
        )
        mount = np.einsum("nij,nj->ni", level, np.cross(w, np.asarray(self.lever_arm)))[:, :2]
        return replace(rec, body_rate_radps=w, mount_level_mps=mount)

    def params(self, exp) -> DvlParams:
        dvl = exp.dvl
        return DvlParams(
            jnp.float64(max(dvl.speed_noise_mps, VELOCITY_SIGMA_FLOOR_MPS) ** 2),
            jnp.float64(dvl.drift_angle_noise_rad**2),
            jnp.float64(dvl.across_track_noise_mps**2),
            jnp.float64(dvl.across_track_sigma_floor_mps**2),
        )

    def error_model(self, exp) -> dict:
        """The velocity drift and drift-angle error (eq. 13): correlation times and white-noise densities."""
        dvl = exp.dvl
        return {
            "dvl_velocity_tau_s": dvl.velocity_drift_tau_s,
            "dvl_angle_tau_s": dvl.drift_angle_tau_s,
            "dvl_velocity_m2ps3": 2.0 * dvl.velocity_drift_sigma_mps**2 / dvl.velocity_drift_tau_s,
            "dvl_angle_rad2ps": 2.0 * dvl.drift_angle_sigma_rad**2 / dvl.drift_angle_tau_s,
        }

    def true_errors(self, rec: DvlRecord, t) -> dict:
        return {
            "dvl_velocity_drift_mps": true_at(t, rec.t_s, rec.velocity_drift_mps),
            "dvl_drift_angle_rad": true_at(t, rec.t_s, rec.drift_angle_error_rad),
            "dvl_scale_factor": rec.scale_factor * np.ones_like(t),
        }

    def table(self, exp, motion, rec: DvlRecord) -> Table:
        return Table(rec.columns, rec.data())

    def from_table(self, exp, table: Table) -> DvlRecord:
        t = column(table, "t_s")
        return DvlRecord(
            t,
            column(table, "arrival_s"),
            column(table, "speed_mps"),
            column(table, "drift_angle_rad"),
            unknown(len(t)),
            unknown(len(t)),
            np.nan,
        )

    def log_topic(self, rec: DvlRecord) -> LogTopic:
        return LogTopic(
            "/dvl/raw",
            "navbench.DvlMeasurement",
            "DVL speed over ground (m/s) and drift angle (deg, as in dvl.csv) of one sample",
            (("speed_mps", rec.speed_mps), ("drift_angle_deg", np.rad2deg(rec.drift_angle_rad))),
        )

    def measurement(self, p: DvlParams, nom, t, z) -> Measurement:
        """R as simulated: the speed noise along the measured direction d, the across-track noise
        and speed x the drift-angle noise across it, R = s_v^2 d d^T + max(s_c^2 + V^2 s_a^2,
        floor^2) d_perp d_perp^T; h's low-speed direction of the velocity drift: the reference
        drift angle z[2], and the earlier samples' mean velocity z[3:5] (samples), both in n'.
        With a lever arm, h adds the mount's velocity (measurements._at_mount: lever_b = w_eb^b x l,
        w_eb^b from the gyro's rate z[5:8]), and d and V are those of the vessel's velocity, z less
        the mount's (with the SINS attitude): the errors of eq. (10) are the vessel's (simulate)."""
        speed, angle, reference, (right, forward) = z[0], z[1], z[2], z[3:5]
        heading = jnp.arctan2(nom.c_bn[0, 1], nom.c_bn[1, 1])
        direction = measurements.dvl_observed(1.0, angle, heading)
        z_n, args = speed * direction, ()
        vessel = z_n
        if any(self.lever_arm):
            lever_b = jnp.cross(z[5:8] - nom.c_bn.T @ earth.omega_ie_n(nom.lat), jnp.asarray(self.lever_arm))
            vessel = z_n - (nom.c_bn @ lever_b)[:2]
            speed = jnp.sqrt(vessel @ vessel + 1e-24)
            direction, args = vessel / speed, (lever_b,)
        across = jnp.array([direction[1], -direction[0]])
        across_var = jnp.maximum(p.across_var + speed**2 * p.angle_var, p.across_floor_var)
        r = p.speed_var * jnp.outer(direction, direction) + across_var * jnp.outer(across, across)
        h = measurements.dvl_predicted_measured_heading if self.measured_heading else measurements.dvl_predicted
        recent = measurements.turn(heading, jnp.array([right, forward]))  # the body's level frame into n'
        return Measurement(z_n, h, r, (measurements.dvl_observed(1.0, reference, heading), vessel, recent, *args))
