"""The traditional EKF (issue 12, item 5): `filter.kind: ekf_linear`, linearised at zero error.

It equals `ekf` (relinearised at the estimate) to first order in the estimate's size, equals it
in closed loop (where the fed-back states are zero at every linearisation), and differs
measurably in open loop at the paper's initial errors with 30 deg azimuth, where the estimate
is large.
"""

import jax.numpy as jnp
import numpy as np
import pytest

from helpers import table2_run
from navbench.filters import make_filter
from navbench.filters.sequence import run_sequence
from navbench.fusion.runner import run_experiment
from navbench.models import error_state as es
from navbench.models.measurements import dvl_predicted
from navbench.physics import attitude
from navbench.scoring import metrics

NOM = es.Nominal(
    jnp.float64(0.799),
    jnp.float64(2.211),
    jnp.float64(0.0),
    jnp.array([6.0, 9.0, 0.0]),
    attitude.euler_to_dcm(0.05, -0.03, 0.6),
    jnp.array([0.2, 0.1, 9.78]),
)
PARAMS = es.Params(1800.0, 300.0, 900.0)
# a typical size of each error state: position, velocity, attitude, IMU, clock, DVL
SCALE = np.array([2e-6, 2e-6, 0.5, 0.5, 0.01, 0.01, 0.1, 1e-3, 1e-3, 5e-8, 5e-8, 5e-8, 30.0, 0.01, 0.05, 3e-4, 1e-4])


def _step(kind, x0):
    """One time update (eq. 16 over 0.5 s) and one DVL update (eq. 18) from mean x0: the
    predicted mean, covariance and the posterior mean, in units of each state's typical size."""
    flt = make_filter(kind)
    s = flt.init(x0, jnp.diag(jnp.asarray(SCALE) ** 2))
    q = es.process_noise(s.x, NOM, es.NoiseDensities(jnp.full(3, 1e-8), jnp.full(3, 1e-14), 1e-7, 1e-5, 1e-9), 0.5)
    s = flt.predict(s, es.transition, q, NOM, NOM, PARAMS, 0.5)
    direction = jnp.array([np.sin(0.62), np.cos(0.62)])
    z = jnp.array([6.1, 8.9])
    post, _ = flt.update(s, z, dvl_predicted, 1e-4 * jnp.eye(2), jnp.ones(2, bool), NOM, direction, z)
    return np.asarray(s.x) / SCALE, np.asarray(s.P) / np.outer(SCALE, SCALE), np.asarray(post.x) / SCALE


def test_ekf_linear_equals_ekf_to_first_order():
    """From a prior mean eps u (u in units of each state's typical size): the predicted means
    differ at second order (f(x) - F(0) x: halving eps quarters it), the covariances and the
    posterior at first order (F and H at x against at 0: halving eps halves it); at eps = 0
    the two filters are the same to rounding."""
    u = np.random.default_rng(12).normal(size=es.N) * SCALE
    d_mean, d_rest = [], []
    for eps in (0.04, 0.02, 0.01):
        (xa, Pa, ya), (xb, Pb, yb) = _step("ekf", eps * u), _step("ekf_linear", eps * u)
        d_mean.append(np.max(np.abs(xa - xb)))
        d_rest.append(max(np.max(np.abs(Pa - Pb)), np.max(np.abs(ya - yb))))
    assert d_rest[2] < 1e-3 and d_mean[2] < 1e-5, (d_mean, d_rest)
    assert all(3.0 < a / b < 5.0 for a, b in zip(d_mean, d_mean[1:])), d_mean
    assert all(1.7 < a / b < 2.3 for a, b in zip(d_rest, d_rest[1:])), d_rest
    for a, b in zip(_step("ekf", 0 * u), _step("ekf_linear", 0 * u)):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_ekf_linear_matches_its_filterpy_reference():
    """The JAX ekf_linear against filterpy's EKF given F, H and f(0), h(0): a nonlinear model
    with zero as its nominal (x' = x + dt sin(x) A x), measured by h = x0 + x1^2 / 2."""
    A = jnp.array([[0.0, 1.0], [-0.5, -0.1]])
    f = lambda x, dt: x + dt * (A @ x + 0.1 * jnp.sin(x) ** 2)  # noqa: E731
    h = lambda x: jnp.array([x[0] + 0.5 * x[1] ** 2])  # noqa: E731
    zs = np.random.default_rng(3).normal(size=(40, 1)) * 0.3
    args = dict(
        x0=np.array([0.4, -0.2]),
        P0=np.diag([0.2, 0.1]),
        f=f,
        h=h,
        Q=1e-3 * np.eye(2),
        R=0.05 * np.eye(1),
        zs=zs,
        masks=np.ones((40, 1), bool),
        f_args=(np.full(40, 0.1),),
    )
    a = run_sequence("ekf_linear", **args)
    b = run_sequence("ekf_linear", **args, backend="filterpy")
    c = run_sequence("ekf", **args)
    np.testing.assert_allclose(np.asarray(a.x), b.x, atol=1e-10)
    np.testing.assert_allclose(np.asarray(a.P), b.P, atol=1e-10)
    assert np.max(np.abs(np.asarray(a.x) - np.asarray(c.x))) > 1e-3  # not the relinearised EKF


def _max_error(**sets):
    exp = table2_run(600.0, metrics__eval_start_s=60.0, **sets)
    r = run_experiment(exp, 0)
    assert r.failure == ""
    return metrics.table_metrics(r.t_s, r.lat, r.lon, r.truth_lat, r.truth_lon, 60.0)["max_position_error_m"]


@pytest.mark.slow
def test_closed_loop_equal_open_loop_differs_at_30_deg():
    """600 s of SINS/BD/DVL, the paper's initial errors with 30 deg azimuth error, maximal
    position error from 60 s. Closed loop: ekf_linear = ekf to 2 cm (the fed-back states are
    zero at every linearisation; the DVL's drift, not fed back, enters the DVL model through
    second-order cross terms with the heading error, in the heading term and along the predicted
    velocity: measured 4.0 mm; 10.5 mm with the sample's own velocity in the heading term at rest, 3.1 mm before dVd lay
    along the predicted velocity). Open loop (the SINS free, the estimate holding
    the whole error, 55 km of position among it): ekf_linear is measurably worse (measured: 574 m
    against 6 m; docs/filters.md)."""
    closed = [_max_error(filter__kind=k, initial_errors__phi_z_deg=30.0) for k in ("ekf", "ekf_linear")]
    assert abs(closed[0] - closed[1]) < 2e-2, closed
    open_ = [
        _max_error(filter__kind=k, filter__feedback="open", initial_errors__phi_z_deg=30.0)
        for k in ("ekf", "ekf_linear")
    ]
    assert open_[0] < 20.0 and open_[1] > 10 * open_[0], open_
