"""Run a filter over a whole measurement sequence, with the JAX or the filterpy backend."""

from __future__ import annotations

from typing import Callable

import jax

from .factory import make_filter
from .shapes import Cov, MaskSeries, Mean, ObsCov, ObsSeries
from .state import Track


def run_sequence(
    kind: str,
    x0: Mean,
    P0: Cov,
    f: Callable,
    h: Callable,
    Q: Cov,
    R: ObsCov,
    zs: ObsSeries,
    masks: MaskSeries,
    f_args: tuple = (),
    h_args: tuple = (),
    backend: str = "jax",
    params=None,
) -> Track:
    """Predict then update at each of T steps.

    Operation 2k is the predict and 2k + 1 the update of step k, as counted by fail_step.

    Parameters
    ----------
    kind : str
        The filter kind (factory.make_filter).
    x0 : (n,), state units
    P0 : (n, n), state units squared
    f, h : callable
        f(x, *fa) -> (n,), h(x, *ha) -> (m,).
    Q : (n, n), state units squared
    R : (m, m), measurement units squared
    zs : (T, m), measurement units
    masks : (T, m) bool
    f_args, h_args : tuple of arrays
        The per-step extra arguments of f and h, each with a leading T axis.
    backend : {"jax", "filterpy"}
        "jax": jit/vmap-able (lax.scan); "filterpy": the reference oracle.
    params : optional
        The kind's parameter record (factory.make_filter).

    Returns
    -------
    Track
        Means (T, n), covariances (T, n, n), final health.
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
