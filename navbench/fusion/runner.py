"""One integrated-navigation run of an experiment: sensor streams in, estimates and errors out.

Builds the fusion tick (navbench.config.schedule), the per-tick inputs, the SINS and filter initial
states from the config, runs the jitted loop (navbench.fusion.loop) and returns numpy results.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np

from navbench.config import SENSOR_SECTIONS, Experiment, fusion_rules, schedule
from navbench.filters import make_filter
from navbench.fusion import latency, vmapped
from navbench.fusion.loop import Carry, Numbers, Prepared, SensorTicks, Setup, TickInputs, run, run_reference
from navbench.models import alignment
from navbench.models import error_state as es
from navbench.physics import attitude, earth, sins
from navbench.physics.trajectory import Motion
from navbench.sensors import draws, registry
from navbench.sensors.aiding import Samples
from navbench.sensors.simulation import Streams, streams


@dataclass(frozen=True)
class RunResult:
    """Per-tick estimated position (tick times t_s), per-record states (t_record_s), the
    truth at both, the case counts (navbench.config.schedule.case_counts), the filters' health and
    the aiding sensors that ran (in the order of the records' NIS)."""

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
    aiding: tuple


def _place(times_s, tick, n_ticks):
    """Tick index (0-based) of each sample processed by the loop, and a keep-mask."""
    k = schedule.tick_of(times_s, tick) - 1
    return k, (k >= 0) & (k < n_ticks)


def sensor_ticks(samples: Samples, tick: Fraction, n_ticks: int, on_time: bool = False) -> SensorTicks:
    """A sensor's latest sample that arrived by each tick (a sample arriving between ticks
    waits for the next one); on_time (latency compensation): each sample at its sample tick,
    with the tick it arrives at (a sample arriving after the run is never applied)."""
    flag, t, z = np.zeros(n_ticks, bool), np.zeros(n_ticks), np.zeros((n_ticks, samples.z.shape[1]))
    k, keep = _place(samples.t_s if on_time else samples.arrival_s, tick, n_ticks)
    k = k[keep]
    flag[k], t[k], z[k] = True, samples.t_s[keep], samples.z[keep]
    if not on_time:
        return SensorTicks(flag, t, z)
    arrive = np.full(n_ticks, n_ticks, np.int64)
    arrive[k] = np.maximum(_place(samples.arrival_s, tick, n_ticks)[0][keep], k)
    return SensorTicks(flag, t, z, arrive)


def rewinds(ticks: tuple[SensorTicks, ...], n_ticks: int) -> np.ndarray:
    """Per tick: how many ticks back the earliest sample arriving at it was taken (0: none)."""
    rewind = np.zeros(n_ticks, np.int64)
    for s in ticks:
        k = np.flatnonzero(s.flag & (s.arrive < n_ticks))
        np.maximum.at(rewind, s.arrive[k], s.arrive[k] - k)
    return rewind


def on_imu_clock(samples: Samples, clock_offset_s: float) -> Samples:
    """A stream's samples with their times on the IMU's clock (stream.clock_offset_s taken off)."""
    if not clock_offset_s:
        return samples
    return samples._replace(t_s=samples.t_s - clock_offset_s, arrival_s=samples.arrival_s - clock_offset_s)


def _clock_offset_s(exp: Experiment, key: str) -> float:
    """A sensor's configured clock offset; 0 for a sensor without a Stream config section."""
    return getattr(getattr(exp, SENSOR_SECTIONS.get(key, ""), None), "clock_offset_s", 0.0)


def tick_inputs(exp: Experiment, s: Streams, aiding: tuple, tick: Fraction, record_ticks: int) -> TickInputs:
    """Per-tick arrays: IMU increments grouped by tick, and each aiding sensor's samples."""
    dt = float(tick)
    n_ticks = int(round(exp.duration_s / dt))
    m = int(tick * Fraction(exp.imu.rate_hz).limit_denominator(schedule.MAX_DENOMINATOR))
    dtheta = s.dtheta_rad[: n_ticks * m].reshape(n_ticks, m, 3)
    dv = s.dv_mps[: n_ticks * m].reshape(n_ticks, m, 3)
    on_time = exp.fusion.latency == "compensate"
    ticks = tuple(
        sensor_ticks(
            on_imu_clock(sensor.samples(s.aiding[sensor.key]), _clock_offset_s(exp, sensor.key)), tick, n_ticks, on_time
        )
        for sensor in aiding
    )
    record_flag = np.zeros(n_ticks, bool)
    record_flag[record_ticks - 1 :: record_ticks] = True
    rewind = rewinds(ticks, n_ticks) if on_time else None
    if rewind is None or not rewind.any():  # nothing late: the plain loop, as with fusion.latency ignore
        return TickInputs(dtheta, dv, tuple(SensorTicks(*t[:3]) for t in ticks), record_flag)
    return TickInputs(dtheta, dv, ticks, record_flag, rewind)


def _filter(exp: Experiment):
    f = exp.filter
    if f.backend == "filterpy":  # the oracle (a test dependency): imported only when asked for
        from navbench.filters.reference import reference_filter

        return reference_filter(f.kind, f.params)
    return make_filter(f.kind, f.params)


def numbers(exp: Experiment, aiding: tuple) -> Numbers:
    """The run's numbers: the error model (the IMU's noise, every registered sensor's
    error_model: the 17 states are there whichever sensors a row uses), each sensor's params."""
    imu, states = exp.imu_si, {}
    for sensor in registry.registered(exp):
        states.update(sensor.error_model(exp))
    noise = es.NoiseDensities(
        accel_m2ps3=jnp.asarray(imu.vrw_mps_per_sqrt_s**2),
        gyro_rad2ps=jnp.asarray(imu.arw_rad_per_sqrt_s**2),
        **{k: v for k, v in states.items() if k in es.NoiseDensities._fields},
    )
    model = es.Params(**{k: v for k, v in states.items() if k in es.Params._fields})
    rule, local_filters = fusion_rules.resolve(exp.fusion.rule, aiding)
    betas = exp.fusion.federated_betas if rule == "federated" else [1.0] * len(local_filters)
    return Numbers(
        model,
        noise,
        tuple(sensor.params(exp) for sensor in aiding),
        jnp.asarray(betas, dtype=jnp.float64),
        jnp.float64(exp.earth.g0_mps2),
    )


def initial_sigma(exp: Experiment, lat0: float) -> np.ndarray:
    """The filters' initial standard deviations (state order of navbench.models.error_state);
    aligned on the mooring (alignment.kind coarse): the velocity floor, and for the attitude the
    part of the alignment's error the IMU biases do not make (initial_covariance adds theirs)."""
    e, s = exp.initial_errors, exp.filter.initial_sigma
    r_m, r_n = (float(r) for r in earth.radii(lat0))
    dlat, dlon = np.abs(e.position_rad)
    pos = [max(dlat, s.position_floor_m / r_m), max(dlon, s.position_floor_m / (r_n * np.cos(lat0)))]
    aligned = exp.alignment.kind == "coarse"
    vel = [0.0, 0.0] if aligned else [abs(e.vE_mps), abs(e.vN_mps)]
    phi = _alignment_sigma(exp, lat0) if aligned else np.abs(e.phi_rad)
    vel = [max(v, s.velocity_floor_mps) for v in vel]
    att = [max(a, s.attitude_floor_rad) for a in phi]
    return np.array(
        pos
        + vel
        + att
        + [s.accel_bias_mps2(exp.earth.g0_mps2)] * 2
        + [s.gyro_drift_radps] * 3
        + [s.clock_bias_m, s.clock_drift_mps, s.dvl_velocity_drift_mps, s.dvl_drift_angle_rad, s.dvl_scale_factor]
    )


def _alignment_sigma(exp: Experiment, lat0: float) -> np.ndarray:
    return alignment.noise_sigma_rad(exp.imu_si.arw_rad_per_sqrt_s, exp.alignment.duration_s, lat0)


def _alignment_window(exp: Experiment, s: Streams, lat0: float) -> tuple:
    """The arguments of navbench.models.alignment's functions for the IMU's first alignment.duration_s."""
    n = int(round(exp.alignment.duration_s * exp.imu.rate_hz))
    return s.dtheta_rad[:n], s.dv_mps[:n], 1.0 / exp.imu.rate_hz, lat0, exp.earth.g0_mps2


def initial_covariance(exp: Experiment, s: Streams, lat0: float, lat_sins: float) -> np.ndarray:
    """The filters' P0: diag(initial_sigma^2) (at the true start latitude lat0); aligned on the
    mooring, with the attitude errors the alignment makes of the IMU biases, phi = J b
    (alignment.bias_sensitivity of this run's increments at the SINS's latitude), added with
    their correlation: P_phi,phi += J P_bb J^T, P_phi,b = J P_bb. Without
    it the filter takes heading and east gyro drift as independent, which they are not on the
    mooring (heading = -eps_E / (Omega cos L)), and is optimistic in both."""
    p = np.diag(initial_sigma(exp, lat0) ** 2)
    if exp.alignment.kind == "coarse":
        j = alignment.bias_sensitivity(*_alignment_window(exp, s, lat_sins))
        biases = slice(es.ACC.start, es.GYRO.stop)
        cross = j @ p[biases, biases]
        turned = cross @ j.T
        p[es.ATT, es.ATT] += 0.5 * (turned + turned.T)  # symmetric to the bit
        p[es.ATT, biases], p[biases, es.ATT] = cross, cross.T
    return p


def initial_carry(exp: Experiment, motion: Motion, st: Setup, run_index: int = 0, s: Streams | None = None) -> Carry:
    """The SINS started from the truth at t = 0 plus the run's initial errors (drawn if
    monte_carlo_draws says so, navbench.sensors.draws), or, aligned on the mooring
    (alignment.kind coarse), with the attitude of the alignment of the streams' IMU and zero
    velocity; zero-mean filters whose P0 is initial_covariance's."""
    t0 = motion.truth(np.array([0.0]))
    e = draws.apply(exp, run_index).initial_errors
    dlat, dlon = e.position_rad
    if exp.alignment.kind == "coarse":
        c_bn, dv0 = alignment.coarse_attitude(*_alignment_window(exp, s, float(t0.lat[0] + dlat))), [0.0, 0.0, 0.0]
    else:
        c_bn = np.asarray(es.error_dcm(jnp.asarray(e.phi_rad))) @ np.asarray(attitude.euler_to_dcm(*t0.euler[0]))
        dv0 = [e.vE_mps, e.vN_mps, 0.0]
    nav = sins.initial_state(t0.lat[0] + dlat, t0.lon[0] + dlon, t0.h[0], t0.v_n[0] + dv0, 0.0, 0.0, 0.0)
    nav = nav._replace(q=attitude.dcm_to_quat(jnp.asarray(c_bn)))
    p0 = jnp.asarray(initial_covariance(exp, s, float(t0.lat[0]), float(t0.lat[0] + dlat)))
    state = st.filter.init(jnp.zeros(es.N), p0)
    locals_ = tuple([state] * len(st.local_filters))
    return Carry(
        nav=nav,
        bias_a=jnp.zeros(3),
        bias_g=jnp.zeros(3),
        locals=locals_,
        fused=state,
        nav_start=nav,
        f_sum=jnp.zeros(3),
        pending_s=jnp.zeros(()),
        nis=jnp.zeros((len(st.aiding), 2)),
        rejected=jnp.zeros(len(st.aiding), jnp.int32) if st.nis_gates else None,
    )


def setup(exp: Experiment, aiding: tuple) -> Setup:
    rule, local_filters = fusion_rules.resolve(exp.fusion.rule, aiding)
    gates, p = (), exp.fusion.nis_gate_probability
    if p is not None:  # each sensor's chi-square quantile of p (its dimension)
        from scipy.stats import chi2

        gates = tuple(float(chi2.ppf(p, sensor.dim)) for sensor in aiding)
    return Setup(
        _filter(exp),
        aiding,
        local_filters,
        rule,
        exp.filter.feedback == "closed",
        1.0 / exp.imu.rate_hz,
        float(exp.fusion_tick()),
        exp.record_ticks(),
        gates,
        exp.fusion.nis_gate_max_rejections if gates else 0,
    )


def _failure(st: Setup, carry, records, t, t_rec) -> str:
    """'' when every filter stayed healthy, else which one failed and when."""
    states = list(carry.locals) + [carry.fused]
    bad = [i for i, s in enumerate(states) if not bool(s.ok)]
    if not bad:
        return ""
    i = bad[0]
    if i < len(carry.locals):
        who = f"local filter {i + 1} ({'+'.join(st.aiding[k].key for k in st.local_filters[i])})"
    else:
        who = "fusion centre"
    healthy = np.asarray(records.ok).all(axis=1)
    when = t_rec[np.argmin(healthy)] if not healthy.all() else t[-1]
    return (
        f"{who}: covariance not positive definite at filter operation {int(states[i].fail_step)}, "
        f"before t = {when:g} s (the run is marked diverged; the filter froze there)"
    )


def prepare(exp: Experiment, motion: Motion, s: Streams, aiding: tuple | None = None, run_index: int = 0) -> Prepared:
    """What the jitted loop runs on: Prepared(Setup, Numbers, initial Carry, TickInputs as JAX arrays),
    with the row's aiding sensors (navbench.sensors.registry.aiding(exp), unless given; a sensor whose
    record the streams lack is simulated by its own simulate)."""
    aiding = registry.aiding(exp) if aiding is None else tuple(aiding)
    missing = {a.key: a.simulate(exp, motion, run_index) for a in aiding if a.key not in s.aiding}
    if missing:
        s = dataclasses.replace(s, aiding={**s.aiding, **missing})
    st = setup(exp, aiding)
    inputs = tick_inputs(exp, s, aiding, exp.fusion_tick(), st.record_ticks)
    return Prepared(
        st, numbers(exp, aiding), initial_carry(exp, motion, st, run_index, s), jax.tree.map(jnp.asarray, inputs)
    )


def _depth(inputs: TickInputs) -> int | None:
    """The ring depth of latency compensation (navbench.fusion.latency), None for the plain loop."""
    return None if inputs.rewind is None else int(np.asarray(inputs.rewind).max())


def _fuse_one(exp: Experiment, prep: Prepared):
    st, num, carry0, inputs = prep
    depth = _depth(inputs)
    if depth is not None:  # compensated latency (the config refuses it with filterpy)
        return jax.device_get(latency.run(st, depth, num, carry0, inputs))
    loop = run_reference if exp.filter.backend == "filterpy" else run
    return jax.device_get(loop(st, num, carry0, inputs))


def _result(motion: Motion, prep: Prepared, out) -> RunResult:
    st, inputs = prep.setup, prep.inputs
    carry, (lat, lon), rec = out
    tick = st.tick_s
    t = np.arange(1, len(lat) + 1) * tick
    t_rec = t[st.record_ticks - 1 :: st.record_ticks]
    truth = motion.truth(t)
    cases = schedule.case_counts({a.key: np.asarray(ticks.flag) for a, ticks in zip(st.aiding, inputs.aiding)}, len(t))
    return RunResult(
        t,
        np.asarray(lat),
        np.asarray(lon),
        truth.lat,
        truth.lon,
        t_rec,
        {k: np.asarray(v) for k, v in rec._asdict().items()},
        motion.truth(t_rec),
        cases,
        tick,
        _failure(st, carry, rec, t, t_rec),
        st.aiding,
    )


def run_experiments(runs: list[tuple], aiding: tuple | None = None) -> list[RunResult]:
    """Fuse several runs, each (exp, run_index, motion, streams): runs of one compile structure
    and shapes as one vmapped batch (navbench.fusion.vmapped), a single run or a filterpy run by the
    one-run loop. Raises what any run's preparation or the batch raises."""
    preps = [prepare(exp, motion, s, aiding, k) for exp, k, motion, s in runs]
    outs = [None] * len(runs)
    for group in vmapped.groups(preps, [exp.filter.backend != "filterpy" for exp, *_ in runs]):
        if len(group) == 1:
            outs[group[0]] = _fuse_one(runs[group[0]][0], preps[group[0]])
            continue
        depths = [_depth(preps[i].inputs) for i in group]
        for i, out in zip(group, vmapped.run([preps[i] for i in group], None if depths[0] is None else max(depths))):
            outs[i] = out
    return [_result(motion, prep, out) for (_, _, motion, _), prep, out in zip(runs, preps, outs)]


def run_experiment(
    exp: Experiment,
    run_index: int = 0,
    motion: Motion | None = None,
    sensor_streams: Streams | None = None,
    aiding: tuple | None = None,
) -> RunResult:
    """Simulate the sensors of Monte Carlo run `run_index` (unless given) and run the fusion
    with the row's aiding sensors (see prepare): run_experiments of one run."""
    motion = Motion(exp.trajectory) if motion is None else motion
    s = streams(exp, motion, run_index) if sensor_streams is None else sensor_streams
    return run_experiments([(exp, run_index, motion, s)], aiding)[0]
