"""Sigma-point Kalman filter, generic over a point rule (CKF: paper sec. 2.4; UKF).

The state carries S, the lower Cholesky factor of P = S S^T (a SqrtGaussState):
the points of N(x, P) are x, x + c S_i and x - c S_i (i = 1..n; the centre x only
for rules of 2n + 1 points), with mean weights `wm` and covariance weights `wc`.
Each new covariance is factored once, when it is made, which is also its check.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp

from .kalman import gain, masked, symmetrize
from .shapes import Cov, CrossCov, Mask, Mean, Obs, ObsCov, ObsSpread, StateSpread
from .state import Innovation, SqrtGaussState, advance


class Rule(NamedTuple):
    """A sigma-point rule: points x +/- c S_i (and x itself where the weights have a centre), mean
    weights wm and covariance weights wc (2n or 2n + 1,)."""

    c: float
    wm: jax.Array
    wc: jax.Array


def spread(g: Callable, x: Mean, S: Cov, rule: Rule, *args) -> tuple[Obs, StateSpread, ObsSpread]:
    """The points through g: weighted mean of g and the deviations of the points and of their images.

    Parameters
    ----------
    g : callable
        g(x, *args) -> (m,).
    x : (n,), state units
    S : (n, n)
        A square root of the covariance, P = S S^T.
    rule : Rule
        Of p = 2n or 2n + 1 points.
    *args
        g's extra arguments.

    Returns
    -------
    y : (m,)
    dX : (n, p)
    dY : (m, p)
    """
    n = x.shape[0]
    centre = [jnp.zeros((n, 1))] if rule.wm.shape[0] == 2 * n + 1 else []
    dX = rule.c * jnp.hstack(centre + [S, -S])
    Y = jax.vmap(lambda p: g(p, *args), in_axes=1, out_axes=1)(x[:, None] + dX)
    y = Y @ rule.wm
    return y, dX, Y - y[:, None]


def moments(g: Callable, x: Mean, S: Cov, rule: Rule, *args) -> tuple[Obs, ObsCov, CrossCov]:
    """Mean of g, its covariance and the cross-covariance with x (paper sec. 2.4).

    Parameters
    ----------
    g : callable
        g(x, *args) -> (m,).
    x : (n,), state units
    S : (n, n)
        P = S S^T.
    rule : Rule
    *args
        g's extra arguments.

    Returns
    -------
    y : (m,)
    Pyy : (m, m)
    Pxy : (n, m)
    """
    y, dX, dY = spread(g, x, S, rule, *args)
    return y, (dY * rule.wc) @ dY.T, (dX * rule.wc) @ dY.T


TIME_UPDATES: dict[Callable, Callable] = {}
"""A transition's whole time update as one kernel, f -> kernel(x, S, rule, Q, *args) -> (x, S), used
by predict for rules of 2n points (navbench.native.time_update registers es.transition's)."""


def predict(make_rule: Callable, state: SqrtGaussState, f: Callable, Q: Cov, *args) -> SqrtGaussState:
    """Time update: x, P = moments of f over the points, P + Q; S = cholesky(P).

    Parameters
    ----------
    make_rule : callable
        make_rule(n) -> Rule, the point rule of n states.
    state : GaussState or SqrtGaussState
    f : callable
        f(x, *args) -> (n,), the state transition.
    Q : (n, n), state units squared
        Process-noise covariance.
    *args
        f's extra arguments.

    Returns
    -------
    GaussState or SqrtGaussState
        The predicted state (the prior kept, marked failed, if refused: state.advance).
    """
    rule = make_rule(state.x.shape[0])
    kernel = TIME_UPDATES.get(f)
    if kernel is not None and rule.wm.shape[0] == 2 * state.x.shape[0]:
        x, S = kernel(state.x, state.S, rule, Q, *args)
    else:
        x, P, _ = moments(f, state.x, state.S, rule, *args)
        S = jnp.linalg.cholesky(symmetrize(P + Q))
    return advance(state, state._replace(x=x, S=S))


def update(
    make_rule: Callable, state: SqrtGaussState, z: Obs, h: Callable, R: ObsCov, mask: Mask, *args
) -> tuple[SqrtGaussState, Innovation]:
    """Measurement update on the points of the predicted P = S S^T.

    K = P_xz P_zz^-1, x += K (z - z_pred), P -= K P_zz K^T.

    Parameters
    ----------
    make_rule : callable
        make_rule(n) -> Rule, the point rule of n states.
    state : GaussState or SqrtGaussState
    z : (m,), measurement units
    h : callable
        h(x, *args) -> (m,), the measurement function.
    R : (m, m), measurement units squared
    mask : (m,) bool
        The rows present (kalman.masked).
    *args
        h's extra arguments.

    Returns
    -------
    state : GaussState or SqrtGaussState
    innov : Innovation
    """
    z, h, R = masked(z, h, R, mask)
    zp, Pzz, Pxz = moments(h, state.x, state.S, make_rule(state.x.shape[0]), *args)
    innov = Innovation(z - zp, Pzz + R, Pxz, mask)
    K = gain(Pxz, jnp.linalg.cholesky(innov.cov))
    P = symmetrize(state.P - K @ innov.cov @ K.T)
    new = state._replace(x=state.x + K @ innov.y, S=jnp.linalg.cholesky(P))
    return advance(state, new, innov, jnp.any(mask))
