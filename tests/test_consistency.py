"""Filter consistency and divergence: the NEES band (chi-square, for the effective number of
independent samples of a correlated series) holds a consistent linear filter and rejects a
mistuned one; the DVL's R is the simulated along/across-track noise; runs whose error or NEES
passes the configured bounds are flagged diverged with the time and the reason."""

import numpy as np
import pytest

from helpers import PAPER_BASE
from navbench import config
from navbench.fusion.runner import run_experiment
from navbench.models import error_state as es
from navbench.physics import attitude, earth
from navbench.physics.trajectory import Motion
from navbench.scoring import metrics, series
from navbench.sensors import dvl, simulation


def _linear_run(r_filter: float, n: int = 4000, seed: int = 0):
    """A constant-velocity target (position, velocity) with white acceleration, position
    measured with variance 1: the Kalman filter with the true Q and R = r_filter. Returns the
    NEES of the 2 states at every step."""
    rng = np.random.default_rng(seed)
    dt, q = 1.0, 0.01
    F = np.array([[1.0, dt], [0.0, 1.0]])
    Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    H = np.array([[1.0, 0.0]])
    chol_q = np.linalg.cholesky(Q)
    x, xh, P = np.zeros(2), np.zeros(2), np.eye(2)
    x = rng.standard_normal(2)  # the truth starts from N(0, P0)
    out = np.empty(n)
    for k in range(n):
        x = F @ x + chol_q @ rng.standard_normal(2)
        z = H @ x + rng.standard_normal(1)
        xh, P = F @ xh, F @ P @ F.T + Q
        S = H @ P @ H.T + r_filter
        K = P @ H.T / S
        xh, P = xh + K @ (z - H @ xh), (np.eye(2) - K @ H) @ P
        e = xh - x
        out[k] = e @ np.linalg.solve(P, e)
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_consistent_linear_filter_stays_in_its_band(seed):
    nees = _linear_run(1.0, seed=seed)[100:]
    lo, hi = metrics.chi2_band(2, metrics.effective_samples(nees))
    assert lo < 2.0 < hi
    assert lo <= nees.mean() <= hi, (nees.mean(), lo, hi)


@pytest.mark.parametrize("r_filter", [0.04, 25.0])
def test_a_mistuned_r_leaves_the_band(r_filter):
    nees = _linear_run(r_filter)[100:]
    lo, hi = metrics.chi2_band(2, metrics.effective_samples(nees))
    assert not lo <= nees.mean() <= hi, (r_filter, nees.mean(), lo, hi)


def test_effective_samples_of_white_and_correlated_series():
    rng = np.random.default_rng(3)
    white = rng.standard_normal(20_000)
    assert 0.9 * 20_000 < metrics.effective_samples(white) <= 20_000
    # AR(1), phi = 0.9: N (1 - phi) / (1 + phi) = N / 19
    ar = np.empty(20_000)
    ar[0] = 0.0
    for k in range(1, len(ar)):
        ar[k] = 0.9 * ar[k - 1] + white[k]
    assert 0.7 < metrics.effective_samples(ar) / (20_000 / 19.0) < 1.3


def _dvl_z(speed, angle, reference=None, recent=None):
    """A DVL sample as DvlAiding.samples makes it: speed, drift angle, the earlier samples' reference
    angle and mean velocity (right, forward); by default those of a steady reading (its own)."""
    right, forward = (speed * np.sin(angle), speed * np.cos(angle)) if recent is None else recent
    return np.array([speed, angle, angle if reference is None else reference, right, forward])


def test_dvl_r_is_the_simulated_along_and_across_track_noise():
    exp = config.load(PAPER_BASE, ["dvl.speed_noise_mps=0.02", "dvl.drift_angle_noise_deg=0.5"])
    sensor = dvl.DvlAiding()
    p = sensor.params(exp)
    heading = np.deg2rad(30.0)
    c_bn = np.array([[np.cos(heading), np.sin(heading), 0.0], [-np.sin(heading), np.cos(heading), 0.0], [0, 0, 1.0]])
    nom = es.Nominal(0.8, 2.2, 0.0, np.zeros(3), c_bn, np.zeros(3))
    for speed, angle in ((5.0, np.deg2rad(3.0)), (0.0, 0.0)):
        meas = sensor.measurement(p, nom, 0.0, _dvl_z(speed, angle))
        k = np.arctan2(c_bn[0, 1], c_bn[1, 1]) + angle
        along, across = np.array([np.sin(k), np.cos(k)]), np.array([np.cos(k), -np.sin(k)])
        r = np.asarray(meas.R)
        assert along @ r @ along == pytest.approx(0.02**2, rel=1e-12)
        expected = max(
            exp.dvl.across_track_noise_mps**2 + (speed * np.deg2rad(0.5)) ** 2, exp.dvl.across_track_sigma_floor_mps**2
        )
        assert across @ r @ across == pytest.approx(expected, rel=1e-12)
        assert along @ r @ across == pytest.approx(0.0, abs=1e-15)


def test_the_dvl_heading_term_at_rest():
    """A moored ship (DVL reads 0) whose SINS has a 2 m/s velocity error: linearised at the SINS
    velocity (dvl.heading_linearisation: estimate) the predicted DVL velocity moves with the
    heading error, as if the zero reading said something about heading; at the measured velocity
    (measurement) it does not, nor when the DVL reads its own velocity drift. Under way the two
    agree to first order in the errors. The measurement form's heading column at rest is the
    velocity it turns, turned by 90 deg: that of the earlier samples, not the sample's own, whose
    speed noise it took for heading (test_a_moored_filter_learns_nothing_the_mooring_cannot_tell)."""
    import jax

    heading = np.deg2rad(30.0)
    c_bn = np.array([[np.cos(heading), np.sin(heading), 0.0], [-np.sin(heading), np.cos(heading), 0.0], [0, 0, 1.0]])
    p = dvl.DvlAiding().params(config.load(PAPER_BASE))
    for v_sins, z, lo, hi in (
        (np.array([2.0, 0.0, 0.0]), _dvl_z(0.0, 0.0), 1.9, 2.1),
        (np.array([6.0, 9.0, 0.0]), _dvl_z(np.hypot(6.01, 9.0), np.arctan2(6.01, 9.0) - heading), 0.0, 0.0),
    ):
        nom = es.Nominal(0.8, 2.2, 0.0, v_sins, c_bn, np.zeros(3))
        jac = {}
        for measured in (False, True):
            m = dvl.DvlAiding(measured).measurement(p, nom, 0.0, z)
            jac[measured] = np.asarray(jax.jacfwd(lambda x: m.h(x, nom, *m.args))(np.zeros(17)))[:, es.ATT.stop - 1]
        if lo:  # at rest: |dh/dphi_z| is the SINS speed with the estimate, 0 with the measurement
            assert lo < np.linalg.norm(jac[False]) < hi and np.linalg.norm(jac[True]) < 1e-12
        else:  # under way the measured velocity is the SINS's up to its errors: the Jacobians agree to them
            np.testing.assert_allclose(jac[True], jac[False], atol=0.02)  # the 0.01 m/s velocity error
    # moored, the DVL reads its own velocity drift (0.1 m/s along the body, estimated): the heading
    # does not turn the drift, so no heading information either (it did before the drift was removed),
    # nor from the sample's own speed noise (0.11 m/s read, its earlier samples' mean 0.1 m/s)
    nom = es.Nominal(0.8, 2.2, 0.0, np.zeros(3), c_bn, np.zeros(3))
    x0 = np.zeros(17)
    x0[es.DVL_VELOCITY] = 0.1
    for reading in (0.1, 0.11):
        m = dvl.DvlAiding(True).measurement(p, nom, 0.0, _dvl_z(reading, 0.0, recent=(0.0, 0.1)))
        assert np.linalg.norm(np.asarray(jax.jacfwd(lambda x: m.h(x, nom, *m.args))(x0))[:, es.ATT.stop - 1]) < 1e-12
    # the column is the earlier samples' mean less the drift, turned: 0.01 m/s along the body, across it
    m = dvl.DvlAiding(True).measurement(p, nom, 0.0, _dvl_z(0.1, 0.0, recent=(0.0, 0.11)))
    column = np.asarray(jax.jacfwd(lambda x: m.h(x, nom, *m.args))(x0))[:, es.ATT.stop - 1]
    forward = c_bn[:2, 1]
    assert np.linalg.norm(column) == pytest.approx(0.01, rel=1e-3) and abs(column @ forward) < 1e-12


@pytest.mark.parametrize("measured_heading", [False, True])
def test_the_dvl_velocity_drift_does_not_move_with_the_sample_s_own_noise(measured_heading):
    """The class of a measurement-dependent model (a pseudo-linear one): no column of the DVL
    model's Jacobian may move with the sample's own measured speed or drift angle where that
    noise also sits in the residual, or the gain correlates with the noise and biases the
    estimate (it did: dVd lay along the measured direction, which biased dVd under way and made
    the velocity error 6 sigma as the ship got under way; the measured-heading form turned the
    measured velocity under way, and at rest its speed noise became a heading column across the
    track). Readings 0.01 m/s and 0.6 deg apart give the same Jacobian under way (dVd along the
    predicted velocity) and at rest, where dVd lies along the earlier samples' reference direction
    (z[2]) and the measured-heading form turns their mean velocity (z[3:5])."""
    import jax

    heading = np.deg2rad(30.0)
    c_bn = np.array([[np.cos(heading), np.sin(heading), 0.0], [-np.sin(heading), np.cos(heading), 0.0], [0, 0, 1.0]])
    p = dvl.DvlAiding().params(config.load(PAPER_BASE))
    sensor = dvl.DvlAiding(measured_heading)
    x0 = np.zeros(17)
    x0[es.DVL_VELOCITY], x0[es.DVL_ANGLE], x0[es.DVL_SCALE] = 0.05, 2e-4, 1e-4
    reference = np.arctan2(6.0, 9.0) - heading
    for v_sins in (np.array([6.0, 9.0, 0.0]), np.zeros(3)):
        nom = es.Nominal(0.8, 2.2, 0.0, v_sins, c_bn, np.zeros(3))
        jacobians = []
        for speed_noise, angle_noise in ((-0.01, -0.005), (0.01, 0.005)):
            speed = np.hypot(6.0, 9.0) if v_sins.any() else 0.1  # moored, the DVL reads its own drift
            steady = (speed * np.sin(reference), speed * np.cos(reference))  # the earlier samples' mean
            m = sensor.measurement(p, nom, 0.0, _dvl_z(speed + speed_noise, reference + angle_noise, reference, steady))
            jacobians.append(np.asarray(jax.jacfwd(lambda x: m.h(x, nom, *m.args))(x0)))
        if v_sins.any():
            np.testing.assert_allclose(jacobians[0], jacobians[1], atol=1e-12)
            column = jacobians[0][:, es.DVL_VELOCITY]
            turned = np.array([6.0, 9.0]) / np.hypot(6.0, 9.0)  # the SINS velocity, turned by dDelta = 2e-4 rad
            assert abs(np.arccos(column @ turned / np.linalg.norm(column)) - 2e-4) < 1e-9
            assert np.linalg.norm(column) == pytest.approx(1.0 + 1e-4, rel=1e-9)  # (1 + dC)
        else:  # at rest: dVd along the reference direction (to dDelta = 2e-4 rad), whatever the sample reads
            np.testing.assert_allclose(jacobians[0], jacobians[1], atol=1e-12)
            column = jacobians[0][:, es.DVL_VELOCITY]
            k = heading + reference
            assert np.arccos(column @ [np.sin(k), np.cos(k)] / np.linalg.norm(column)) < 3e-4


def test_the_reference_direction_is_the_earlier_samples_mean_axis():
    """reference_angle_rad: the |speed|-weighted axial mean of the samples in [t - window, t), not
    the sample's own, towards the bow (astern when the ship goes astern); 0 (the body's axis) with
    no earlier sample in the window.
    The class of a reading's two forms: a signed speed, or a speed >= 0 with the angle turned by
    180 deg (how an imported velocity reads), give the same reference; and stamps rounded to the
    nanosecond leave the window's samples as they were."""
    t = np.arange(6) * 0.5
    speed = np.array([1.0, 1.0, 1.0, 2.0, 1.0, 1.0])
    angle = np.deg2rad([10.0, 20.0, 30.0, 40.0, 90.0, -90.0])
    ref = np.rad2deg(dvl.reference_angle_rad(t, speed, angle, 1.0))
    assert ref[0] == 0.0 and ref[1] == pytest.approx(10.0) and ref[2] == pytest.approx(15.0)
    assert ref[3] == pytest.approx(25.0)  # the two before t = 1.5 s, weights 1 and 1
    assert 30.0 < ref[4] < 40.0  # weights 1 (30 deg) and 2 (40 deg)
    doubled = np.deg2rad([80.0, 180.0])  # 40 deg (weight 2) and 90 deg: the axial mean
    assert ref[5] == pytest.approx(
        0.5
        * np.rad2deg(
            np.arctan2(2 * np.sin(doubled[0]) + np.sin(doubled[1]), 2 * np.cos(doubled[0]) + np.cos(doubled[1]))
        )
    )
    rng = np.random.default_rng(3)
    t = np.arange(400) * 0.1
    speed, angle = rng.normal(0.0, 0.05, 400), rng.normal(0.0, 0.05, 400)  # a moored DVL: its drift, noise
    ref = dvl.reference_angle_rad(t, speed, angle, 1.0)
    negative = speed < 0
    unsigned = dvl.reference_angle_rad(t, np.abs(speed), np.where(negative, angle + np.pi, angle), 1.0)
    np.testing.assert_allclose(unsigned, ref, atol=1e-12)
    assert np.all(np.abs(ref) <= np.pi / 2)
    stamped = np.round(t * 1e9 + rng.uniform(-0.49, 0.49, 400)) / 1e9
    np.testing.assert_allclose(dvl.reference_angle_rad(stamped, speed, angle, 1.0), ref, atol=1e-12)
    # going astern at 0.8 m/s (20 deg off the stern), in both forms: the axis points astern
    astern = np.deg2rad(160.0)
    for s, a in ((0.8, astern), (-0.8, astern - np.pi)):
        ref = dvl.reference_angle_rad(t, np.full(400, s) + speed / 10, np.full(400, a) + angle / 10, 1.0)
        np.testing.assert_allclose(np.rad2deg(ref[20:]), 160.0, atol=1.0)


def test_sins_dvl_with_the_across_track_noise_r_assumes_keeps_its_velocity_drift_estimate():
    """The simulated across-track white noise is what R assumes (3 mm/s), and under way the filter
    stays consistent with it: with dVd along the measured direction the estimate of dVd ran 0.3-0.4
    m/s (7-9 sigma) off by 900 s and SINS/DVL reached 1.4 km in an hour (docs/model.md)."""
    exp = config.load(
        PAPER_BASE,
        [
            "duration_s=900",
            "metrics.eval_start_s=620",
            "sensors=[dvl]",
            "alignment.kind=coarse",
            "initial_errors.lat_deg=0",
            "initial_errors.lon_deg=0",
        ],
    )
    assert exp.dvl.across_track_noise_mps == exp.dvl.across_track_sigma_floor_mps == 0.003
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)
    r = run_experiment(exp, 0, motion, s)
    ser = series.series(exp, r, s)
    late = ser["t_s"] >= 620.0  # under way, at cruise speed
    err = ser["est_dvl_velocity_drift_mps"][late] - ser["true_dvl_velocity_drift_mps"][late]
    assert np.max(np.abs(err) / ser["sigma_dvl_velocity_drift_mps"][late]) < 3.0
    nis = series.mean_nis(exp, r, 620.0)["mean_nis_dvl"]
    assert 1.8 < nis < 2.2, nis


# ---------------------------------------------------------------- divergence


def test_divergence_by_error_or_sustained_nees_with_time_and_reason():
    t = np.arange(0.0, 200.0, 1.0)
    err, nees = np.ones_like(t), np.full_like(t, 7.0)
    assert metrics.divergence(t, err, nees, 50.0, 1e4, 1e3, 30.0) == (None, "")
    big = err.copy()
    big[120:] = 2e4
    big[10] = 1e6  # before the scoring window: not counted
    when, reason = metrics.divergence(t, big, nees, 50.0, 1e4, 1e3, 30.0)
    assert when == 120.0 and "divergence_error_m" in reason and "t = 120" in reason
    spike = nees.copy()
    spike[80:100] = 1e5  # 20 s above the bound: shorter than the window
    assert metrics.divergence(t, err, spike, 50.0, 1e4, 1e3, 30.0) == (None, "")
    spike[140:180] = np.nan  # NaN counts as above the bound
    when, reason = metrics.divergence(t, err, spike, 50.0, 1e4, 1e3, 30.0)
    assert when == 140.0 and "divergence_nees" in reason
    both = big.copy()
    when, _ = metrics.divergence(t, both, spike, 50.0, 1e4, 1e3, 30.0)
    assert when == 120.0  # the earlier of the two
    transient = nees.copy()
    transient[:100] = 1e5  # a converging filter: NEES far above the bound until t = 100 s
    assert metrics.divergence(t, err, transient, 50.0, 1e4, 1e3, 30.0)[0] == 50.0
    assert metrics.divergence(t, err, transient, 50.0, 1e4, 1e3, 30.0, nees_start_s=100.0) == (None, "")
    assert metrics.divergence(t, err, spike, 50.0, 1e4, 1e3, 30.0, nees_start_s=100.0)[0] == 140.0
    assert (
        metrics.divergence(t, big, transient, 50.0, 1e4, 1e3, 30.0, nees_start_s=150.0)[0] == 120.0
    )  # errors count from start_s


def test_thirty_degrees_latitude_and_179_heading_is_diverged_with_a_reason():
    exp = config.load(
        PAPER_BASE,
        ["duration_s=300", "metrics.eval_start_s=120", "initial_errors.lat_deg=30", "initial_errors.phi_z_deg=179"],
    )
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)
    r = run_experiment(exp, 0, motion, s)
    out = series.run_metrics(exp, r, series.series(exp, r, s))
    print(out["failure"], out["metrics"]["max_position_error_m"])
    assert out["diverged"] is True
    assert out["failure"] and (out["diverged_at_s"] is not None or "covariance" in out["failure"])
    good = config.load(
        PAPER_BASE, ["duration_s=300", "metrics.eval_start_s=120", "metrics.divergence_nees=1000000000.0"]
    )
    r = run_experiment(good, 0, motion, s)
    assert series.run_metrics(good, r, series.series(good, r, s))["diverged"] is False


def _records_with_estimation_error(e: np.ndarray, p: np.ndarray, seed: int = 0):
    """Records and truth whose 17-state estimation error x_hat - x is e (records x 17): a SINS off
    the truth by random position and velocity errors (its attitude on the truth's), the fused
    estimate x_hat = (SINS - truth) + e for the navigation states and truth + e for the sensors."""
    from types import SimpleNamespace

    from navbench.physics import attitude

    rng = np.random.default_rng(seed)
    n = len(e)
    heading = rng.uniform(0, 2 * np.pi, n)
    truth = SimpleNamespace(
        lat=np.full(n, 0.8),
        lon=np.full(n, 2.2),
        v_n=rng.normal(0, 5, (n, 3)),
        euler=np.column_stack([np.zeros(n), np.zeros(n), heading]),
    )
    d_sins = np.column_stack([rng.normal(0, 1e-5, (n, 2)), rng.normal(0, 0.5, (n, 2))])  # SINS - truth
    x = np.zeros((n, 17))
    x[:, :4] = d_sins + e[:, :4]
    x[:, es.ATT] = e[:, es.ATT]  # the SINS's attitude error is zero
    records = {
        "x": x,
        "P": np.broadcast_to(p, (n, 17, 17)),
        "lat": truth.lat + d_sins[:, 0],
        "lon": truth.lon + d_sins[:, 1],
        "v": truth.v_n + np.column_stack([d_sins[:, 2:], np.zeros(n)]),
        "q": np.asarray(attitude.euler_to_quat(truth.euler[:, 0], truth.euler[:, 1], heading)),
    }
    true_sensor = rng.normal(0, 1, (n, 10)) * np.sqrt(np.diag(p)[7:])
    return records, truth, true_sensor, true_sensor + e[:, 7:]


def test_the_17_state_nees_takes_one_sign_convention_for_all_states():
    """Estimation errors drawn from N(0, P), P with strong navigation-sensor correlations (tilt and
    accelerometer bias, velocity and DVL drift): the 17-state NEES is chi-square(17) on average
    with the errors of every state taken as x_hat - x; with the navigation errors' sign flipped
    (the convention mixed: cross-covariances counted with the wrong sign) it is far outside."""
    n, rng = 4000, np.random.default_rng(1)
    sigma = np.array(
        [1e-5, 1e-5, 0.1, 0.1, 1e-4, 1e-4, 1e-3, 1e-4, 1e-4, 5e-8, 5e-8, 5e-8, 30.0, 0.01, 0.05, 3e-4, 1e-4]
    )
    corr = np.eye(17)
    for i, j, c in ((4, 8, -0.95), (5, 7, 0.95), (2, 14, 0.9), (0, 12, 0.8), (6, 11, 0.7)):
        corr[i, j] = corr[j, i] = c
    p = corr * np.outer(sigma, sigma)
    e = rng.standard_normal((n, 17)) @ np.linalg.cholesky(p).T
    records, truth, true_sensor, est_sensor = _records_with_estimation_error(e, p)
    np.testing.assert_allclose(metrics.nav_estimation_error(records, truth), e[:, :7], atol=1e-9 * sigma[:7].max())
    nees_17 = metrics.nees_all(records, truth, true_sensor, est_sensor)
    lo, hi = metrics.chi2_band(17, n)
    assert lo <= nees_17.mean() <= hi, (nees_17.mean(), lo, hi)
    flip = np.diag([-1.0] * 7 + [1.0] * 10)  # the mixed convention: e -> D e, i.e. P's cross terms of the wrong sign
    mixed = metrics.nees_all(records, truth, true_sensor, true_sensor - e[:, 7:])  # sensor errors flipped instead
    assert mixed.mean() > 2 * hi, mixed.mean()
    flipped = {**records, "P": np.broadcast_to(flip @ p @ flip, (n, 17, 17))}
    assert metrics.nees_all(flipped, truth, true_sensor, est_sensor).mean() > 2 * hi
    lo_7, hi_7 = metrics.chi2_band(7, n)
    assert lo_7 <= metrics.nees(records, truth).mean() <= hi_7  # the 7-state NEES does not depend on the sign


def test_the_ensemble_nees_of_a_linear_gaussian_model_is_in_its_band_and_leaves_it_when_the_filter_is_optimistic():
    """30 Monte Carlo runs of the linear model: the ensemble NEES (Bar-Shalom 5.4.2) inside its band
    for 30 runs at about 95 % of the times, ANEES about 1; with R a quarter of the truth the filter is
    optimistic: ANEES well above 1 and the ensemble outside its band at most times (flagged)."""
    from navbench.scoring import consistency

    n = 400
    scored = np.arange(n) >= 50
    good = consistency.ensemble_nees(np.stack([_linear_run(1.0, n=n, seed=s) for s in range(30)]), 2, scored)
    lo, hi = metrics.chi2_band(2, 30)
    assert np.allclose(good.lo, lo) and np.allclose(good.hi, hi) and good.runs == 30
    assert good.inside_share > 0.9 and not good.flagged and abs(good.average - 1.0) < 0.1, (
        good.inside_share,
        good.average,
    )
    bad = consistency.ensemble_nees(np.stack([_linear_run(0.25, n=n, seed=s) for s in range(30)]), 2, scored)
    assert bad.flagged and bad.inside_share < 0.5 and bad.average > 1.5, (bad.inside_share, bad.average)


def test_the_ensemble_nis_pools_every_update_of_a_record_interval():
    """NIS values drawn from chi-square(3), a varying number of updates per interval and run: the
    pooled NIS is the sum over the runs' updates over their count, in its band at about 95 % of the
    intervals; scaled by 2 (R too small) outside at most of them; intervals without updates are NaN."""
    from navbench.scoring import consistency

    rng = np.random.default_rng(4)
    updates = rng.integers(0, 4, (10, 2000)).astype(float)
    updates[:, 5] = 0
    sums = np.array([[rng.chisquare(3, int(c)).sum() for c in row] for row in updates])
    scored = np.ones(2000, bool)
    e = consistency.ensemble_nis(sums, updates, 3, scored)
    assert np.isnan(e.value[5]) and np.isnan(e.lo[5])
    np.testing.assert_allclose(e.value[0], sums[:, 0].sum() / updates[:, 0].sum())
    assert 0.92 < e.inside_share < 0.98 and abs(e.average - 1.0) < 0.02 and not e.flagged
    doubled = consistency.ensemble_nis(2 * sums, updates, 3, scored)
    assert doubled.flagged and doubled.inside_share < 0.2 and abs(doubled.average - 2.0) < 0.05


def test_metrics_beyond_position_velocity_heading_cep_and_final_state_errors():
    """metrics.table_metrics' CEP50/95 (percentiles of the horizontal error over the window) and
    metrics.state_metrics on a series with known errors."""
    t = np.arange(0.0, 200.0)
    lat0 = np.deg2rad(45.0)
    north_m = np.r_[np.zeros(100), np.arange(1.0, 101.0)]  # 1..100 m inside the window t >= 100 s
    lat = lat0 + north_m / np.asarray(earth.radii(lat0)[0])
    m = metrics.table_metrics(t, lat, np.full_like(t, 2.2), np.full_like(t, lat0), np.full_like(t, 2.2), 100.0)
    assert m["cep50_m"] == pytest.approx(50.5, rel=1e-6) and m["cep95_m"] == pytest.approx(95.05, rel=1e-6)
    heading_true = np.where(t < 150.0, 1.0, 359.0)
    ser = {
        "t_s": t,
        "est_vE_mps": 0.3 + 0 * t,
        "truth_vE_mps": 0 * t,
        "est_vN_mps": 0.4 * (t >= 100.0),
        "truth_vN_mps": 0 * t,
        "est_heading_deg": np.mod(heading_true - np.where(t >= 190.0, 3.0, 2.0), 360.0),
        "truth_heading_deg": heading_true,
        "est_gyro_drift_x_radps": 1e-7 + 0 * t,
        "true_gyro_drift_x_radps": 4e-7 + 0 * t,
        "est_clock_bias_m": 0 * t,
    }
    s = metrics.state_metrics(ser, 100.0)
    assert s["max_velocity_error_mps"] == pytest.approx(0.5) and s["rmse_velocity_mps"] == pytest.approx(0.5)
    assert s["max_heading_error_deg"] == pytest.approx(-3.0)  # 359 - 3 against 359, wrapped; signed
    assert s["rmse_heading_deg"] == pytest.approx(np.sqrt((90 * 4 + 10 * 9) / 100))
    assert s["final_error_gyro_drift_x_radps"] == pytest.approx(-3e-7) and "final_error_clock_bias_m" not in s


def _moored_east_gyro_share(linearisation: str) -> float:
    """The filter's sigma of the east gyro drift after an hour aligned on a mooring, over its prior."""
    exp = config.load(
        PAPER_BASE,
        [
            "sensors=[dvl]",
            "duration_s=3600",
            "metrics.eval_start_s=0",
            "alignment.kind=coarse",
            "initial_errors.lat_deg=0",
            "initial_errors.lon_deg=0",
            f"dvl.heading_linearisation={linearisation}",
            "trajectory.segments=[{start_s: 0.0, end_s: 3600.0, accel_east_mps2: 0.0, accel_north_mps2: 0.0}]",
        ],
    )
    r = run_experiment(exp, 0)
    c_bn = np.asarray(attitude.quat_to_dcm(r.records["q"][-1]))
    east = np.zeros(es.N)
    east[es.GYRO.start : es.GYRO.start + 2] = c_bn[0, :2] / np.linalg.norm(c_bn[0, :2])  # body x/y's share of East
    return float(np.sqrt(east @ r.records["P"][-1] @ east) / exp.filter.initial_sigma.gyro_drift_radps)


@pytest.mark.parametrize("linearisation", ["estimate", "measurement"])
def test_a_moored_filter_learns_nothing_the_mooring_cannot_tell(linearisation, monkeypatch):
    """On a mooring a velocity-aided SINS sees its heading only through gyrocompassing, as
    omega_N phi_U + eps_E: the east gyro drift alone is unobservable there, and a filter whose
    sigma of it falls has taken something else for information. Both DVL forms keep at least
    95 % of its prior over an hour at rest (98 % and 97 %). The measurement form turned the
    sample's own reading at rest until 2026-12-24: its 0.01 m/s speed noise, along the track,
    became a heading column across it, where R is tightest (3 mm/s), and each sample read as
    heading: 85 % after an hour (68 % after three; over 30 runs of three hours the heading's
    normalised squared error was 3.9: docs/model.md, "SINS/DVL consistency"). That form is
    rebuilt here (the earlier samples' mean replaced by the sample itself) to show the test fails it."""
    assert _moored_east_gyro_share(linearisation) > 0.95
    if linearisation == "measurement":
        monkeypatch.setattr(
            dvl,
            "_recent_mean",
            lambda t, speed, angle, window: np.column_stack([speed * np.sin(angle), speed * np.cos(angle)]),
        )
        assert _moored_east_gyro_share(linearisation) < 0.9


def _drifting_ensemble(runs: int, seed: int, sigma_scale: float = 1.0, records: int = 500, dim: int = 7):
    """The NEES of `runs` runs of a consistent filter of an unobserved constant (dim states): each
    run's error drawn once from N(0, I) and kept for every record, its sigma sigma_scale."""
    e = np.random.default_rng(seed).standard_normal((runs, dim))
    return np.repeat((np.sum(e**2, axis=1) / sigma_scale**2)[:, None], records, axis=1)


def test_a_consistent_filter_whose_errors_last_is_not_flagged_however_far_its_share_falls():
    """Errors that last the whole run (a heading error lasts hours): the ensemble is inside its band
    at every record or at none, so the share of records in band says little; the interval of the
    ANEES over resampled runs covers 1 for about 95 % of the seeds (the percentile interval of 30
    runs a little less), the chance share is far lower than for independent records, the line is
    flagged about as often as the interval misses, and a filter whose sigma is half the truth's always."""
    from navbench.scoring import consistency

    scored = np.ones(500, bool)
    ensembles = [consistency.ensemble_nees(_drifting_ensemble(30, seed), 7, scored) for seed in range(200)]
    shares = np.array([e.inside_share for e in ensembles])
    assert set(np.unique(shares)) <= {0.0, 1.0} and 0.85 < shares.mean() < 0.99, shares.mean()
    covered = np.mean([e.average_ci[0] <= 1.0 <= e.average_ci[1] for e in ensembles])
    assert 0.88 < covered < 0.99, covered
    assert np.mean([e.chance_share for e in ensembles]) < 0.75
    assert np.mean([e.flagged for e in ensembles]) < 0.12
    rng = np.random.default_rng(1)
    independent = [consistency.ensemble_nees(rng.chisquare(7, (30, 500)), 7, scored) for _ in range(10)]
    assert all(0.85 < e.chance_share < 0.95 and abs(e.average - 1.0) < 0.05 for e in independent)
    optimistic = [consistency.ensemble_nees(_drifting_ensemble(30, seed, 0.5), 7, scored) for seed in range(20)]
    assert all(e.flagged and e.average_ci[0] > 1.0 for e in optimistic)


def test_a_normalised_error_comes_with_its_interval_over_resampled_runs():
    """The normalised squared error of a lasting error: the mean of each run's (e / sigma)^2 with an
    interval that covers 1 when the sigma is right and excludes it when the sigma is half the truth."""
    from navbench.scoring import consistency

    e = np.repeat(np.random.default_rng(3).standard_normal((40, 1)), 300, axis=1)
    scored = np.ones(300, bool)
    right = consistency.normalised_squared_errors(e, np.ones_like(e), scored)
    assert right.lo <= 1.0 <= right.hi and right.lo < right.mean < right.hi
    np.testing.assert_allclose(right.mean, np.mean(e**2))
    assert consistency.normalised_squared_errors(e, 0.5 * np.ones_like(e), scored).lo > 1.0
    assert consistency.normalised_squared_errors(e, np.ones_like(e), scored) == right  # seeded: the same interval
