"""filterpy 2.0 reference backend: the oracle for the JAX filters, on the same f and h.

UnscentedKalmanFilter with MerweScaledSigmaPoints(n, alpha=1, beta=0, kappa=0) is the
paper's CKF (centre weight 0, equal weights 1/2n, points x +/- sqrt(n) S_i, redrawn
after predict); with other alpha, beta, kappa it is our UKF; ExtendedKalmanFilter with
jax.jacfwd Jacobians is our EKF. filterpy's CubatureKalmanFilter is not used: it does
not redraw the points after predict (docs/filters.md). Masked rows are dropped from z,
R and h; a step with no rows skips the update.
"""
import jax
import numpy as np
from filterpy.kalman import ExtendedKalmanFilter, MerweScaledSigmaPoints, UnscentedKalmanFilter

from .sequence import Track

UKF_DEFAULTS = dict(alpha=1.0, beta=2.0, kappa=0.0)


class NonlinearEKF(ExtendedKalmanFilter):
    """filterpy's EKF predicting x = fx(x) (set fx, and F = df/dx, before predict)."""

    def predict_x(self, u=0):
        self.x = self.fx(self.x)


def _backend(kind, n, m, f, h, params):
    """filterpy object and its predict(fa) / update(z, R, sel, ha) steps."""
    if kind == "ekf":
        kf = NonlinearEKF(n, m)
        Jf, Jh = jax.jit(jax.jacfwd(f)), jax.jit(jax.jacfwd(h))

        def predict(fa):
            kf.F = np.asarray(Jf(kf.x, *fa))
            kf.fx = lambda x: np.asarray(f(x, *fa))
            kf.predict()

        def update(z, R, sel, ha):
            kf.update(z, lambda x: np.asarray(Jh(x, *ha))[sel],
                      lambda x: np.asarray(h(x, *ha))[sel], R=R)
        return kf, predict, update
    if kind in ("ckf", "srckf"):
        params = dict(alpha=1.0, beta=0.0, kappa=0.0)
    elif kind == "ukf":
        params = {**UKF_DEFAULTS, **params}
    else:
        raise ValueError(f"no filterpy reference for filter kind {kind!r}")
    kf = UnscentedKalmanFilter(n, m, 0.0, hx=None, fx=None,
                               points=MerweScaledSigmaPoints(n, **params))

    def predict(fa):
        kf.predict(fx=lambda x, dt: np.asarray(f(x, *fa)))

    def update(z, R, sel, ha):
        kf.update(z, R, hx=lambda x: np.asarray(h(x, *ha))[sel])
    return kf, predict, update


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


def run_filterpy(kind, x0, P0, f, h, Q, R, zs, masks, f_args=(), h_args=(), **params):
    """Same contract as run_sequence(backend="jax"); returns a Track of numpy arrays."""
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
        if fail_step < 0 and sel.any() and not _guarded(
                kf, lambda: update(zs[k, sel], R[np.ix_(sel, sel)], sel, ha)):
            fail_step = 2 * k + 1
        xs[k], Ps[k] = kf.x, kf.P
    return Track(xs, Ps, np.bool_(fail_step < 0), np.int32(fail_step))
