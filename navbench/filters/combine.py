"""Filter states combined (section 3.2 (c)) and a state given by its moments: the information
sums of the fusion rules (navbench.config.fusion_rules), for any filter kind's state."""

from __future__ import annotations

from typing import Sequence

import jax.numpy as jnp
from jax.scipy.linalg import cho_solve

from navbench.filters.kalman import gain, symmetrize
from navbench.filters.shapes import Cov, Mean
from navbench.filters.state import AnyState, Innovation, SqrtGaussState, advance


def with_moments(state: AnyState, x: Mean, P: Cov) -> AnyState:
    """A filter state of the same kind holding mean x and covariance P.

    Refused (the state frozen and marked failed, as for any filter operation) if P is not
    positive definite.

    Parameters
    ----------
    state : GaussState or SqrtGaussState
    x : (n,), state units
    P : (n, n), state units squared

    Returns
    -------
    GaussState or SqrtGaussState
    """
    if isinstance(state, SqrtGaussState):
        return advance(state, state._replace(x=x, S=jnp.linalg.cholesky(P)))
    return advance(state, state._replace(x=x, P=P))


def information_sum(x1: Mean, P1: Cov, x2: Mean, P2: Cov) -> tuple[Mean, Cov]:
    """The information sum of two estimates (section 3.2 (c)).

    P_f^-1 = P_1^-1 + P_2^-1, X_f = P_f (P_1^-1 X_1 + P_2^-1 X_2), evaluated as
    X_f = X_1 + P_1 (P_1 + P_2)^-1 (X_2 - X_1), P_f = P_1 - P_1 (P_1 + P_2)^-1 P_1 (one Cholesky
    factorisation, no explicit inverse of the ill-scaled covariances).

    Parameters
    ----------
    x1, x2 : (n,), state units
    P1, P2 : (n, n), state units squared

    Returns
    -------
    x : (n,)
    P : (n, n)
    """
    c = jnp.linalg.cholesky(P1 + P2)
    gain_t = cho_solve((c, True), P1)  # (P1 + P2)^-1 P1  (= (P1 (P1 + P2)^-1)^T)
    return x1 + gain_t.T @ (x2 - x1), symmetrize(P1 - P1 @ gain_t)


def information_sum_exact(x1: Mean, P1: Cov, x0: Mean, P0: Cov, innov2: Innovation) -> tuple[Mean, Cov]:
    """Two updates of one common prior by independent sensors combined (rule paper_exact).

    P_f^-1 = P_1^-1 + P_2^-1 - P_0^-1, X_f = P_f (P_1^-1 X_1 + P_2^-1 X_2 - P_0^-1 X_0): the
    minimum-variance combination, the prior counted once. Update 2 is given by its innovation:
    X_2 = X_0 + Pxz S^-1 y, P_2 = P_0 - Pxz S^-1 Pxz^T, so (Woodbury) P_2^-1 - P_0^-1 = H^T R'^-1 H
    with H = Pxz^T P_0^-1 and R' = S - H Pxz, and P_2^-1 X_2 - P_0^-1 X_0 = H^T R'^-1 (y + H X_0).
    X_f, P_f are therefore update 1 followed by that linear measurement, of innovation
    y - H (X_1 - X_0): no inverse of the ill-scaled covariances (1e-13 to 1e3), and m x m algebra
    for update 2's m rows.

    Parameters
    ----------
    x1, x0 : (n,), state units
        Update 1's mean and the prior's.
    P1, P0 : (n, n), state units squared
    innov2 : Innovation
        Update 2's, of m rows.

    Returns
    -------
    x : (n,)
    P : (n, n)
    """
    y, S, Pxz = innov2.y, innov2.cov, innov2.Pxz
    H = cho_solve((jnp.linalg.cholesky(P0), True), Pxz).T
    PHt = P1 @ H.T
    S_f = H @ PHt + symmetrize(S - H @ Pxz)
    K = gain(PHt, jnp.linalg.cholesky(S_f))
    return x1 + K @ (y - H @ (x1 - x0)), symmetrize(P1 - K @ S_f @ K.T)


def fuse_all(states: Sequence[AnyState]) -> tuple[Mean, Cov]:
    """The information sum of every state's (x, P), in turn (rules federated and centralized).

    Parameters
    ----------
    states : sequence of GaussState or SqrtGaussState

    Returns
    -------
    x : (n,)
    P : (n, n)
    """
    x, P = states[0].x, states[0].P
    for s in states[1:]:
        x, P = information_sum(x, P, s.x, s.P)
    return x, P
