"""The full 10,800 s paper run (CKF, SINS/BD/DVL, one seed): sensors simulated once, then the
jitted fusion loop; its first call (JIT compile + run) and the median of later calls. Then
where the time goes: one filter step of each sampling case (a)-(d) and one SINS tick, each
repeated inside one jitted loop from the state 60 s into the run."""

from __future__ import annotations

import statistics
from pathlib import Path

import jax
import jax.numpy as jnp

from bench.timing import first_call_time, median_time
from navbench.fusion import loop, runner
from navbench.fusion.runner import run_experiment
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file
from navbench.sensors import simulation

TABLE2 = Path(__file__).resolve().parents[1] / "configs" / "paper" / "table2.yaml"
STEP_REPEATS = 2000
STEP_ROUNDS = 9


def _step_costs(exp, motion) -> list[dict]:
    """Microseconds per filter step of each case, and per SINS tick (the ticks' counts in
    the paper run weight them into the run's time)."""
    exp = exp.model_copy(update={"duration_s": 60.0})
    s = simulation.streams(exp, motion, 0)
    st, num, carry0, inputs = runner.prepare(exp, motion, s)
    carry, _, _ = loop.run(st, num, carry0, inputs)
    sins_tick, filter_step = loop.make_steps(st, num)
    inp = jax.tree.map(lambda a: a[9], inputs)  # a tick two DVL samples after the last one
    carry = sins_tick(carry, inp)

    def repeated(step):
        repeats = jax.jit(lambda c0: jax.lax.fori_loop(0, STEP_REPEATS, lambda i, c: step(c), c0))
        repeats(carry)
        return lambda: jax.block_until_ready(repeats(carry))

    loops = {}
    for case, bd, dvl in (
        ("(d) none: time update only", False, False),
        ("(b) DVL only", False, True),
        ("(a) BD only", True, False),
        ("(c) both", True, True),
    ):
        flags = {"bd": bd, "dvl": dvl}
        i = inp._replace(aiding=tuple(t._replace(flag=jnp.bool_(flags[a.key])) for a, t in zip(st.aiding, inp.aiding)))
        # the same SINS interval every time: only the filters' state moves on
        loops[f"filter step, case {case}"] = repeated(
            lambda c, i=i: filter_step(c, i)._replace(
                nav=carry.nav, nav_start=carry.nav_start, f_sum=carry.f_sum, pending_s=carry.pending_s
            )
        )
    loops["SINS tick (5 IMU samples)"] = repeated(lambda c: sins_tick(c, inp))
    times = {name: [] for name in loops}
    for _ in range(STEP_ROUNDS):  # round-robin, so that a slow spell of the machine hits every row
        for name, timed in loops.items():
            times[name].append(median_time(timed, repeat=1))
    return [{"benchmark": name, "us_per_step": statistics.median(t) / STEP_REPEATS * 1e6} for name, t in times.items()]


def latency_rows(exp, motion, latency_s: float = 1.0, repeat: int = 3) -> list[dict]:
    """The paper run with Beidou latency `latency_s`: fusion.latency ignore (the plain loop,
    the sample applied on arrival) against compensate (re-filtering from the sample tick on
    every arrival, navbench.fusion.latency); the issue's budget is 2x."""
    exp = exp.model_copy(update={"beidou": exp.beidou.model_copy(update={"latency_s": latency_s})})
    s = simulation.streams(exp, motion, 0)
    rows, medians = [], {}
    for mode in ("ignore", "compensate"):
        e = exp.model_copy(update={"fusion": exp.fusion.model_copy(update={"latency": mode})})
        run_once = lambda e=e: run_experiment(e, 0, motion, s)  # noqa: E731
        first = first_call_time(run_once)
        medians[mode] = median_time(run_once, repeat=repeat)
        rows.append(
            {
                "benchmark": f"paper run, Beidou latency {latency_s:g} s, fusion.latency {mode}",
                "median_s": medians[mode],
                "first_call_s": first,
            }
        )
    rows[-1]["note"] = f"{medians['compensate'] / medians['ignore']:.2f}x ignore (budget 2x)"
    return rows


def run() -> list[dict]:
    exp = batch_file.rows(TABLE2)[2]  # SINS/BD/DVL, CKF
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)

    def fusion_run():
        return run_experiment(exp, 0, motion, s)

    first = first_call_time(fusion_run)
    median = median_time(fusion_run, repeat=3)
    ticks = round(exp.duration_s / float(exp.fusion_tick()))
    return (
        [
            {
                "benchmark": "paper run, CKF SINS/BD/DVL, 10,800 s (fusion loop)",
                "median_s": median,
                "first_call_s": first,
                "target_s": 5.0,
                "note": f"compile ~{first - median:.1f} s; {median / ticks * 1e6:.1f} us/tick "
                "(issue #14: at most 5 s, goal 2 s)",
            }
        ]
        + latency_rows(exp, motion)
        + _step_costs(exp, motion)
    )
