"""One predict + update, 17 states and 8 measurements: our JAX filters against filterpy.

Ours run T steps inside one jitted lax.scan (single run, and vmapped over 32 runs);
filterpy runs its Python loop on numpy versions of the same f and h. Medians of
per-run-step wall time in microseconds; the first call (compile) is reported apart.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from bench.timing import first_call_time, median_time
from navbench.filters import make_filter
from navbench.filters.reference import NonlinearEKF

N, M, DT = 17, 8, 0.01
STEPS, BATCH, STEPS_FILTERPY = 2000, 32, 200
_rng = np.random.default_rng(0)
A = -0.1 * np.eye(N) + 0.1 * _rng.normal(size=(N, N)) / np.sqrt(N)
C = _rng.normal(size=(M, N)) / np.sqrt(N)
Q, R = 1e-6 * np.eye(N), 1e-2 * np.eye(M)


def model(xp):
    """Smooth nonlinear f, h in the array module xp (jax.numpy or numpy)."""

    def f(x):
        return x + DT * (A @ x + 0.01 * xp.sin(x))

    def h(x):
        y = C @ x
        return y + 0.1 * xp.sin(y)

    return f, h


def _ours(kind, batch):
    """Seconds per run-step of `kind` over STEPS steps, single run or vmapped; first call."""
    flt, (f, h) = make_filter(kind), model(jnp)
    zs = jnp.asarray(_rng.normal(size=(batch or 1, STEPS, M)))
    masks = jnp.ones((STEPS, M), bool)

    def run(z):
        def step(state, inputs):
            state = flt.predict(state, f, Q)
            return flt.update(state, *inputs[:1], h, R, inputs[1])[0], None

        return jax.lax.scan(step, flt.init(jnp.ones(N), jnp.eye(N)), (z, masks))[0].x

    fn = jax.jit(jax.vmap(run)) if batch else jax.jit(lambda z: run(z[0]))
    call = lambda: fn(zs).block_until_ready()  # noqa: E731
    first = first_call_time(call)
    return median_time(call) / (STEPS * (batch or 1)), first


def _filterpy(kind):
    """Seconds per step of filterpy's UKF(1, 0, 0) or EKF on numpy f, h."""
    f, h = model(np)
    if kind == "ukf":
        kf = UnscentedKalmanFilter(
            N, M, DT, hx=h, fx=lambda x, dt: f(x), points=MerweScaledSigmaPoints(N, 1.0, 0.0, 0.0)
        )

        def step(z):
            kf.predict()
            kf.update(z)
    else:
        kf = NonlinearEKF(N, M)
        kf.fx = f

        def step(z):
            kf.F = np.eye(N) + DT * (A + 0.01 * np.diag(np.cos(kf.x)))
            kf.predict()
            kf.update(z, lambda x: (1 + 0.1 * np.cos(C @ x))[:, None] * C, h)

    kf.Q, kf.R = Q, R
    zs = _rng.normal(size=(STEPS_FILTERPY, M))

    def loop():
        kf.x, kf.P = np.ones(N), np.eye(N)
        for z in zs:
            step(z)

    return median_time(loop) / STEPS_FILTERPY


def run() -> list[dict]:
    ukf_ref = _filterpy("ukf")
    rows = [
        {"filter": "filterpy UKF(1,0,0)", "runs": 1, "us_per_run_step": ukf_ref * 1e6},
        {"filter": "filterpy EKF", "runs": 1, "us_per_run_step": _filterpy("ekf") * 1e6},
    ]
    for kind in ("ckf", "srckf", "ekf"):
        for batch in (None, BATCH):
            t, first = _ours(kind, batch)
            rows.append(
                {"filter": f"ours {kind}", "runs": batch or 1, "us_per_run_step": t * 1e6, "first_call_s": first}
            )
    for row in rows:
        row["speedup_vs_filterpy_ukf"] = ukf_ref / (row["us_per_run_step"] * 1e-6)
    return rows


if __name__ == "__main__":
    from bench.__main__ import print_table  # pins one core, as `make bench` does

    print_table(f"Filters: one predict + update, {N} states, {M} measurements", run())
