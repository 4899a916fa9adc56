"""Kalman-update algebra shared by all filters: masking, gain, symmetry."""

import jax.numpy as jnp
from jax.scipy.linalg import cho_solve


def masked(z, h, R, mask):
    """Measurement with absent components removed without changing shapes.

    Masked rows of z and h(x) become 0 and their rows/cols of R the identity, so
    they have zero innovation, zero cross-covariance, hence zero gain columns:
    exactly no effect on the state (NaN in a masked z is harmless).
    """
    pair = mask[:, None] & mask[None, :]
    return (
        jnp.where(mask, z, 0.0),
        lambda x, *args: jnp.where(mask, h(x, *args), 0.0),
        jnp.where(pair, R, jnp.eye(mask.shape[0])),
    )


def gain(Pxz, L):
    """K = P_xz P_zz^-1 by two triangular solves, L a lower factor with L L^T = P_zz.

    With L = cholesky(P_zz), K is NaN when P_zz is not positive definite.
    """
    return cho_solve((L, True), Pxz.T).T


def symmetrize(P):
    """(P + P^T) / 2: a covariance made exactly symmetric after rounding."""
    return 0.5 * (P + P.T)
