"""Batched Monte Carlo: runs of one compile structure fused by one vmapped loop (docs/performance.md).

Runs whose prepared loops (navbench.fusion.runner.prepare) have the same Setup and the same
shapes go through jax.vmap of the one-run loop (navbench.fusion.loop.run, or navbench.fusion.latency.run
with latency compensation), the batch axis leading. Every input leaf that is equal in all
runs of the batch (the sampling schedule: sample flags and times, record ticks, rewinds; the
Numbers of one config; the filters' initial covariance) is passed unbatched: the loop's
`lax.cond` on the schedule then stays a branch instead of becoming a select that runs both
sides at every tick. Run k's numbers do not depend on the other runs of its batch; they
differ from the single run's by rounding (XLA compiles the vmapped loop with other fusions),
amplified by the filter: measured in docs/performance.md.
"""

from __future__ import annotations

import functools

import jax
import numpy as np

from navbench.fusion import latency, loop


def _signature(prep) -> tuple:
    """What must be equal for two prepared runs to share a batch: the Setup, the pytree
    structure and every leaf's shape and dtype."""
    st, *trees = prep
    leaves, treedef = jax.tree.flatten(tuple(trees))
    return st, treedef, tuple((np.shape(a), np.asarray(a).dtype) for a in leaves)


def groups(preps: list, batchable: list[bool]) -> list[list[int]]:
    """Indices of the prepared runs by batch, in order of their first run: runs of one
    signature together, a run that cannot be batched (batchable False) alone."""
    by_key: dict = {}
    out = []
    for i, (prep, ok) in enumerate(zip(preps, batchable)):
        if not ok:
            out.append([i])
            continue
        key = _signature(prep)
        if key not in by_key:
            by_key[key] = []
            out.append(by_key[key])
        by_key[key].append(i)
    return out


def _equal(leaves) -> bool:
    first = np.asarray(leaves[0])
    return all(np.array_equal(first, np.asarray(a)) for a in leaves[1:])


def _split(trees: list):
    """(in_axes, values): a leaf equal in every tree is passed once (axis None), the others
    stacked along a leading batch axis (axis 0)."""
    flat = [jax.tree.flatten(t) for t in trees]
    treedef = flat[0][1]
    axes, values = [], []
    for leaves in zip(*(f[0] for f in flat)):
        if _equal(leaves):
            axes.append(None)
            values.append(leaves[0])
        else:
            axes.append(0)
            values.append(np.stack([np.asarray(a) for a in leaves]))
    return jax.tree.unflatten(treedef, axes), jax.tree.unflatten(treedef, values)


@functools.partial(jax.jit, static_argnums=(0, 1, 2, 3))
def _run(setup: loop.Setup, depth: int | None, axes, size: int, num, carry0, inputs):
    def one(n, c, i):
        return loop.run(setup, n, c, i) if depth is None else latency.run(setup, depth, n, c, i)

    return jax.vmap(one, in_axes=axes, out_axes=0, axis_size=size)(num, carry0, inputs)


def _arguments(preps: list, depth: int | None) -> tuple:
    axes, values = zip(*(_split([getattr(p, field) for p in preps]) for field in ("numbers", "carry0", "inputs")))
    return (preps[0].setup, depth, tuple(axes), len(preps), *values)


def run(preps: list, depth: int | None = None) -> list:
    """The loop's outputs (carry, (lat, lon), records) of each prepared run (loop.Prepared), all
    of one signature, as numpy, from one vmapped call. depth: the ring
    depth of latency compensation (navbench.fusion.latency; the largest of the batch), None without."""
    out = jax.device_get(_run(*_arguments(preps, depth)))
    return [jax.tree.map(lambda a, k=k: a[k], out) for k in range(len(preps))]


def compiled(preps: list, depth: int | None = None):
    """The compiled batch of `run` (for its memory_analysis(), cost_analysis())."""
    return _run.lower(*_arguments(preps, depth)).compile()
