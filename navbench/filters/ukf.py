"""Unscented Kalman filter with scaled sigma points (Van der Merwe 2004).

lambda = alpha^2 (n + kappa) - n; points x, x +/- sqrt(n + lambda) S_i; weights
Wm_0 = lambda / (n + lambda), Wc_0 = Wm_0 + 1 - alpha^2 + beta, Wm_i = Wc_i = 1 / (2 (n + lambda)),
as filterpy's MerweScaledSigmaPoints. alpha = 1, beta = 0, kappa = 0 is the CKF.
"""
from functools import partial

import jax.numpy as jnp

from . import sigma


def rule(n, alpha=1.0, beta=2.0, kappa=0.0):
    lam = alpha**2 * (n + kappa) - n
    c = n + lam
    w = jnp.full(2 * n + 1, 0.5 / c)
    return sigma.Rule(jnp.sqrt(c), w.at[0].set(lam / c), w.at[0].set(lam / c + 1 - alpha**2 + beta))


def make(alpha=1.0, beta=2.0, kappa=0.0):
    """(predict, update) of the UKF with these sigma-point parameters."""
    r = partial(rule, alpha=alpha, beta=beta, kappa=kappa)
    return partial(sigma.predict, r), partial(sigma.update, r)
