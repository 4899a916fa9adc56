"""One integrated-navigation run of an experiment: sensor streams in, estimates and errors out.

Builds the fusion tick (navbench.schedule), the per-tick inputs, the SINS and filter initial
states from the config, runs the jitted loop (navbench.fusion) and returns numpy results.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np

from navbench import attitude, earth, schedule, sins
from navbench.config import Experiment
from navbench.filters import make_filter
from navbench.filters.reference import reference_filter
from navbench.fusion import Carry, Numbers, Setup, TickInputs, run, run_reference
from navbench.models import error_state as es
from navbench.sensors import beidou
from navbench.simulation import Streams, streams
from navbench.trajectory import Motion

DEG = np.pi / 180.0


@dataclass(frozen=True)
class RunResult:
    """Per-tick estimated position (tick times t_s), per-record states (t_record_s), the
    truth at both, the case counts (a)-(d) and the filters' health."""

    t_s: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    truth_lat: np.ndarray
    truth_lon: np.ndarray
    t_record_s: np.ndarray
    records: dict  # name -> array, leading axis records (see fusion.Record)
    truth_records: object  # trajectory.Truth at t_record_s
    cases: dict
    tick_s: float
    failure: str  # "" when every filter stayed healthy


def _place(times_s, tick, n_ticks):
    """Tick index (0-based) of each sample processed by the loop, and a keep-mask."""
    k = schedule.tick_of(times_s, tick) - 1
    return k, (k >= 0) & (k < n_ticks)


def tick_inputs(exp: Experiment, s: Streams, tick: Fraction, record_ticks: int) -> TickInputs:
    """Per-tick arrays: IMU increments grouped by tick, and each sensor's latest sample that
    arrived by the tick (a sample arriving between ticks waits for the next one)."""
    dt = float(tick)
    n_ticks = int(round(exp.duration_s / dt))
    m = int(tick * Fraction(exp.imu.rate_hz).limit_denominator(schedule.MAX_DENOMINATOR))
    dtheta = s.dtheta_rad[: n_ticks * m].reshape(n_ticks, m, 3)
    dv = s.dv_mps[: n_ticks * m].reshape(n_ticks, m, 3)
    n_sat = s.beidou.rho_m.shape[1]
    bd_flag, bd_t, bd_z = np.zeros(n_ticks, bool), np.zeros(n_ticks), np.zeros((n_ticks, 2 * n_sat))
    if "bd" in exp.sensors:
        k, keep = _place(s.beidou.arrival_s, tick, n_ticks)
        k = k[keep]
        bd_flag[k], bd_t[k] = True, s.beidou.t_s[keep]
        bd_z[k] = np.hstack([s.beidou.rho_m[keep], s.beidou.rhodot_mps[keep]])
    dvl_flag, dvl_speed, dvl_angle = np.zeros(n_ticks, bool), np.zeros(n_ticks), np.zeros(n_ticks)
    if "dvl" in exp.sensors:
        k, keep = _place(s.dvl.arrival_s, tick, n_ticks)
        k = k[keep]
        dvl_flag[k], dvl_speed[k], dvl_angle[k] = True, s.dvl.speed_mps[keep], s.dvl.drift_angle_rad[keep]
    record_flag = np.zeros(n_ticks, bool)
    record_flag[record_ticks - 1 :: record_ticks] = True
    return TickInputs(dtheta, dv, bd_flag, bd_t, bd_z, dvl_flag, dvl_speed, dvl_angle, record_flag)


def _filter(exp: Experiment):
    f = exp.filter
    params = dict(alpha=f.ukf_alpha, beta=f.ukf_beta, kappa=f.ukf_kappa) if f.kind == "ukf" else {}
    return (reference_filter if f.backend == "filterpy" else make_filter)(f.kind, **params)


def _sensor_sets(exp: Experiment):
    """(rule, sensor sets): one local filter per sensor under the paper and federated rules."""
    rule = exp.fusion.rule or ("paper_exact" if len(exp.sensors) == 2 else "single")
    if rule == "centralized" or len(exp.sensors) == 1:
        return "single", (tuple(exp.sensors),)
    if rule in ("paper", "paper_exact"):
        return rule, ()
    return rule, tuple((sensor,) for sensor in exp.sensors)


def numbers(exp: Experiment) -> Numbers:
    imu, bd, dvl, g0 = exp.imu, exp.beidou, exp.dvl, exp.earth.g0_mps2
    n_sat = len(bd.satellites)
    r_bd = np.diag([max(bd.pseudorange_noise_m, 1e-3) ** 2] * n_sat + [max(bd.pseudorange_rate_noise_mps, 1e-4) ** 2] * n_sat)
    noise = es.NoiseDensities(
        accel_m2ps3=jnp.asarray((np.asarray(imu.vrw_g0_per_sqrt_hz) * g0) ** 2),
        gyro_rad2ps=jnp.asarray((np.asarray(imu.arw_deg_per_sqrt_h) * DEG / 60.0) ** 2),
        clock_drift_m2ps3=2.0 * bd.clock.drift_sigma_mps**2 / bd.clock.drift_tau_s,
        dvl_velocity_m2ps3=2.0 * dvl.velocity_drift_sigma_mps**2 / dvl.velocity_drift_tau_s,
        dvl_angle_rad2ps=2.0 * (dvl.drift_angle_sigma_arcmin / 60.0 * DEG) ** 2 / dvl.drift_angle_tau_s)
    model = es.Params(bd.clock.drift_tau_s, dvl.velocity_drift_tau_s, dvl.drift_angle_tau_s)
    rule, sets = _sensor_sets(exp)
    betas = exp.fusion.federated_betas if rule == "federated" else [1.0] * len(sets)
    return Numbers(model, noise, beidou.constellation(bd), jnp.asarray(r_bd),
                   jnp.float64(max(dvl.speed_noise_mps, 1e-4) ** 2), jnp.float64((dvl.drift_angle_noise_deg * DEG) ** 2),
                   jnp.asarray(betas, dtype=jnp.float64), jnp.float64(g0))


def initial_sigma(exp: Experiment, lat0: float) -> np.ndarray:
    """The filters' initial standard deviations (state order of navbench.models.error_state)."""
    e, s = exp.initial_errors, exp.filter.initial_sigma
    r_m, r_n = (float(r) for r in earth.radii(lat0))
    g0 = exp.earth.g0_mps2
    pos = [max(abs(e.lat_deg) * DEG, s.position_floor_m / r_m), max(abs(e.lon_deg) * DEG, s.position_floor_m / (r_n * np.cos(lat0)))]
    vel = [max(abs(e.vE_mps), s.velocity_floor_mps), max(abs(e.vN_mps), s.velocity_floor_mps)]
    att = [max(abs(a), s.attitude_floor_deg) * DEG for a in (e.phi_x_deg, e.phi_y_deg, e.phi_z_deg)]
    return np.array(pos + vel + att + [s.accel_bias_g0 * g0] * 2 + [s.gyro_drift_deg_per_h * DEG / 3600.0] * 3
                    + [s.clock_bias_m, s.clock_drift_mps, s.dvl_velocity_drift_mps, s.dvl_drift_angle_arcmin / 60.0 * DEG,
                       s.dvl_scale_factor_ppm * 1e-6])


def initial_carry(exp: Experiment, motion: Motion, flt) -> Carry:
    """The SINS started from the truth at t = 0 plus the row's initial errors, zero-mean filters."""
    t0 = motion.truth(np.array([0.0]))
    e = exp.initial_errors
    c_bn = np.asarray(es.error_dcm(jnp.deg2rad(jnp.array([e.phi_x_deg, e.phi_y_deg, e.phi_z_deg])))) @ np.asarray(
        attitude.euler_to_dcm(*t0.euler[0]))
    nav = sins.initial_state(t0.lat[0] + e.lat_deg * DEG, t0.lon[0] + e.lon_deg * DEG, t0.h[0],
                             t0.v_n[0] + [e.vE_mps, e.vN_mps, 0.0], 0.0, 0.0, 0.0)
    nav = nav._replace(q=attitude.dcm_to_quat(jnp.asarray(c_bn)))
    p0 = jnp.diag(jnp.asarray(initial_sigma(exp, float(t0.lat[0]))) ** 2)
    state = flt.init(jnp.zeros(es.N), p0)
    n_local = len(_sensor_sets(exp)[1])
    return Carry(nav, jnp.zeros(3), jnp.zeros(3), tuple([state] * n_local), state, nav, jnp.zeros(3), jnp.zeros(()))


def setup(exp: Experiment) -> Setup:
    rule, sets = _sensor_sets(exp)
    return Setup(_filter(exp), sets, rule, exp.filter.feedback == "closed", exp.beidou.light_time,
                 1.0 / exp.imu.rate_hz, float(exp.fusion_tick()), exp.record_ticks())


def run_experiment(exp: Experiment, run_index: int = 0, motion: Motion | None = None,
                   sensor_streams: Streams | None = None) -> RunResult:
    """Simulate the sensors of Monte Carlo run `run_index` (unless given) and run the fusion."""
    motion = Motion(exp.trajectory) if motion is None else motion
    tick = exp.fusion_tick()
    st = setup(exp)
    s = streams(exp, motion, run_index) if sensor_streams is None else sensor_streams
    inputs = tick_inputs(exp, s, tick, st.record_ticks)
    carry0 = initial_carry(exp, motion, st.filter)
    loop = run_reference if exp.filter.backend == "filterpy" else run
    carry, (lat, lon), rec = jax.device_get(loop(st, numbers(exp), carry0, jax.tree.map(jnp.asarray, inputs)))
    n_ticks = len(lat)
    t = np.arange(1, n_ticks + 1) * float(tick)
    t_rec = t[st.record_ticks - 1 :: st.record_ticks]
    truth = motion.truth(t)
    failure = ""
    states = list(carry.locals) + [carry.fused]
    bad = [i for i, s_ in enumerate(states) if not bool(s_.ok)]
    if bad:
        i = bad[0]
        who = f"local filter {i + 1} ({'+'.join(st.sensor_sets[i])})" if i < len(carry.locals) else "fusion centre"
        healthy = np.asarray(rec.ok).all(axis=1)
        when = t_rec[np.argmin(healthy)] if not healthy.all() else t[-1]
        failure = (f"{who}: covariance not positive definite at filter operation {int(states[i].fail_step)}, "
                   f"before t = {when:g} s (the run is marked diverged; the filter froze there)")
    return RunResult(t, np.asarray(lat), np.asarray(lon), truth.lat, truth.lon, t_rec,
                     {k: np.asarray(v) for k, v in rec._asdict().items()}, motion.truth(t_rec),
                     schedule.case_counts(inputs.bd_flag, inputs.dvl_flag), float(tick), failure)
