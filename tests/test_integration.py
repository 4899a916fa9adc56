"""Integrated navigation (issue 5): the error model against the real SINS error, the GCD rule
and its cases, the fused result against the subsystems, and bad configs."""

import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.stats import chi2

from helpers import PAPER_BASE, TABLE2
from navbench import config
from navbench.filters import combine, make_filter
from navbench.fusion.runner import initial_carry, run_experiment, setup
from navbench.models import error_state as es
from navbench.physics import attitude, sins
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file
from navbench.scoring import metrics
from navbench.sensors.imu import ideal_increments
from navbench.sensors.registry import aiding


def test_exact_information_sum_is_the_centralized_update():
    """Rule paper_exact on a linear model: P_f^-1 = P_1^-1 + P_2^-1 - P_0^-1 (evaluated from update
    2's innovation, without inverses) equals the information form by explicit inverses and the
    two measurements applied in turn to the prior (exact for linear h), for every filter kind."""
    rng = np.random.default_rng(7)
    n = 6
    a = rng.normal(size=(n, n))
    x0, P0 = rng.normal(size=n), a @ a.T + 0.5 * np.eye(n)
    H1, H2 = rng.normal(size=(3, n)), rng.normal(size=(2, n))
    R1, R2 = np.diag([0.3, 0.5, 0.2]), np.array([[0.4, 0.1], [0.1, 0.3]])
    z1, z2 = rng.normal(size=3), rng.normal(size=2)
    h1, h2 = (lambda x: jnp.asarray(H1) @ x), (lambda x: jnp.asarray(H2) @ x)
    inv = np.linalg.inv
    for kind in ("ekf", "ckf", "srckf", "ukf"):
        flt = make_filter(kind)
        prior = flt.init(x0, P0)
        u1, _ = flt.update(prior, z1, h1, R1, jnp.ones(3, bool))
        u2, innov2 = flt.update(prior, z2, h2, R2, jnp.ones(2, bool))
        x_f, P_f = (np.asarray(v) for v in combine.information_sum_exact(u1.x, u1.P, prior.x, prior.P, innov2))
        info = inv(np.asarray(u1.P)) + inv(np.asarray(u2.P)) - inv(P0)
        vec = inv(np.asarray(u1.P)) @ np.asarray(u1.x) + inv(np.asarray(u2.P)) @ np.asarray(u2.x) - inv(P0) @ x0
        np.testing.assert_allclose(P_f, inv(info), rtol=0, atol=1e-12)
        np.testing.assert_allclose(x_f, inv(info) @ vec, rtol=0, atol=1e-12)
        seq, _ = flt.update(u1, z2, h2, R2, jnp.ones(2, bool))
        np.testing.assert_allclose(x_f, seq.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(P_f, seq.P, rtol=0, atol=1e-12)


def _true_errors(states, truth):
    c_nb = np.swapaxes(np.asarray(attitude.euler_to_dcm(*truth.euler.T)), -1, -2)
    phi = np.asarray(es.error_angles(np.asarray(attitude.quat_to_dcm(states.q)) @ c_nb))
    dv = np.asarray(states.v)[:, :2] - truth.v_n[:, :2]
    return np.column_stack([np.asarray(states.lat) - truth.lat, np.asarray(states.lon) - truth.lon, dv, phi])


@pytest.mark.slow
def test_nonlinear_error_model_tracks_the_real_sins_error():
    """Error-free IMU, SINS started 0.5 deg off in position, 0.8 m/s in velocity and 5 deg in
    azimuth over the first 600 s of the paper track (mooring, then Table 1's first
    acceleration): eq. (16) integrated from that initial error along the SINS solution follows
    the actual SINS-minus-truth error; the model linearised at zero does measurably worse."""
    exp = config.load(
        PAPER_BASE,
        ["duration_s=600", "metrics.eval_start_s=0", "initial_errors.phi_x_deg=0", "initial_errors.phi_y_deg=0"],
    )
    motion = Motion(exp.trajectory)
    t, dtheta, dv = ideal_increments(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)
    nav0 = initial_carry(exp, motion, setup(exp, aiding(exp))).nav
    states = sins.propagate(nav0, dtheta, dv, 1.0 / exp.imu.rate_hz, exp.earth.g0_mps2)
    m = 5  # IMU samples per 0.05 s step
    q_prev = np.vstack([np.asarray(nav0.q)[None], np.asarray(states.q)[:-1]])
    f_inc = np.einsum("kij,kj->ki", np.asarray(attitude.quat_to_dcm(q_prev)), dv)
    f_n = f_inc.reshape(-1, m, 3).sum(axis=1) / 0.05
    idx = np.arange(m - 1, len(t), m)
    pick = lambda a, i: jnp.asarray(np.asarray(a)[i])  # noqa: E731
    ends = es.Nominal(
        pick(states.lat, idx),
        pick(states.lon, idx),
        pick(states.h, idx),
        pick(states.v, idx),
        attitude.quat_to_dcm(pick(states.q, idx)),
        jnp.asarray(f_n),
    )
    starts = jax.tree.map(
        lambda a0, a: jnp.concatenate([jnp.asarray(a0)[None], a[:-1]]),
        es.Nominal(nav0.lat, nav0.lon, nav0.h, nav0.v, attitude.quat_to_dcm(nav0.q), jnp.asarray(f_n[0])),
        ends,
    )
    p = es.Params(1800.0, 300.0, 900.0)
    x0 = (
        jnp.zeros(es.N)
        .at[0]
        .set(np.deg2rad(0.5))
        .at[1]
        .set(np.deg2rad(0.5))
        .at[2]
        .set(0.8)
        .at[3]
        .set(0.8)
        .at[6]
        .set(np.deg2rad(5.0))
    )

    def nonlinear(x, noms):
        x = es.transition(x, noms[0], noms[1], p, 0.05)
        return x, x

    def linear(x, noms):
        f0 = jax.jacfwd(es.derivative)(jnp.zeros(es.N), noms[0], p)
        f1 = jax.jacfwd(es.derivative)(jnp.zeros(es.N), noms[1], p)
        k1 = f0 @ x
        x = x + 0.025 * (k1 + f1 @ (x + 0.05 * k1))
        return x, x

    _, model = jax.lax.scan(nonlinear, x0, (starts, ends))
    _, lin = jax.lax.scan(linear, x0, (starts, ends))
    true = _true_errors(jax.tree.map(lambda a: np.asarray(a)[idx], states), motion.truth(t[idx]))
    dv_true = np.abs(true[:, 2:4]).max()
    err_nl = np.abs(np.asarray(model)[:, 2:4] - true[:, 2:4]).max()
    err_lin = np.abs(np.asarray(lin)[:, 2:4] - true[:, 2:4]).max()
    err_az = np.abs(np.asarray(model)[:, 6] - true[:, 6]).max()
    print(
        f"velocity error up to {dv_true:.3f} m/s; model misses it by {err_nl:.2e} m/s (nonlinear), "
        f"{err_lin:.2e} m/s (linear)"
    )
    assert err_nl < 0.01 * dv_true  # the nonlinear model follows the real error to 1 %
    assert err_az < 1e-5  # azimuth error followed to 2 arcsec
    assert err_lin > 5 * err_nl  # linearising at zero is measurably worse


def test_every_sampling_case_is_reached_and_counted(base_raw):
    """BD every 0.3 s, DVL every 0.2 s: tick 0.05 s; over 60 s (first tick at 0.05 s) BD-only
    at 0.3 (mod 0.6) s, DVL-only at 0.2, 0.4 (mod 0.6) s, both every 0.6 s, none otherwise."""
    exp = config.load(
        PAPER_BASE, ["duration_s=60", "metrics.eval_start_s=0", "beidou.interval_s=0.3", "dvl.interval_s=0.2"]
    )
    r = run_experiment(exp)
    assert r.tick_s == 0.05
    assert r.cases == {"a_bd_only": 100, "b_dvl_only": 200, "c_both": 100, "d_none": 800}
    assert not r.failure


@pytest.fixture(scope="module")
def table2_short():
    """Table 2's rows over 1,800 s (scored from 900 s) for three Monte Carlo runs."""
    rows = batch_file.rows(TABLE2, ["duration_s=1800"])
    out = {}
    for exp in rows:
        motion = Motion(exp.trajectory)
        out[exp.row] = [run_experiment(exp, k, motion) for k in range(3)]
    return rows, out


@pytest.mark.slow
def test_fused_beats_each_subsystem(table2_short):
    rows, results = table2_short
    worst = {}
    for exp in rows:
        maxima = [
            metrics.table_metrics(r.t_s, r.lat, r.lon, r.truth_lat, r.truth_lon, 900.0)["max_position_error_m"]
            for r in results[exp.row]
        ]
        worst[exp.row] = float(np.mean(maxima))
        assert not any(r.failure for r in results[exp.row])
    print("mean maximal position error (m):", worst)
    assert worst["SINS/BD/DVL"] < worst["SINS/BD"]
    assert worst["SINS/BD/DVL"] < worst["SINS/DVL"]


@pytest.mark.slow
def test_fused_nees_is_consistent(table2_short):
    """The fused filter's 7-state navigation NEES, averaged over the runs, lies inside the
    two-sided 95 % chi-square band at most record times of the evaluation window."""
    _, results = table2_short
    runs = results["SINS/BD/DVL"]
    nees = np.mean([metrics.nees(r.records, r.truth_records) for r in runs], axis=0)
    window = runs[0].t_record_s >= 900.0
    n = len(runs)
    lo, hi = chi2.ppf(0.025, 7 * n) / n, chi2.ppf(0.975, 7 * n) / n
    inside = np.mean((nees[window] > lo) & (nees[window] < hi))
    print(f"mean NEES {nees[window].mean():.2f} (7 states), inside [{lo:.2f}, {hi:.2f}] at {inside:.0%} of records")
    assert lo < nees[window].mean() < hi
    assert inside > 0.7


@pytest.mark.parametrize(
    "override,key",
    [
        ("rows.0.sensors=[]", "sensors"),
        ("filter.kind=pf", "filter.kind"),
        ("rows.0.fusion.rule=federated", "fusion.rule"),
        ("dvl.interval_s=0.123457", "dvl.interval_s"),
    ],
)
def test_bad_navigation_configs_are_refused(override, key, tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "navbench",
            "run",
            str(TABLE2),
            "--out",
            str(tmp_path),
            "--set",
            override,
            "--set",
            "duration_s=60",
            "--set",
            "metrics.eval_start_s=0",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and key in proc.stderr and proc.stderr.count("\n") == 1


@pytest.mark.parametrize("kind", ["ckf", "ekf"])
def test_pipeline_matches_the_filterpy_reference(kind):
    """The whole SINS/BD/DVL loop with `filter.backend: filterpy` (filterpy's UKF(1, 0, 0) is
    the paper's CKF; its EKF with the same Jacobians) against the JAX filters, over 1 s (two
    BD epochs, ten DVL samples, every tick recorded). The SINS starts 110 m off rather than
    55 km: from a 55 km prior the first BD update's innovation covariance has a condition number
    near 1e9 and the implementations' different solves (filterpy inverts) differ by centimetres
    (measured: 3.7 cm for the EKF; for the CKF the second update then amplifies it to 1e-2 sigma)."""
    over = [
        "duration_s=1",
        "metrics.eval_start_s=0",
        "metrics.record_interval_s=0.05",
        f"filter.kind={kind}",
        "initial_errors.lat_deg=0.001",
        "initial_errors.lon_deg=0.001",
    ]
    ours = run_experiment(config.load(PAPER_BASE, over))
    ref = run_experiment(config.load(PAPER_BASE, over + ["filter.backend=filterpy"]))
    assert not ours.failure and not ref.failure
    # closed loop: the navigation and IMU-bias states are fed back into the SINS (compared via
    # the position); the clock and DVL states stay in X_f
    np.testing.assert_allclose(ours.lat, ref.lat, rtol=0, atol=1e-13)  # 0.6 mm
    np.testing.assert_allclose(ours.lon, ref.lon, rtol=0, atol=1e-13)
    sigma = np.sqrt(np.einsum("kii->ki", ours.records["P"]))
    x_err = np.max(np.abs(ours.records["x"] - ref.records["x"])[:, es.CLOCK.start :] / sigma[:, es.CLOCK.start :])
    p_err = np.max(np.abs(ours.records["P"] - ref.records["P"]) / (sigma[:, :, None] * sigma[:, None, :]))
    print(
        f"{kind}: position to {np.abs(ours.lat - ref.lat).max():.1e} rad, clock/DVL states to {x_err:.1e} sigma, "
        f"P to {p_err:.1e} (correlation units)"
    )
    assert x_err < 1e-7 and p_err < 1e-9
