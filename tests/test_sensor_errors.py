"""Beidou errors beyond white noise (correlated pseudo-range error, ephemeris error) against
theory, and the Beidou position fix: noise-free fixes are the truth, its h is exact, and a
fused run with it beats SINS/DVL alone."""

import numpy as np
import pytest

from helpers import PAPER_BASE
from navbench import config
from navbench.fusion.runner import run_experiment
from navbench.models import error_state as es
from navbench.physics import earth
from navbench.physics.gnss import receiver_ecef
from navbench.physics.trajectory import Motion
from navbench.sensors import bdfix, beidou

SHORT = [
    "duration_s=300",
    "metrics.eval_start_s=200",
    "trajectory.segments=[{start_s: 0, end_s: 100}, "
    "{start_s: 100, end_s: 300, accel_east_mps2: 0.025, accel_north_mps2: 0.035}]",
]


def load(*over):
    return config.load(PAPER_BASE, SHORT + list(over))


@pytest.fixture(scope="module")
def short():
    exp = load()
    return exp, Motion(exp.trajectory)


def test_correlated_pseudorange_error_stationary_sigma_and_correlation_at_tau():
    # M = runs x 4 satellites independent channels of the Gauss-Markov error, 121 samples of
    # dt = tau / 120 (sample 120 at lag tau). Across channels the samples are iid: the sample std
    # has relative standard error 1/sqrt(2M), the correlation at lag tau (rho = e^-1) standard
    # error (1 - rho^2)/sqrt(M). Tolerances: 5 standard errors.
    sigma, tau, runs = 20.0, 60.0, 2500
    cfg = load("beidou.pseudorange_gm_sigma_m=20", "beidou.pseudorange_gm_tau_s=60").beidou
    t = np.arange(121) * cfg.interval_s
    assert cfg.interval_s * 120 == tau
    x = np.concatenate([beidou.correlated_errors(cfg, 7, k, t, None) for k in range(runs)], axis=1)
    m = x.shape[1]
    for k in (0, 60, 120):
        assert abs(x[k].std() / sigma - 1.0) < 5.0 / np.sqrt(2 * m)
    rho = np.exp(-1.0)
    assert abs(np.corrcoef(x[0], x[120])[0, 1] - rho) < 5.0 * (1 - rho**2) / np.sqrt(m)
    assert abs(np.corrcoef(x[0], x[60])[0, 1] - np.exp(-0.5)) < 5.0 * (1 - np.exp(-1.0)) / np.sqrt(m)


def test_errors_beyond_white_noise_add_to_the_pseudoranges_and_change_no_other_stream(short):
    exp, motion = short
    off = beidou.simulate(exp.beidou, motion, exp.duration_s, exp.seed, 3)
    on_cfg = load("beidou.pseudorange_gm_sigma_m=20", "beidou.ephemeris_error_sigma_m=3").beidou
    on = beidou.simulate(on_cfg, motion, exp.duration_s, exp.seed, 3)
    lat, lon, v_n, *_ = motion.state_at(off.t_s)
    r, _ = receiver_ecef(lat, lon, np.full_like(lat, motion.height_m), v_n)
    np.testing.assert_allclose(
        on.rho_m - off.rho_m, beidou.correlated_errors(on_cfg, exp.seed, 3, off.t_s, r), atol=1e-6
    )
    np.testing.assert_array_equal(on.rhodot_mps, off.rhodot_mps)  # the rate noise and the clock keep their streams
    np.testing.assert_array_equal(on.clock_bias_m, off.clock_bias_m)
    assert np.std(on.rho_m - off.rho_m) > 1.0


def test_ephemeris_error_is_a_line_of_sight_projection_of_sigma_per_axis(short):
    # a constant satellite position error N(0, sigma^2 I) seen along a unit line of sight is
    # N(0, sigma^2): over runs x satellites its sample std is within 5 standard errors of sigma
    exp, motion = short
    cfg = load("beidou.ephemeris_error_sigma_m=3").beidou
    t = np.array([0.0, 150.0])
    lat, lon, v_n, *_ = motion.state_at(t)
    r, _ = receiver_ecef(lat, lon, np.full_like(lat, motion.height_m), v_n)
    x = np.concatenate([beidou.correlated_errors(cfg, 1, k, t, r) for k in range(1000)], axis=1)
    assert abs(x[0].std() / 3.0 - 1.0) < 5.0 / np.sqrt(2 * x.shape[1])
    assert np.max(np.abs(x[1] - x[0])) < 0.05 * 3.0  # constant per satellite: slow geometry change only


def test_noise_free_fixes_equal_the_truth(short):
    exp, motion = short
    cfg = load("bdfix.noise_m=0", "bdfix.interval_s=2", "bdfix.latency_s=0.5").bdfix
    rec = bdfix.simulate(cfg, motion, exp.duration_s, exp.seed, 0)
    lat, lon, *_ = motion.state_at(rec.t_s)
    np.testing.assert_allclose(rec.t_s, np.arange(0.0, 300.0 + 1e-9, 2.0))
    np.testing.assert_allclose(rec.arrival_s, rec.t_s + 0.5)
    np.testing.assert_array_equal(rec.lat_rad, np.asarray(lat))
    np.testing.assert_array_equal(rec.lon_rad, np.asarray(lon))
    noisy = bdfix.simulate(load("bdfix.noise_m=10").bdfix, motion, exp.duration_s, exp.seed, 0)
    lat_t, lon_t, *_ = motion.state_at(noisy.t_s)
    north, east = (np.asarray(a) for a in earth.north_east_error_m(noisy.lat_rad, noisy.lon_rad, lat_t, lon_t))
    np.testing.assert_allclose(north, noisy.north_error_m, atol=1e-6)
    np.testing.assert_allclose(east, noisy.east_error_m, atol=1e-6)
    assert 8.0 < np.std(north) < 12.0 and 8.0 < np.std(east) < 12.0  # 151 fixes of sigma 10 m


def test_fix_prediction_is_the_offset_of_the_truth_from_the_sins(short):
    exp, motion = short
    lat, lon, *_ = (np.asarray(a) for a in motion.state_at(np.array([100.0])))
    dlat, dlon = 2e-5, -3e-5  # computed minus true, rad
    nom = es.Nominal(lat[0] + dlat, lon[0] + dlon, 0.0, np.zeros(3), np.eye(3), np.zeros(3))
    sensor = bdfix.BeidouFixAiding()
    meas = sensor.measurement(sensor.params(exp), nom, 100.0, np.array([lat[0], lon[0]]))
    x = np.zeros(es.N)
    x[es.DLAT], x[es.DLON] = dlat, dlon
    np.testing.assert_allclose(meas.h(x, nom, *meas.args), meas.z, atol=1e-6)
    north, east = earth.north_east_error_m(nom.lat, nom.lon, lat[0], lon[0])
    # the offset is scaled at the SINS latitude, the error at the true one (2e-5 rad apart)
    np.testing.assert_allclose(meas.z, [-float(north), -float(east)], rtol=1e-4)


def test_a_fused_run_with_the_fix_beats_sins_dvl_alone(short):
    # the same paper initial errors (0.5 deg in latitude and longitude): the DVL cannot observe
    # position, the 10 m fix every second brings it down
    exp, motion = short
    errors = {}
    for sensors in ("[bdfix, dvl]", "[dvl]"):
        e = load(f"sensors={sensors}")
        r = run_experiment(e, 0, motion)
        assert not r.failure
        north, east = earth.north_east_error_m(r.lat, r.lon, r.truth_lat, r.truth_lon)
        pos = np.hypot(north, east)[r.t_s >= 200.0]
        errors[sensors] = float(np.max(pos))
    print("maximal position error from 200 s (m):", errors)
    assert errors["[bdfix, dvl]"] < 30.0
    assert errors["[bdfix, dvl]"] < 0.01 * errors["[dvl]"]
