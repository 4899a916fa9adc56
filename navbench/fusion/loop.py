"""The asynchronous SINS/BD/DVL integration loop (paper section 3.2, Figure 3), one jitted scan.

Every fusion tick: the SINS integrates the IMU increments of the tick (IMU biases compensated
with their fed-back estimates); each local filter makes its time update with the error model
(eq. 16) about the SINS solution; a local filter whose aiding sensor (navbench.sensors.aiding)
has a sample at this tick makes its measurement update (eq. 17 for Beidou, eq. 18 for the DVL);
the fusion rule (navbench.fusion.rules: paper, paper_exact, federated, single) combines them.

Closed loop (default): X_f's position, velocity, attitude and IMU-bias parts are corrected into
the SINS and the bias compensation, and removed from every filter's estimate (each local filter
keeps estimating the remaining error of the one shared SINS). Open loop: the SINS runs free and
the estimate is the SINS corrected by X_f.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from navbench.filters import Filter
from navbench.filters.state import nis, no_innovation
from navbench.fusion import rules
from navbench.models import error_state as es
from navbench.native import time_update
from navbench.physics import attitude, sins


class SensorTicks(NamedTuple):
    """One aiding sensor's samples by tick (leading axis: ticks): whether a sample arrived by
    the tick, its sample time (s) and its measurement (ticks, m). With latency compensation
    (navbench.fusion.latency) a sample sits at its sample tick and `arrive` is the tick it arrives at."""

    flag: jax.Array
    t: jax.Array
    z: jax.Array
    arrive: jax.Array | None = None


class TickInputs(NamedTuple):
    """Per-tick inputs (leading axis: ticks): IMU increments (ticks, M, 3), each aiding
    sensor's samples (in Setup.aiding order), whether the tick ends a record interval."""

    dtheta: jax.Array
    dv: jax.Array
    aiding: tuple
    record_flag: jax.Array
    rewind: jax.Array | None = None  # compensation: ticks back to the earliest sample arriving now


class Setup(NamedTuple):
    """The static structure of a run (hashable: it selects the compiled program)."""

    filter: Filter
    aiding: tuple  # the aiding sensors (navbench.sensors.aiding), in the row's order
    local_filters: tuple[tuple[int, ...], ...]  # indices into aiding of each local filter's sensors
    rule: str  # "single", "paper", "paper_exact", "federated" or a registered one: its step is rules.RULES[rule]
    closed_loop: bool
    imu_dt: float
    tick_s: float
    record_ticks: int
    nis_gates: tuple = ()  # per aiding sensor, the NIS above which a sample is not applied; (): no gate
    nis_gate_max_rejections: int = 0  # the samples in a row a gate may refuse; the next one is applied


class Numbers(NamedTuple):
    """The numeric parameters of a run (a pytree: changing them does not recompile)."""

    model: es.Params
    noise: es.NoiseDensities
    aiding: tuple  # each aiding sensor's params(exp)
    betas: jax.Array  # (filters,)
    g0: jax.Array


class Carry(NamedTuple):
    """The loop state: the SINS (now and at the last filter step), the fed-back IMU bias
    compensation, the local filters and the fusion centre, and what the lazy time update
    has accumulated since the last filter step."""

    nav: sins.NavState
    bias_a: jax.Array
    bias_g: jax.Array
    locals: tuple
    fused: object
    nav_start: sins.NavState
    f_sum: jax.Array
    pending_s: jax.Array
    nis: jax.Array | None = None  # (sensors, 2): each aiding sensor's sum of NIS and count of updates
    rejected: jax.Array | None = None  # (sensors,): the samples in a row each sensor's NIS gate refused


class Prepared(NamedTuple):
    """What the loop runs one run on (navbench.fusion.runner.prepare): its Setup, Numbers, initial
    Carry and per-tick inputs."""

    setup: Setup
    numbers: Numbers
    carry0: Carry
    inputs: TickInputs


class Record(NamedTuple):
    """What is kept at every record time (the end of each block of record_ticks ticks)."""

    lat: jax.Array
    lon: jax.Array
    v: jax.Array
    q: jax.Array
    x: jax.Array
    P: jax.Array
    bias_a: jax.Array
    bias_g: jax.Array
    ok: jax.Array
    fail_step: jax.Array
    nis: jax.Array | None = None  # Carry.nis so far (cumulative)


def _nominal(nav: sins.NavState, f_n):
    return es.Nominal(nav.lat, nav.lon, nav.h, nav.v, attitude.quat_to_dcm(nav.q), f_n)


def _feedback(carry: Carry, delta) -> Carry:
    """Correct the SINS and the IMU-bias compensation by delta (the fed-back part of X_f)."""
    nav = carry.nav
    q_fix = attitude.dcm_to_quat(es.error_dcm(delta[es.ATT]).T)  # C_n'^n
    lat, lon, v = es.corrected(delta, nav.lat, nav.lon, nav.v)
    nav = nav._replace(lat=lat, lon=lon, v=v, q=attitude.quat_normalize(attitude.quat_mul(q_fix, nav.q)))
    shift = jnp.zeros(es.N).at[es.FED_BACK].set(delta)
    return carry._replace(
        nav=nav,
        bias_a=carry.bias_a + jnp.concatenate([delta[es.ACC], jnp.zeros(1)]),
        bias_g=carry.bias_g + delta[es.GYRO],
        locals=tuple(s._replace(x=s.x - shift) for s in carry.locals),
        fused=carry.fused._replace(x=carry.fused.x - shift),
    )


def _sins_tick(setup: Setup, num: Numbers):
    """The SINS step of a tick: the IMU samples (unrolled), fed-back biases removed, summing C_b^n' dv (eq. 5)."""

    def sins_tick(carry: Carry, inp: TickInputs):
        dth = inp.dtheta - carry.bias_g * setup.imu_dt
        dvel = inp.dv - carry.bias_a * setup.imu_dt
        nav, f_sum = carry.nav, carry.f_sum
        for j in range(dth.shape[0]):
            f_sum = f_sum + attitude.quat_to_dcm(nav.q) @ dvel[j]
            nav = sins.step(nav, dth[j], dvel[j], setup.imu_dt, num.g0)
        return carry._replace(nav=nav, f_sum=f_sum, pending_s=carry.pending_s + setup.tick_s)

    return sins_tick


def make_steps(setup: Setup, num: Numbers):
    """The two steps of a fusion tick: the SINS, and the filter step that follows it at ticks
    with a measurement or a record.

    The filters' time update is lazy: it runs over the time since the last filter step, at
    the next tick that has a measurement or a record (a tick of case (d) only accumulates).
    In closed loop the fed-back error states are zero after every step, so case (d)'s
    X_f(k|k-1) adds nothing to the SINS; predicting once over two ticks instead of twice
    differs by the Heun integration error of the error dynamics (far below rounding of the
    states' scales) and halves the cost of the paper's schedule.
    """
    flt = setup.filter
    time_update.install()  # es.transition's time update as one kernel where it builds (CPU)

    def filter_step(carry: Carry, inp: TickInputs) -> Carry:
        dt = carry.pending_s
        f_n = carry.f_sum / dt
        nom0, nom1 = _nominal(carry.nav_start, f_n), _nominal(carry.nav, f_n)

        def predict(state, beta):
            q = es.process_noise(state.x, nom1, num.noise, dt) / beta
            return flt.predict(state, es.transition, q, nom0, nom1, num.model, dt)

        # each sensor's measurement of its latest sample; the update runs only at a new one
        measured = [
            sensor.measurement(p, nom1, ticks.t, ticks.z)
            for sensor, p, ticks in zip(setup.aiding, num.aiding, inp.aiding)
        ]

        nis_of, rejected = (
            {},
            {},
        )  # sensor index -> [NIS, 1] of its update at this step ([0, 0] without one); the gate's streak

        def update_if_sampled(i, state):
            """Sensor i's measurement update of state if it has a sample at this tick: (state, Innovation)."""
            z, h, r, args, late_args = measured[i]
            m = setup.aiding[i].dim

            def apply(s):
                return flt.update(s, z, h, r, jnp.ones(m, bool), nom1, *args, *(late_args() if late_args else ()))

            out = jax.lax.cond(inp.aiding[i].flag, apply, lambda s: (s, no_innovation(es.N, m)), state)
            if setup.nis_gates:  # fusion.nis_gate_*: an outlier is not applied, unless the last few were not
                keep = (nis(out[1]) <= setup.nis_gates[i]) | (carry.rejected[i] >= setup.nis_gate_max_rejections)
                out = jax.tree.map(lambda u, s: jnp.where(keep, u, s), out, (state, no_innovation(es.N, m)))
                rejected[i] = jnp.where(
                    inp.aiding[i].flag, jnp.where(keep, 0, carry.rejected[i] + 1), carry.rejected[i]
                )
            applied = inp.aiding[i].flag & out[1].mask.any()  # a refused update leaves its rows masked
            nis_of[i] = jnp.stack([jnp.where(applied, nis(out[1]), 0.0), applied.astype(jnp.float64)])
            return out

        fused, locals_ = rules.RULES[setup.rule](setup, num, carry, inp, predict, update_if_sampled)
        carry = carry._replace(locals=tuple(locals_), fused=fused)
        if rejected:
            carry = carry._replace(rejected=jnp.stack([rejected[i] for i in range(len(setup.aiding))]))
        if carry.nis is not None:
            carry = carry._replace(nis=carry.nis + jnp.stack([nis_of[i] for i in range(len(setup.aiding))]))
        if setup.closed_loop:
            carry = _feedback(carry, fused.x[es.FED_BACK])
        return carry._replace(nav_start=carry.nav, f_sum=jnp.zeros(3), pending_s=jnp.zeros(()))

    return _sins_tick(setup, num), filter_step


def _needs_filter(inp: TickInputs):
    needs = inp.record_flag
    for ticks in inp.aiding:
        needs = needs | ticks.flag
    return needs


def estimate(carry: Carry):
    """The estimated (lat, lon): the SINS corrected by X_f (X_f's position is 0 in closed loop)."""
    nav = carry.nav
    return es.corrected(carry.fused.x, nav.lat, nav.lon, nav.v)[:2]


def record(carry: Carry) -> Record:
    ok = jnp.stack([s.ok for s in carry.locals] + [carry.fused.ok])
    fail = jnp.stack([s.fail_step for s in carry.locals] + [carry.fused.fail_step])
    nav, x = carry.nav, carry.fused.x
    return Record(nav.lat, nav.lon, nav.v, nav.q, x, carry.fused.P, carry.bias_a, carry.bias_g, ok, fail, carry.nis)


def make_tick(setup: Setup, num: Numbers):
    """One fusion tick, carry -> carry: the SINS, then the filter step if the tick needs one."""
    sins_tick, filter_step = make_steps(setup, num)

    def tick(carry: Carry, inp: TickInputs) -> Carry:
        return jax.lax.cond(_needs_filter(inp), filter_step, lambda c, _: c, sins_tick(carry, inp), inp)

    return tick


@jax.jit(static_argnums=0)
def run(setup: Setup, num: Numbers, carry0: Carry, inputs: TickInputs):
    """Run every tick; inputs have a leading axis of blocks * record_ticks ticks.
    Returns the final carry, the per-tick estimated (lat, lon) and the per-block Records."""
    step = make_tick(setup, num)

    def tick(carry, inp):
        carry = step(carry, inp)
        return carry, estimate(carry)

    r = setup.record_ticks
    blocks = jax.tree.map(lambda a: a.reshape((a.shape[0] // r, r) + a.shape[1:]), inputs)

    def block(carry, inp):
        carry, per_tick = jax.lax.scan(tick, carry, inp)
        return carry, (per_tick, record(carry))

    carry, (per_tick, records) = jax.lax.scan(block, carry0, blocks)
    lat, lon = (a.reshape(-1) for a in per_tick)
    return carry, (lat, lon), records


def run_reference(setup: Setup, num: Numbers, carry0: Carry, inputs: TickInputs):
    """`run` for a filter that works on concrete arrays (the filterpy reference backend): the
    same steps, the SINS jitted, the filter steps eager (jax.disable_jit), in a Python loop."""
    sins_tick, filter_step = make_steps(setup, num)
    sins_jit = jax.jit(sins_tick)
    carry, lat, lon, records = carry0, [], [], []
    for k in range(inputs.record_flag.shape[0]):
        inp = jax.tree.map(lambda a: a[k], inputs)
        carry = sins_jit(carry, inp)
        if bool(_needs_filter(inp)):
            with jax.disable_jit():
                carry = filter_step(carry, inp)
        lat_k, lon_k = estimate(carry)
        lat.append(lat_k)
        lon.append(lon_k)
        if bool(inp.record_flag):
            records.append(record(carry))
    return carry, (jnp.stack(lat), jnp.stack(lon)), jax.tree.map(lambda *a: jnp.stack(a), *records)
