"""Filter state, its health check, and the innovation of a measurement update.

A state is a NamedTuple pytree, so it jit-compiles and vmaps over a batch of runs.
Every predict/update goes through `advance`: a result with a non-finite mean or a
covariance that is not positive definite is refused, the state stays frozen at its
last good value, `ok` becomes False and `fail_step` records the operation's index.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .kalman import symmetrize
from .shapes import Count, Cov, CovSeries, CrossCov, Flag, Mask, Mean, MeanSeries, Obs, ObsCov, Scalar


class GaussState(NamedTuple):
    """Mean `x` (n,), covariance `P` (n, n), health flag and operation counter."""

    x: Mean
    P: Cov
    ok: jax.Array = np.bool_(True)
    fail_step: jax.Array = np.int32(-1)
    step: jax.Array = np.int32(0)

    def healthy(self):
        """True when x is finite and P has a finite Cholesky factor (P > 0)."""
        return jnp.all(jnp.isfinite(self.x)) & jnp.all(jnp.isfinite(jnp.linalg.cholesky(self.P)))


class SqrtGaussState(NamedTuple):
    """Mean `x` and a square root `S` of the covariance, P = S S^T (sigma-point filters)."""

    x: Mean
    S: Cov
    ok: jax.Array = np.bool_(True)
    fail_step: jax.Array = np.int32(-1)
    step: jax.Array = np.int32(0)

    @property
    def P(self):
        return symmetrize(self.S @ self.S.T)

    def healthy(self):
        """True when x and S are finite and S is non-singular (P > 0)."""
        return jnp.all(jnp.isfinite(self.x)) & jnp.all(jnp.isfinite(self.S)) & jnp.all(jnp.diagonal(self.S) != 0)


AnyState = GaussState | SqrtGaussState  # what every filter operation takes and returns


def gauss_init(x: Mean, P: Cov) -> GaussState:
    """The covariance filters' (EKF) initial state.

    Parameters
    ----------
    x : (n,), state units
    P : (n, n), state units squared

    Returns
    -------
    GaussState
    """
    return GaussState(jnp.asarray(x, float), jnp.asarray(P, float))


def sqrt_init(x: Mean, P: Cov) -> SqrtGaussState:
    """The sigma-point filters' initial state, S = cholesky(P).

    Parameters
    ----------
    x : (n,), state units
    P : (n, n), state units squared
        Positive definite.

    Returns
    -------
    SqrtGaussState
    """
    return SqrtGaussState(jnp.asarray(x, float), jnp.linalg.cholesky(jnp.asarray(P, float)))


class Innovation(NamedTuple):
    """Innovation `y` = z - z_pred (m,), its covariance `cov` (S in the literature, (m, m); not
    SqrtGaussState.S, a Cholesky factor) and the state-measurement cross-covariance `Pxz` (n, m) of
    the update (its gain is K = Pxz cov^-1); masked rows are y = 0, cov = I, Pxz = 0."""

    y: Obs
    cov: ObsCov
    Pxz: CrossCov
    mask: Mask


def no_innovation(n: int, m: int) -> Innovation:
    """The innovation of an update that applied nothing.

    Parameters
    ----------
    n, m : int
        The numbers of states and of measurement rows.

    Returns
    -------
    Innovation
        y = 0 (m,), cov = I (m, m), Pxz = 0 (n, m), every row masked.
    """
    return Innovation(jnp.zeros(m), jnp.eye(m), jnp.zeros((n, m)), jnp.zeros(m, bool))


def nis(innov: Innovation) -> Scalar:
    """Normalised innovation squared y^T S^-1 y.

    Parameters
    ----------
    innov : Innovation

    Returns
    -------
    () float
        The NIS, of `innov.mask.sum()` degrees of freedom.
    """
    return innov.y @ jnp.linalg.solve(innov.cov, innov.y)


def advance(old: AnyState, new: AnyState, innov: Innovation | None = None, apply: Flag | bool = True):
    """Accept `new` if healthy (and `apply`), else keep `old`; count the operation.

    Parameters
    ----------
    old, new : GaussState or SqrtGaussState
        The state before and after the operation.
    innov : Innovation, optional
        The update's innovation.
    apply : () bool
        False for an update with no measurement row (not applied, not a failure).

    Returns
    -------
    GaussState or SqrtGaussState
        The next state, and with `innov` also the innovation, emptied (all rows masked) when the
        update was not applied.
    """
    good, apply = new.healthy(), jnp.asarray(apply, bool)
    take = old.ok & good & apply
    state = jax.tree.map(lambda a, b: jnp.where(take, b, a), old, new)
    state = state._replace(
        ok=old.ok & (good | ~apply),
        fail_step=jnp.where(old.ok & ~good & apply, old.step, old.fail_step),
        step=old.step + 1,
    )
    if innov is None:
        return state
    m = innov.y.shape[0]
    return state, Innovation(
        jnp.where(take, innov.y, 0.0),
        jnp.where(take, innov.cov, jnp.eye(m)),
        jnp.where(take, innov.Pxz, 0.0),
        innov.mask & take,
    )


class Track(NamedTuple):
    """The result of a filter run over a sequence (sequence.run_sequence, the filterpy
    reference run_filterpy): posterior means (T, n) and covariances (T, n, n) after each
    step; final health."""

    x: MeanSeries
    P: CovSeries
    ok: Flag
    fail_step: Count


def failure_message(state: AnyState) -> str:
    """'ok', or the reason and operation index of the failure.

    Parameters
    ----------
    state : GaussState or SqrtGaussState
        One unbatched state.

    Returns
    -------
    str
    """
    if bool(state.ok):
        return "ok"
    return f"covariance not positive definite (or state not finite) at step {int(state.fail_step)}"
