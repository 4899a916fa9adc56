"""Latency compensation in the fusion loop (`fusion.latency: compensate`), by exact re-filtering.

A sample taken at t arrives at t + latency. The loop keeps, in a ring buffer inside the scan
carry, the loop state (SINS, bias compensation, every local filter and the fusion centre) at the
end of each of the last D + 1 ticks, D the longest rewind of the run in ticks. When samples
arrive, it restores the state at the end of the tick before the earliest of their sample ticks
and runs the same fusion ticks (navbench.fusion.loop.make_tick: SINS, time updates, the fusion rule,
closed-loop feedback) again from there to now, each sample at its own sample tick, every sample
that has arrived by now included, and overwrites the buffer with the new states. The estimate
at every tick is therefore exactly what the loop would give had each sample been taken on time
but those not yet arrived were not taken: the re-filtering is exact for any filter kind, fusion
rule and model, linear or not. The price: each arrival re-runs (latency / tick) ticks.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from navbench.fusion.loop import Carry, Numbers, Setup, TickInputs, estimate, make_tick, record


def _tick_input(inputs: TickInputs, i, known_by) -> TickInputs:
    """Tick i's inputs with only the samples that have arrived by tick known_by."""
    inp = jax.tree.map(lambda a: a[i], inputs._replace(rewind=None))
    aiding = tuple(t._replace(flag=t.flag & (t.arrive <= known_by), arrive=None) for t in inp.aiding)
    return inp._replace(aiding=aiding)


@jax.jit(static_argnums=(0, 1))
def run(setup: Setup, depth: int, num: Numbers, carry0: Carry, inputs: TickInputs):
    """fusion.run with latency compensation: inputs hold each sample at its sample tick, with
    its arrival tick (SensorTicks.arrive) and, per tick, how far back the earliest sample arriving
    at it was taken (TickInputs.rewind, at most `depth` ticks). Same outputs as fusion.run."""
    step = make_tick(setup, num)
    slots = depth + 2  # slot (i + 1) % slots: the state at the end of tick i (slot 0: carry0)
    ring0 = jax.tree.map(lambda a: jnp.repeat(jnp.asarray(a)[None], slots, axis=0), carry0)

    def put(ring, i, c):
        return jax.tree.map(lambda r, a: r.at[i % slots].set(a), ring, c)

    def tick(state, k):
        carry, ring = state

        def on_time(_):
            c = step(carry, _tick_input(inputs, k, k))
            return c, put(ring, k + 1, c)

        def again(_):
            start = k - inputs.rewind[k]

            def body(i, cr):
                c = step(cr[0], _tick_input(inputs, i, k))
                return c, put(cr[1], i + 1, c)

            first = jax.tree.map(lambda r: r[start % slots], ring)
            return jax.lax.fori_loop(start, k + 1, body, (first, ring))

        carry, ring = jax.lax.cond(inputs.rewind[k] > 0, again, on_time, None)
        return (carry, ring), estimate(carry)

    r = setup.record_ticks
    blocks = jnp.arange(inputs.record_flag.shape[0]).reshape(-1, r)

    def block(state, ks):
        state, per_tick = jax.lax.scan(tick, state, ks)
        return state, (per_tick, record(state[0]))

    (carry, _), (per_tick, records) = jax.lax.scan(block, (carry0, ring0), blocks)
    lat, lon = (a.reshape(-1) for a in per_tick)
    return carry, (lat, lon), records
