"""The "traditional EKF" of the paper's Table 3: the error model linearised once, at zero error.

X_k = f(0) + F X_{k-1} and z_pred = h(0) + H X with F = df/dx and H = dh/dx at X = 0: the
first-order forms of eq. (16) (eqs. 2, 5, 7 linearised) and of eqs. (17), (18), whatever the
estimate, where `ekf` relinearises f and h at the current estimate. The matrices are the
exact derivatives at zero error (jax.jacfwd), not retyped by hand. Same covariance algebra as
`ekf` (Joseph form).
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp

from . import ekf
from .kalman import masked
from .shapes import Cov, Mask, Obs, ObsCov
from .state import AnyState, Innovation


def predict(state: AnyState, f: Callable, Q: Cov, *args) -> AnyState:
    """x = f(0) + F x, P = F P F^T + Q with F = df/dx at 0.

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
    zero = jnp.zeros_like(state.x)
    F = jax.jacfwd(f)(zero, *args)
    return ekf.propagate(state, f(zero, *args) + F @ state.x, F, Q)


def update(state: AnyState, z: Obs, h: Callable, R: ObsCov, mask: Mask, *args) -> tuple[AnyState, Innovation]:
    """The Kalman update of z predicted by h(0) + H x, H = dh/dx at 0.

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
    zero = jnp.zeros_like(state.x)
    H = jax.jacfwd(h)(zero, *args)
    return ekf.correct(state, z, h(zero, *args) + H @ state.x, H, R, mask)
