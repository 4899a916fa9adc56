"""Sigma-point Kalman filter, generic over a point rule (CKF: paper sec. 2.4; UKF).

A rule gives unit points `xi` (n, N) and mean/covariance weights `wm`, `wc` (N,):
the points of N(x, S S^T) are x + S xi_i, with S the lower Cholesky factor of P.
"""
from typing import NamedTuple

import jax
import jax.numpy as jnp

from .kalman import gain, masked, symmetrize
from .state import Innovation, advance


class Rule(NamedTuple):
    xi: jax.Array
    wm: jax.Array
    wc: jax.Array


def spread(g, x, S, rule, *args):
    """Points x + S xi_i through g: weighted mean of g, deviations dX (n, N), dY (m, N)."""
    dX = S @ rule.xi
    Y = jax.vmap(lambda p: g(p, *args), in_axes=1, out_axes=1)(x[:, None] + dX)
    y = Y @ rule.wm
    return y, dX, Y - y[:, None]


def moments(g, x, S, rule, *args):
    """Mean of g, its covariance and the cross-covariance with x (paper sec. 2.4)."""
    y, dX, dY = spread(g, x, S, rule, *args)
    return y, (dY * rule.wc) @ dY.T, (dX * rule.wc) @ dY.T


def predict(make_rule, state, f, Q, *args):
    """Time update: points from P = S S^T through f; x, P = their moments, P + Q."""
    S = jnp.linalg.cholesky(state.P)
    x, P, _ = moments(f, state.x, S, make_rule(state.x.shape[0]), *args)
    return advance(state, state._replace(x=x, P=symmetrize(P + Q)))


def update(make_rule, state, z, h, R, mask, *args):
    """Measurement update on points redrawn from the predicted P.

    K = P_xz P_zz^-1, x += K (z - z_pred), P -= K P_zz K^T. Returns (state, Innovation).
    """
    z, h, R = masked(z, h, R, mask)
    S = jnp.linalg.cholesky(state.P)
    zp, Pzz, Pxz = moments(h, state.x, S, make_rule(state.x.shape[0]), *args)
    innov = Innovation(z - zp, Pzz + R, mask)
    K = gain(Pxz, jnp.linalg.cholesky(innov.S))
    new = state._replace(x=state.x + K @ innov.y, P=symmetrize(state.P - K @ innov.S @ K.T))
    return advance(state, new, innov, jnp.any(mask))
