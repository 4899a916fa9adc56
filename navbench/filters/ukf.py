"""Unscented Kalman filter with scaled sigma points (Van der Merwe 2004).

lambda = alpha^2 (n + kappa) - n; points x, x +/- sqrt(n + lambda) S_i; weights
Wm_0 = lambda / (n + lambda), Wc_0 = Wm_0 + 1 - alpha^2 + beta, Wm_i = Wc_i = 1 / (2 (n + lambda)),
as filterpy's MerweScaledSigmaPoints. alpha = 1, beta = 0, kappa = 0 is the CKF.
"""

from __future__ import annotations

from functools import partial
from typing import Callable

import jax.numpy as jnp

from navbench.config.filter_kinds import UkfParams

from . import sigma


def rule(n: int, p: UkfParams) -> sigma.Rule:
    """The scaled sigma-point rule of n states.

    Parameters
    ----------
    n : int
    p : UkfParams
        alpha, beta, kappa.

    Returns
    -------
    Rule
        Scale sqrt(n + lambda), mean and covariance weights (2n + 1,).
    """
    lam = p.alpha**2 * (n + p.kappa) - n
    c = n + lam
    w = jnp.full(2 * n + 1, 0.5 / c)
    return sigma.Rule(jnp.sqrt(c), w.at[0].set(lam / c), w.at[0].set(lam / c + 1 - p.alpha**2 + p.beta))


def make(p: UkfParams = UkfParams()) -> tuple[Callable, Callable]:
    """(predict, update) of the UKF with these sigma-point parameters.

    Parameters
    ----------
    p : UkfParams

    Returns
    -------
    predict, update : callable
        sigma.predict and sigma.update of this rule.
    """
    r = partial(rule, p=p)
    return partial(sigma.predict, r), partial(sigma.update, r)
