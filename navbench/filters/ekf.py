"""Extended Kalman filter; Jacobians by jax.jacfwd of the same f and h as the other filters."""

import jax
import jax.numpy as jnp

from .kalman import gain, masked, symmetrize
from .state import Innovation, advance


def predict(state, f, Q, *args):
    """x = f(x), P = F P F^T + Q with F = df/dx at the prior mean."""
    F = jax.jacfwd(f)(state.x, *args)
    return propagate(state, f(state.x, *args), F, Q)


def propagate(state, x, F, Q):
    """The state with mean x and covariance F P F^T + Q."""
    P = symmetrize(F @ state.P @ F.T + Q)
    return advance(state, state._replace(x=x, P=P))


def update(state, z, h, R, mask, *args):
    """K = P H^T (H P H^T + R)^-1, Joseph form P = (I - K H) P (I - K H)^T + K R K^T,
    with H = dh/dx at the prior mean. Returns (state, Innovation)."""
    z, h, R = masked(z, h, R, mask)
    return correct(state, z, h(state.x, *args), jax.jacfwd(h)(state.x, *args), R, mask)


def correct(state, z, z_pred, H, R, mask):
    """The Kalman update of the (masked) z predicted as z_pred with sensitivity H, Joseph form."""
    Pxz = state.P @ H.T
    innov = Innovation(z - z_pred, H @ Pxz + R, Pxz, mask)
    K = gain(Pxz, jnp.linalg.cholesky(innov.cov))
    A = jnp.eye(state.x.shape[0]) - K @ H
    P = symmetrize(A @ state.P @ A.T + K @ R @ K.T)
    return advance(state, state._replace(x=state.x + K @ innov.y, P=P), innov, jnp.any(mask))
