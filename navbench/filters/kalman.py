"""Kalman-update algebra shared by all filters: masking, gain, symmetry."""

from __future__ import annotations

from typing import Callable

import jax.numpy as jnp
from jax.scipy.linalg import cho_solve

from .shapes import Cov, CrossCov, Mask, Obs, ObsCov


def masked(z: Obs, h: Callable, R: ObsCov, mask: Mask) -> tuple[Obs, Callable, ObsCov]:
    """Measurement with absent components removed without changing shapes.

    Masked rows of z and h(x) become 0 and their rows/cols of R the identity, so they have zero
    innovation, zero cross-covariance, hence zero gain columns: exactly no effect on the state
    (NaN in a masked z is harmless).

    Parameters
    ----------
    z : (m,), measurement units
    h : callable
        h(x, *args) -> (m,), the measurement function.
    R : (m, m), measurement units squared
    mask : (m,) bool
        The rows present.

    Returns
    -------
    z : (m,)
    h : callable
    R : (m, m)
    """
    pair = mask[:, None] & mask[None, :]
    return (
        jnp.where(mask, z, 0.0),
        lambda x, *args: jnp.where(mask, h(x, *args), 0.0),
        jnp.where(pair, R, jnp.eye(mask.shape[0])),
    )


def gain(Pxz: CrossCov, L: ObsCov) -> CrossCov:
    """K = P_xz P_zz^-1 by two triangular solves.

    Parameters
    ----------
    Pxz : (n, m)
        State-measurement cross-covariance.
    L : (m, m)
        A lower factor, L L^T = P_zz (with L = cholesky(P_zz), K is NaN when P_zz is not positive
        definite).

    Returns
    -------
    (n, m)
        The gain K.
    """
    return cho_solve((L, True), Pxz.T).T


def symmetrize(P: Cov) -> Cov:
    """(P + P^T) / 2: a covariance made exactly symmetric after rounding.

    Parameters
    ----------
    P : (n, n)

    Returns
    -------
    (n, n)
    """
    return 0.5 * (P + P.T)
