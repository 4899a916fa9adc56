"""Run a filter over a whole measurement sequence, with the JAX or the filterpy backend."""

import jax

from .factory import make_filter
from .state import Track


def run_sequence(kind, x0, P0, f, h, Q, R, zs, masks, f_args=(), h_args=(), backend="jax", params=None):
    """predict then update at each of T steps; zs (T, m), masks (T, m) bool.

    f_args, h_args: tuples of arrays with a leading T axis, the per-step extra
    arguments of f(x, *args) and h(x, *args). backend: "jax" (jit/vmap-able,
    lax.scan) or "filterpy" (the reference oracle). Operation 2k is the predict
    and 2k + 1 the update of step k, as counted by fail_step. params: the kind's
    parameter record (factory.make_filter).
    """
    if backend == "filterpy":
        from .reference import run_filterpy

        return run_filterpy(kind, x0, P0, f, h, Q, R, zs, masks, f_args, h_args, params)
    if backend != "jax":
        raise ValueError(f"unknown backend {backend!r}; expected 'jax' or 'filterpy'")
    flt = make_filter(kind, params)

    def step(state, inputs):
        z, mask, fa, ha = inputs
        state = flt.predict(state, f, Q, *fa)
        state, _ = flt.update(state, z, h, R, mask, *ha)
        return state, (state.x, state.P)

    final, (xs, Ps) = jax.lax.scan(step, flt.init(x0, P0), (zs, masks, tuple(f_args), tuple(h_args)))
    return Track(xs, Ps, final.ok, final.fail_step)
