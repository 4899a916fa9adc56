"""filterpy 2.0 reference backend: the oracle for the JAX filters, on the same f and h.

UnscentedKalmanFilter with MerweScaledSigmaPoints(n, alpha=1, beta=0, kappa=0) is the
paper's CKF (centre weight 0, equal weights 1/2n, points x +/- sqrt(n) S_i, redrawn
after predict); with other alpha, beta, kappa it is our UKF; ExtendedKalmanFilter with
jax.jacfwd Jacobians is our EKF (at zero error: ekf_linear). filterpy's CubatureKalmanFilter is not used: it does
not redraw the points after predict (docs/filters.md). Masked rows are dropped from z,
R and h; a step with no rows skips the update.
"""

from __future__ import annotations

import functools
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np
from filterpy.kalman import ExtendedKalmanFilter, MerweScaledSigmaPoints, UnscentedKalmanFilter

from navbench.config.filter_kinds import CUBATURE_POINTS, UkfParams

from .factory import Filter
from .shapes import Cov, MaskSeries, Mean, ObsCov, ObsSeries
from .state import Innovation, Track, gauss_init, no_innovation


class NonlinearEKF(ExtendedKalmanFilter):
    """filterpy's EKF predicting x = fx(x) (set fx, and F = df/dx, before predict)."""

    def predict_x(self, u=0):
        self.x = self.fx(self.x)


def _extended(at_zero, n, m, f, h, params, jac_f=None, jac_h=None):
    """filterpy's EKF and its predict(fa) / update(z, R, sel, ha) steps; at_zero: linearised at
    zero error (F, H and f(0), h(0) only: ekf_linear). The Jacobians default to
    jax.jit(jax.jacfwd(f)) and of h (f or h may be None if unused)."""
    kf = NonlinearEKF(n, m)
    Jf = jac_f or (f and jax.jit(jax.jacfwd(f)))
    Jh = jac_h or (h and jax.jit(jax.jacfwd(h)))

    def predict(fa):
        if at_zero:
            zero = np.zeros(n)
            kf.F = np.asarray(Jf(zero, *fa))
            kf.fx = lambda x: np.asarray(f(zero, *fa)) + kf.F @ x
        else:
            kf.F = np.asarray(Jf(kf.x, *fa))
            kf.fx = lambda x: np.asarray(f(x, *fa))
        kf.predict()

    def update(z, R, sel, ha):
        if at_zero:
            zero = np.zeros(n)
            H = np.asarray(Jh(zero, *ha))[sel]
            kf.update(z, lambda x: H, lambda x: np.asarray(h(zero, *ha))[sel] + H @ x, R=R)
        else:
            kf.update(z, lambda x: np.asarray(Jh(x, *ha))[sel], lambda x: np.asarray(h(x, *ha))[sel], R=R)

    return kf, predict, update


def _unscented(points, n, m, f, h, params, jac_f=None, jac_h=None):
    """filterpy's UKF with MerweScaledSigmaPoints of `points` (params: the UKF's own, UkfParams,
    where points is None) and its predict(fa) / update(z, R, sel, ha) steps."""
    p = points or params or UkfParams()
    kf = UnscentedKalmanFilter(
        n, m, 0.0, hx=None, fx=None, points=MerweScaledSigmaPoints(n, alpha=p.alpha, beta=p.beta, kappa=p.kappa)
    )

    def predict(fa):
        kf.predict(fx=lambda x, dt: np.asarray(f(x, *fa)))

    def update(z, R, sel, ha):
        kf.update(z, R, hx=lambda x: np.asarray(h(x, *ha))[sel])

    return kf, predict, update


REFERENCES = {  # filterpy's counterpart of each filter kind that has one
    "ekf": functools.partial(_extended, False),
    "ekf_linear": functools.partial(_extended, True),
    "ckf": functools.partial(_unscented, CUBATURE_POINTS),
    "srckf": functools.partial(_unscented, CUBATURE_POINTS),
    "ukf": functools.partial(_unscented, None),
}


def _reference(kind):
    """The REFERENCES builder of a kind; ValueError for a kind filterpy has no counterpart of."""
    if kind not in REFERENCES:
        raise ValueError(f"no filterpy reference for filter kind {kind!r}")
    return REFERENCES[kind]


def _backend(kind, n, m, f, h, params, jac_f=None, jac_h=None):
    """filterpy object and its predict(fa) / update(z, R, sel, ha) steps (REFERENCES)."""
    return _reference(kind)(n, m, f, h, params, jac_f, jac_h)


def _guarded(kf, op):
    """Run op(); if it raises or leaves x non-finite or P not positive definite,
    restore the previous x, P and return False."""
    last = kf.x.copy(), kf.P.copy()
    try:
        op()
        np.linalg.cholesky(kf.P)
        if np.all(np.isfinite(kf.x)):
            return True
    except (np.linalg.LinAlgError, ValueError):
        pass
    kf.x, kf.P = last
    return False


def run_filterpy(
    kind: str,
    x0: Mean,
    P0: Cov,
    f: Callable,
    h: Callable,
    Q: Cov,
    R: ObsCov,
    zs: ObsSeries,
    masks: MaskSeries,
    f_args: tuple = (),
    h_args: tuple = (),
    params=None,
) -> Track:
    """run_sequence with the filterpy backend.

    Parameters
    ----------
    kind, x0, P0, f, h, Q, R, zs, masks, f_args, h_args, params
        As sequence.run_sequence.

    Returns
    -------
    Track
        Of numpy arrays.
    """
    zs, masks, R = np.asarray(zs, float), np.asarray(masks, bool), np.asarray(R, float)
    n, (T, m) = len(x0), zs.shape
    kf, predict, update = _backend(kind, n, m, jax.jit(f), jax.jit(h), params)
    kf.x, kf.P, kf.Q = np.array(x0, float), np.array(P0, float), np.asarray(Q, float)
    xs, Ps, fail_step = np.empty((T, n)), np.empty((T, n, n)), -1
    for k in range(T):
        fa = tuple(np.asarray(a[k]) for a in f_args)
        ha = tuple(np.asarray(a[k]) for a in h_args)
        sel = masks[k]
        if fail_step < 0 and not _guarded(kf, lambda: predict(fa)):
            fail_step = 2 * k
        if fail_step < 0 and sel.any() and not _guarded(kf, lambda: update(zs[k, sel], R[np.ix_(sel, sel)], sel, ha)):
            fail_step = 2 * k + 1
        xs[k], Ps[k] = kf.x, kf.P
    return Track(xs, Ps, np.bool_(fail_step < 0), np.int32(fail_step))


@functools.lru_cache(maxsize=None)
def _compiled(fn, jacobian: bool):
    """jit of fn (or of its Jacobian), compiled once per function even when called from code
    that runs under jax.disable_jit (the eager pipeline backend)."""
    jitted = jax.jit(jax.jacfwd(fn) if jacobian else fn)

    def call(*args):
        with jax.disable_jit(False):
            return np.asarray(jitted(*args))

    return call


def reference_filter(kind: str, params=None) -> Filter:
    """The filterpy backend as a Filter(init, predict, update) with the JAX filters' contract.

    For `filter.backend: filterpy`: the pipeline runs its loop eagerly (jax.disable_jit) and each
    step calls filterpy with the same f and h, which stay compiled. f and h must be module-level
    functions taking their data as extra arguments, so they compile once.

    Parameters
    ----------
    kind : str
        A filter kind with a filterpy counterpart (REFERENCES).
    params : optional
        Its parameter record (UkfParams for the UKF).

    Returns
    -------
    Filter
        Named f"{kind}-filterpy".
    """
    _reference(kind)  # refused now, not at the first step

    def _result(state, kf, ok):
        if ok:
            return state._replace(x=jnp.asarray(kf.x), P=jnp.asarray(kf.P), step=state.step + 1)
        return state._replace(
            ok=np.bool_(False), fail_step=np.where(state.ok, state.step, state.fail_step), step=state.step + 1
        )

    def predict(state, f, Q, *args):
        if not bool(state.ok):
            return state._replace(step=state.step + 1)
        n = state.x.shape[0]
        kf, pred, _ = _backend(kind, n, 1, _compiled(f, False), None, params, jac_f=_compiled(f, True))
        kf.x, kf.P, kf.Q = np.array(state.x), np.array(state.P), np.asarray(Q)
        return _result(state, kf, _guarded(kf, lambda: pred(args)))

    def update(state, z, h, R, mask, *args):
        sel, m = np.asarray(mask, bool), int(np.sum(mask))
        n = state.x.shape[0]
        if not bool(state.ok) or m == 0:
            return state._replace(step=state.step + 1), no_innovation(n, len(sel))
        kf, _, upd = _backend(kind, n, m, None, _compiled(h, False), params, jac_h=_compiled(h, True))
        kf.x, kf.P = np.array(state.x), np.array(state.P)
        if isinstance(
            kf, UnscentedKalmanFilter
        ):  # points from the current P (filterpy draws them at the end of predict)
            kf.sigmas_f = kf.points_fn.sigma_points(kf.x, kf.P)
        z, R = np.asarray(z, float), np.asarray(R, float)
        ok = _guarded(kf, lambda: upd(z[sel], R[np.ix_(sel, sel)], sel, args))
        y, S, Pxz = np.zeros(len(sel)), np.eye(len(sel)), np.zeros((n, len(sel)))
        if ok:
            y[sel], S[np.ix_(sel, sel)], Pxz[:, sel] = kf.y, kf.S, kf.K @ kf.S  # K = Pxz S^-1
        return _result(state, kf, ok), Innovation(jnp.asarray(y), jnp.asarray(S), jnp.asarray(Pxz), sel & ok)

    return Filter(f"{kind}-filterpy", gauss_init, predict, update)
