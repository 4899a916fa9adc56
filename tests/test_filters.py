"""Filter library: exact on a linear model, equal to filterpy on a nonlinear one, consistent."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.stats import chi2

from navbench.filters import KINDS, UkfParams, failure_message, make_filter, nis, run_sequence

UKF_PARAMS = [None, UkfParams(alpha=0.5, beta=2.0, kappa=1.0)]  # None: the UKF's defaults
CASES = [("ekf", None), ("ckf", None), ("srckf", None)] + [("ukf", p) for p in UKF_PARAMS]
IDS = ["ekf", "ckf", "srckf", "ukf-default", "ukf-0.5"]
TINY_ALPHA = UkfParams(alpha=1e-3, beta=2.0, kappa=0.0)


# ---- linear-Gaussian: constant velocity, position measured -------------------------------
DT = 0.1
F_CV = np.array([[1, 0, DT, 0], [0, 1, 0, DT], [0, 0, 1, 0], [0, 0, 0, 1.0]])
H_CV = np.eye(2, 4)
Q_CV = np.diag([1e-3, 1e-3, 1e-2, 1e-2])
R_CV = np.array([[0.5, 0.1], [0.1, 0.3]])


def linear_data(T=100):
    rng = np.random.default_rng(0)
    zs = np.cumsum(rng.normal(size=(T, 2)), axis=0) * 0.2
    masks = rng.random((T, 2)) > 0.3
    masks[10:15] = False
    return zs, masks


def exact_kalman(x, P, zs, masks):
    """Textbook Kalman filter on the rows present at each step."""
    xs, Ps = [], []
    for z, s in zip(zs, masks):
        x, P = F_CV @ x, F_CV @ P @ F_CV.T + Q_CV
        if s.any():
            H, R = H_CV[s], R_CV[np.ix_(s, s)]
            K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
            x, P = x + K @ (z[s] - H @ x), (np.eye(4) - K @ H) @ P
        xs.append(x)
        Ps.append(P)
    return np.array(xs), np.array(Ps)


@pytest.mark.parametrize("kind,params", CASES, ids=IDS)
def test_linear_model_equals_exact_kalman_filter(kind, params):
    zs, masks = linear_data()
    x0, P0 = np.array([0.0, 0.0, 1.0, -1.0]), np.diag([1.0, 1.0, 4.0, 4.0])
    xs, Ps = exact_kalman(x0, P0, zs, masks)
    track = run_sequence(kind, x0, P0, lambda x: F_CV @ x, lambda x: H_CV @ x, Q_CV, R_CV, zs, masks, params=params)
    assert np.abs(track.x - xs).max() < 1e-9
    assert np.abs(track.P - Ps).max() < 1e-9


def test_linear_model_tiny_alpha_ukf():
    zs, masks = linear_data()
    x0, P0 = np.array([0.0, 0.0, 1.0, -1.0]), np.diag([1.0, 1.0, 4.0, 4.0])
    xs, Ps = exact_kalman(x0, P0, zs, masks)
    track = run_sequence(
        "ukf", x0, P0, lambda x: F_CV @ x, lambda x: H_CV @ x, Q_CV, R_CV, zs, masks, params=TINY_ALPHA
    )
    assert np.abs(track.x - xs).max() < 1e-6
    assert np.abs(track.P - Ps).max() < 1e-6


# ---- nonlinear: turning target (x, y, vx, vy, omega), range/bearing from a moving sensor ---
N_STATE = 5
Q_CT = np.diag([1e-4, 1e-4, 1e-3, 1e-3, 1e-5])
R_RB = np.diag([0.05**2, 0.01**2])
X0_CT = np.array([30.0, 5.0, 1.0, 2.0, 0.1])
P0_CT = np.diag([1.0, 1.0, 0.1, 0.1, 0.01])


def turn(x, dt):
    """One RK4 step of p' = v, v' = omega x v, omega' = 0."""

    def rate(s):
        return jnp.array([s[2], s[3], -s[4] * s[3], s[4] * s[2], 0.0])

    k1 = rate(x)
    k2 = rate(x + 0.5 * dt * k1)
    k3 = rate(x + 0.5 * dt * k2)
    k4 = rate(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def range_bearing(x, sensor):
    d = x[:2] - sensor
    return jnp.array([jnp.hypot(d[0], d[1]), jnp.arctan2(d[1], d[0])])


def simulate(key, T, runs):
    """Truth and measurements of `runs` independent runs (jax.vmap over runs)."""
    t = np.arange(T)
    dts = 0.1 + 0.02 * np.sin(t)  # irregular steps
    sensors = np.stack([-20.0 + 0.05 * t, -10.0 + 0.1 * np.cos(0.05 * t)], axis=1)
    kx, kw, kv = jax.random.split(key, 3)
    x0 = X0_CT + jax.random.normal(kx, (runs, N_STATE)) @ np.sqrt(P0_CT)
    w = jax.random.normal(kw, (runs, T, N_STATE)) @ np.sqrt(Q_CT)
    v = jax.random.normal(kv, (runs, T, 2)) @ np.sqrt(R_RB)

    def run(x0, w, v):
        def step(x, inputs):
            dt, s, wk, vk = inputs
            x = turn(x, dt) + wk
            return x, (x, range_bearing(x, s) + vk)

        return jax.lax.scan(step, x0, (dts, sensors, w, v))[1]

    truth, zs = jax.vmap(run)(x0, w, v)
    return dts, sensors, np.asarray(truth), np.asarray(zs)


def nonlinear_case(T=250):
    dts, sensors, _, zs = simulate(jax.random.key(1), T, 1)
    masks = np.random.default_rng(2).random((T, 2)) > 0.2
    masks[50:60] = False
    return dict(
        x0=X0_CT,
        P0=P0_CT,
        f=turn,
        h=range_bearing,
        Q=Q_CT,
        R=R_RB,
        zs=zs[0],
        masks=masks,
        f_args=(dts,),
        h_args=(sensors,),
    )


@pytest.fixture(scope="module")
def nonlinear():
    return nonlinear_case()


@pytest.mark.parametrize("kind,params", [c for c in CASES if c[0] != "srckf"], ids=[i for i in IDS if i != "srckf"])
def test_nonlinear_model_equals_filterpy(nonlinear, kind, params):
    ours = run_sequence(kind, **nonlinear, params=params)
    ref = run_sequence(kind, **nonlinear, backend="filterpy", params=params)
    assert bool(ours.ok) and bool(ref.ok)
    assert np.abs(ours.x - ref.x).max() < 1e-9
    assert np.abs(ours.P - ref.P).max() < 1e-9


def test_tiny_alpha_ukf_equals_filterpy_to_its_conditioning(nonlinear):
    """alpha = 1e-3 gives weights ~ -1/alpha^2: rounding grows 1e6-fold in both codes."""
    ours = run_sequence("ukf", **nonlinear, params=TINY_ALPHA)
    ref = run_sequence("ukf", **nonlinear, backend="filterpy", params=TINY_ALPHA)
    assert np.abs(ours.x - ref.x).max() < 1e-6
    assert np.abs(ours.P - ref.P).max() < 1e-6


def test_square_root_ckf_equals_ckf(nonlinear):
    ckf = run_sequence("ckf", **nonlinear)
    sr = run_sequence("srckf", **nonlinear)
    assert np.abs(sr.x - ckf.x).max() < 1e-8
    assert np.abs(sr.P - ckf.P).max() < 1e-8


# ---- consistency ------------------------------------------------------------------------
def test_average_nees_lies_in_95_percent_chi_square_band():
    runs, T = 200, 150
    dts, sensors, truth, zs = simulate(jax.random.key(7), T, runs)
    masks = np.ones((T, 2), bool)

    def one(z):
        return run_sequence(
            "ckf", X0_CT, P0_CT, turn, range_bearing, Q_CT, R_RB, z, masks, f_args=(dts,), h_args=(sensors,)
        )

    track = jax.jit(jax.vmap(one))(zs)
    e = truth - track.x
    nees = np.einsum("rti,rti->rt", e, np.linalg.solve(track.P, e[..., None])[..., 0])
    mean = nees.mean(axis=0)  # over runs, per step
    lo, hi = chi2.ppf([0.025, 0.975], runs * N_STATE) / runs
    assert np.all(track.ok)
    assert lo < mean.mean() < hi
    assert np.mean((mean > lo) & (mean < hi)) > 0.9


# ---- masking ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def prior():
    x = jnp.array([10.0, 3.0, 1.0, -0.5, 0.05])
    A = np.random.default_rng(3).normal(size=(5, 5))
    return x, jnp.asarray(0.1 * A @ A.T + 0.1 * np.eye(5))


def three_outputs(x, sensor):
    return jnp.concatenate([range_bearing(x, sensor), x[2:3] * x[3:4]])


@pytest.mark.parametrize("kind,params", CASES, ids=IDS)
def test_all_false_mask_leaves_state_unchanged(prior, kind, params):
    flt = make_filter(kind, params)
    state = flt.init(*prior)
    z = jnp.array([jnp.nan, 1.0, 2.0])
    new, innov = flt.update(state, z, three_outputs, jnp.eye(3), jnp.zeros(3, bool), jnp.zeros(2))
    assert np.array_equal(new.x, state.x) and np.array_equal(new.P, state.P)
    assert bool(new.ok) and int(new.step) == 1 and float(nis(innov)) == 0.0


@pytest.mark.parametrize("kind,params", CASES, ids=IDS)
def test_partial_mask_equals_update_with_present_rows(prior, kind, params):
    flt = make_filter(kind, params)
    state = flt.init(*prior)
    sensor = jnp.array([-5.0, 2.0])
    z = jnp.array([16.0, jnp.nan, -0.4])
    R = jnp.array([[0.2, 0.0, 0.05], [0.0, 0.1, 0.0], [0.05, 0.0, 0.3]])
    mask = jnp.array([True, False, True])
    full, innov = flt.update(state, z, three_outputs, R, mask, sensor)
    rows = np.array([0, 2])
    part, innov_p = flt.update(
        state, z[rows], lambda x, s: three_outputs(x, s)[rows], R[np.ix_(rows, rows)], jnp.ones(2, bool), sensor
    )
    assert np.abs(full.x - part.x).max() < 1e-12
    assert np.abs(full.P - part.P).max() < 1e-12
    assert abs(nis(innov) - nis(innov_p)) < 1e-10 and int(innov.mask.sum()) == 2


# ---- failures ---------------------------------------------------------------------------
def assert_frozen(state, good, step):
    assert not bool(state.ok) and int(state.fail_step) == step
    assert np.allclose(state.x, good.x, rtol=0, atol=1e-12)
    assert np.allclose(state.P, good.P, rtol=0, atol=1e-12)
    assert np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.P))
    assert failure_message(state) == (f"covariance not positive definite (or state not finite) at step {step}")


@pytest.mark.parametrize("kind", KINDS)
def test_indefinite_innovation_covariance_is_reported_and_frozen(prior, kind):
    flt = make_filter(kind)
    sensor, z, R, mask = jnp.zeros(2), jnp.array([10.0, 0.3, -0.5]), 0.1 * jnp.eye(3), jnp.ones(3, bool)
    step = jax.jit(lambda s, R: flt.update(flt.predict(s, turn, Q_CT, 0.1), z, three_outputs, R, mask, sensor)[0])
    good = step(flt.init(*prior), R)
    assert bool(good.ok) and failure_message(good) == "ok"
    bad = step(good, -100.0 * R)  # P_zz indefinite
    predicted = flt.predict(good, turn, Q_CT, 0.1)
    assert_frozen(bad, predicted, 3)
    later = step(bad, R)  # stays frozen
    assert_frozen(later, predicted, 3)
    assert np.array_equal(later.x, bad.x) and np.array_equal(later.P, bad.P)
    assert int(later.step) == 6


@pytest.mark.parametrize("backend", ["jax", "filterpy"])
@pytest.mark.parametrize("kind", KINDS)
def test_indefinite_process_noise_is_reported(nonlinear, kind, backend):
    Q = -np.diag([5.0, 0.0, 0.0, 0.0, 0.0])
    track = run_sequence(kind, **{**nonlinear, "Q": Q}, backend=backend)
    assert not bool(track.ok) and int(track.fail_step) == 0
    assert np.all(np.isfinite(track.x)) and np.all(np.isfinite(track.P))
    assert np.allclose(track.P, P0_CT)


def test_unknown_kind_and_stray_parameters_are_refused():
    with pytest.raises(ValueError, match="unknown filter kind"):
        make_filter("pf")
    with pytest.raises(TypeError, match="takes no parameters"):
        make_filter("ckf", UkfParams())
    with pytest.raises(TypeError, match="takes a UkfParams"):
        make_filter("ukf", {"alpha": 1.0})
