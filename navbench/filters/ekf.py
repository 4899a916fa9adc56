"""Extended Kalman filter; Jacobians by jax.jacfwd of the same f and h as the other filters."""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp

from .kalman import gain, masked, symmetrize
from .shapes import Cov, Jacobian, Mask, Mean, Obs, ObsCov
from .state import AnyState, GaussState, Innovation, advance


def predict(state: AnyState, f: Callable, Q: Cov, *args) -> AnyState:
    """x = f(x), P = F P F^T + Q with F = df/dx at the prior mean.

    Parameters
    ----------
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
    F = jax.jacfwd(f)(state.x, *args)
    return propagate(state, f(state.x, *args), F, Q)


def propagate(state: GaussState, x: Mean, F: Cov, Q: Cov) -> GaussState:
    """The state with mean x and covariance F P F^T + Q.

    Parameters
    ----------
    state : GaussState
    x : (n,), state units
        The predicted mean.
    F : (n, n)
        The transition matrix.
    Q : (n, n), state units squared

    Returns
    -------
    GaussState
    """
    P = symmetrize(F @ state.P @ F.T + Q)
    return advance(state, state._replace(x=x, P=P))


def update(state: AnyState, z: Obs, h: Callable, R: ObsCov, mask: Mask, *args) -> tuple[AnyState, Innovation]:
    """K = P H^T (H P H^T + R)^-1, Joseph form, with H = dh/dx at the prior mean (correct).

    Parameters
    ----------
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
    return correct(state, z, h(state.x, *args), jax.jacfwd(h)(state.x, *args), R, mask)


def correct(
    state: GaussState, z: Obs, z_pred: Obs, H: Jacobian, R: ObsCov, mask: Mask
) -> tuple[GaussState, Innovation]:
    """The Kalman update of z predicted as z_pred with sensitivity H, Joseph form.

    K = P H^T (H P H^T + R)^-1, P = (I - K H) P (I - K H)^T + K R K^T.

    Parameters
    ----------
    state : GaussState
    z, z_pred : (m,), measurement units
        The (masked) measurement and its prediction.
    H : (m, n)
        dh/dx.
    R : (m, m), measurement units squared
    mask : (m,) bool

    Returns
    -------
    state : GaussState
    innov : Innovation
    """
    Pxz = state.P @ H.T
    innov = Innovation(z - z_pred, H @ Pxz + R, Pxz, mask)
    K = gain(Pxz, jnp.linalg.cholesky(innov.cov))
    A = jnp.eye(state.x.shape[0]) - K @ H
    P = symmetrize(A @ state.P @ A.T + K @ R @ K.T)
    return advance(state, state._replace(x=state.x + K @ innov.y, P=P), innov, jnp.any(mask))
