"""The "traditional EKF" of the paper's Table 3: the error model linearised once, at zero error.

X_k = f(0) + F X_{k-1} and z_pred = h(0) + H X with F = df/dx and H = dh/dx at X = 0: the
first-order forms of eq. (16) (eqs. 2, 5, 7 linearised) and of eqs. (17), (18), whatever the
estimate, where `ekf` relinearises f and h at the current estimate. The matrices are the
exact derivatives at zero error (jax.jacfwd), not retyped by hand. Same covariance algebra as
`ekf` (Joseph form).
"""

import jax
import jax.numpy as jnp

from . import ekf
from .kalman import masked


def predict(state, f, Q, *args):
    """x = f(0) + F x, P = F P F^T + Q with F = df/dx at 0."""
    zero = jnp.zeros_like(state.x)
    F = jax.jacfwd(f)(zero, *args)
    return ekf.propagate(state, f(zero, *args) + F @ state.x, F, Q)


def update(state, z, h, R, mask, *args):
    """The Kalman update of z predicted by h(0) + H x, H = dh/dx at 0. Returns (state, Innovation)."""
    z, h, R = masked(z, h, R, mask)
    zero = jnp.zeros_like(state.x)
    H = jax.jacfwd(h)(zero, *args)
    return ekf.correct(state, z, h(zero, *args) + H @ state.x, H, R, mask)
