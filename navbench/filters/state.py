"""Filter state, its health check, and the innovation of a measurement update.

A state is a NamedTuple pytree, so it jit-compiles and vmaps over a batch of runs.
Every predict/update goes through `advance`: a result with a non-finite mean or a
covariance that is not positive definite is refused, the state stays frozen at its
last good value, `ok` becomes False and `fail_step` records the operation's index.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .kalman import symmetrize


class GaussState(NamedTuple):
    """Mean `x` (n,), covariance `P` (n, n), health flag and operation counter."""

    x: jax.Array
    P: jax.Array
    ok: jax.Array = np.bool_(True)
    fail_step: jax.Array = np.int32(-1)
    step: jax.Array = np.int32(0)

    def healthy(self):
        """True when x is finite and P has a finite Cholesky factor (P > 0)."""
        return jnp.all(jnp.isfinite(self.x)) & jnp.all(jnp.isfinite(jnp.linalg.cholesky(self.P)))


class SqrtGaussState(NamedTuple):
    """Mean `x` and a square root `S` of the covariance, P = S S^T (sigma-point filters)."""

    x: jax.Array
    S: jax.Array
    ok: jax.Array = np.bool_(True)
    fail_step: jax.Array = np.int32(-1)
    step: jax.Array = np.int32(0)

    @property
    def P(self):
        return symmetrize(self.S @ self.S.T)

    def healthy(self):
        """True when x and S are finite and S is non-singular (P > 0)."""
        return jnp.all(jnp.isfinite(self.x)) & jnp.all(jnp.isfinite(self.S)) & jnp.all(jnp.diagonal(self.S) != 0)


def gauss_init(x, P):
    """The covariance filters' (EKF) initial GaussState of mean x (n,) and covariance P (n, n)."""
    return GaussState(jnp.asarray(x, float), jnp.asarray(P, float))


def sqrt_init(x, P):
    """State with S = cholesky(P); P must be positive definite."""
    return SqrtGaussState(jnp.asarray(x, float), jnp.linalg.cholesky(jnp.asarray(P, float)))


class Innovation(NamedTuple):
    """Innovation `y` = z - z_pred (m,), its covariance `cov` (S in the literature, (m, m); not
    SqrtGaussState.S, a Cholesky factor) and the state-measurement cross-covariance `Pxz` (n, m) of
    the update (its gain is K = Pxz cov^-1); masked rows are y = 0, cov = I, Pxz = 0."""

    y: jax.Array
    cov: jax.Array
    Pxz: jax.Array
    mask: jax.Array


def no_innovation(n, m):
    """The innovation of an update that applied nothing (n states, m measurement rows)."""
    return Innovation(jnp.zeros(m), jnp.eye(m), jnp.zeros((n, m)), jnp.zeros(m, bool))


def nis(innov):
    """Normalised innovation squared y^T S^-1 y; its dof is `innov.mask.sum()`."""
    return innov.y @ jnp.linalg.solve(innov.cov, innov.y)


def advance(old, new, innov=None, apply=True):
    """Accept `new` if healthy (and `apply`), else keep `old`; count the operation.

    Returns the next state, and with `innov` also the innovation, emptied
    (all rows masked) when the update was not applied.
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

    x: jax.Array
    P: jax.Array
    ok: jax.Array
    fail_step: jax.Array


def failure_message(state):
    """'ok', or the reason and operation index of the failure (one unbatched state)."""
    if bool(state.ok):
        return "ok"
    return f"covariance not positive definite (or state not finite) at step {int(state.fail_step)}"
