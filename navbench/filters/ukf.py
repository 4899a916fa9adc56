"""Unscented Kalman filter with scaled sigma points (Van der Merwe 2004).

lambda = alpha^2 (n + kappa) - n; points x, x +/- sqrt(n + lambda) S_i; weights
Wm_0 = lambda / (n + lambda), Wc_0 = Wm_0 + 1 - alpha^2 + beta, Wm_i = Wc_i = 1 / (2 (n + lambda)),
as filterpy's MerweScaledSigmaPoints. alpha = 1, beta = 0, kappa = 0 is the CKF.
"""

from functools import partial

import jax.numpy as jnp

from navbench.config.filter_kinds import UkfParams

from . import sigma


def rule(n, p: UkfParams):
    """The sigma-point rule (scale sqrt(n + lambda), mean and covariance weights) of n states."""
    lam = p.alpha**2 * (n + p.kappa) - n
    c = n + lam
    w = jnp.full(2 * n + 1, 0.5 / c)
    return sigma.Rule(jnp.sqrt(c), w.at[0].set(lam / c), w.at[0].set(lam / c + 1 - p.alpha**2 + p.beta))


def make(p: UkfParams = UkfParams()):
    """(predict, update) of the UKF with these sigma-point parameters."""
    r = partial(rule, p=p)
    return partial(sigma.predict, r), partial(sigma.update, r)
