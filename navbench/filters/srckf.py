"""Square-root cubature Kalman filter (Arasaratnam & Haykin 2009, IEEE TAC 54(6), sec. V).

Carries S with P = S S^T (a SqrtGaussState) and never forms P to factor it:
every new square root is Tria(A) = R^T from the QR factorisation of A^T, so
Tria(A) Tria(A)^T = A A^T. Same points and weights as the CKF (paper eq. 15);
equal to the CKF up to rounding.
"""

from __future__ import annotations

from typing import Callable

import jax.numpy as jnp

from . import ckf
from .kalman import gain, masked
from .shapes import Cov, Mask, Obs, ObsCov, Root
from .sigma import spread
from .state import Innovation, SqrtGaussState, advance


def tria(A: Root) -> Cov:
    """Lower-triangular square root of A A^T by QR of A^T.

    Parameters
    ----------
    A : (n, k)

    Returns
    -------
    (n, n)
    """
    return jnp.linalg.qr(A.T, mode="r").T


def sqrt_psd(Q: Cov) -> Cov:
    """A square root A A^T = Q of a positive semi-definite noise covariance.

    Zero variances are allowed (rounding below zero is clipped); a clearly negative eigenvalue
    gives NaN, so an indefinite Q or R is reported, not hidden.

    Parameters
    ----------
    Q : (n, n)

    Returns
    -------
    (n, n)
    """
    w, V = jnp.linalg.eigh(Q)
    tol = Q.shape[0] * jnp.finfo(Q.dtype).eps * jnp.max(jnp.abs(w))
    return V * jnp.sqrt(jnp.where(w > -tol, jnp.clip(w, 0.0), w))


def _weighted(g, state, *args):
    """Mean of g over the cubature points and sqrt(w)-weighted deviations of x and g."""
    rule = ckf.rule(state.x.shape[0])
    y, dX, dY = spread(g, state.x, state.S, rule, *args)
    sw = jnp.sqrt(rule.wc)
    return y, dX * sw, dY * sw


def predict(state: SqrtGaussState, f: Callable, Q: Cov, *args) -> SqrtGaussState:
    """x = mean of f(points), S = Tria([weighted deviations, sqrt(Q)]).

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
    x, _, dXf = _weighted(f, state, *args)
    return advance(state, state._replace(x=x, S=tria(jnp.hstack([dXf, sqrt_psd(Q)]))))


def update(
    state: SqrtGaussState, z: Obs, h: Callable, R: ObsCov, mask: Mask, *args
) -> tuple[SqrtGaussState, Innovation]:
    """S_zz = Tria([Z, sqrt(R)]), K = P_xz (S_zz S_zz^T)^-1, S = Tria([X - K Z, K sqrt(R)]).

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
    zp, X, Z = _weighted(h, state, *args)
    SR = sqrt_psd(R)
    Szz = tria(jnp.hstack([Z, SR]))
    Pxz = X @ Z.T
    K = gain(Pxz, Szz)
    innov = Innovation(z - zp, Szz @ Szz.T, Pxz, mask)
    S = tria(jnp.hstack([X - K @ Z, K @ SR]))
    return advance(state, state._replace(x=state.x + K @ innov.y, S=S), innov, jnp.any(mask))
