"""Cubature Kalman filter exactly as the paper's section 2.4 (eqs. 14-15).

2n cubature points xi_i = sqrt(n) [1]_i (the columns of sqrt(n) [I, -I]), so the
points are x +/- sqrt(n) S_i, with equal weights 1/(2n), drawn from P = S S^T
(Cholesky) before the time update and redrawn from the predicted covariance
before the measurement update.
"""

from __future__ import annotations

from functools import partial

import jax.numpy as jnp

from . import sigma


def rule(n: int) -> sigma.Rule:
    """Third-degree spherical-radial cubature rule (paper eq. 15).

    Parameters
    ----------
    n : int
        The number of states.

    Returns
    -------
    Rule
        Points x +/- sqrt(n) S_i, equal weights 1/(2n) (2n,).
    """
    w = jnp.full(2 * n, 0.5 / n)
    return sigma.Rule(jnp.sqrt(n), w, w)


predict = partial(sigma.predict, rule)
update = partial(sigma.update, rule)
