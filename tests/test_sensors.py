"""Sensor models: error processes against theory, noise-free streams against independent
geometry, seeded streams, and the one-line errors of bad sensor configs."""

import numpy as np
import pytest
from scipy import stats

from helpers import PAPER_BASE
from navbench import config
from navbench.physics import earth, gnss
from navbench.physics.trajectory import Motion
from navbench.sensors import beidou, dvl, noise, simulation, visibility
from navbench.sensors.imu import corrupt_increments

SHORT = {
    "duration_s": 1000.0,  # past the 900 s evaluation start of other sections
    "trajectory.segments": "[{start_s: 0, end_s: 300}, "
    "{start_s: 300, end_s: 620, accel_east_mps2: 0.025, accel_north_mps2: 0.035},"
    " {start_s: 620, end_s: 1000}]",
}
MU = 3.986004418e14
W = earth.OMEGA_IE_RADPS
C = 299792458.0


def load(**over):
    return config.load(PAPER_BASE, [f"{k}={v}" for k, v in over.items()])


@pytest.fixture(scope="module")
def paper():
    exp = config.load(PAPER_BASE)
    return exp, Motion(exp.trajectory)


@pytest.fixture(scope="module")
def short():
    exp = load(**SHORT)
    return exp, Motion(exp.trajectory)


# ---------------------------------------------------------------- Gauss-Markov and random walks


def test_gauss_markov_stationary_std_and_autocorrelation():
    # M independent runs (channels) of a GM process, started from the stationary law, 100
    # steps of dt = tau/100, so that sample 100 is at lag tau from sample 0. Across runs the
    # samples are iid, so: the sample std s of M normals has relative standard error
    # 1/sqrt(2M); the sample correlation r of M pairs with correlation rho has standard error
    # (1 - rho^2)/sqrt(M) (Fisher). Tolerances: 5 standard errors (false alarm ~ 1e-6).
    m, sigma, tau = 40_000, 0.05, 300.0
    x = noise.gauss_markov(np.random.default_rng(1), 101, tau / 100.0, np.full(m, sigma), tau)
    for k in (0, 50, 100):
        assert abs(x[k].std() / sigma - 1.0) < 5.0 / np.sqrt(2 * m)
    rho = np.exp(-1.0)
    r = np.corrcoef(x[0], x[100])[0, 1]
    assert abs(r - rho) < 5.0 * (1 - rho**2) / np.sqrt(m)
    r_half = np.corrcoef(x[0], x[50])[0, 1]
    assert abs(r_half - np.exp(-0.5)) < 5.0 * (1 - np.exp(-1.0)) / np.sqrt(m)


def test_gauss_markov_one_long_run():
    # One long AR(1) run, n samples with phi = exp(-dt/tau): the sample variance has relative
    # standard error sqrt(2/n (1 + phi^2)/(1 - phi^2)); the lag-L autocorrelation estimate
    # (L = tau/dt) has standard error ~ sqrt((1 + phi^2)/(1 - phi^2) / n) (Bartlett, bounded
    # by the variance factor). Tolerances: 5 standard errors.
    n, dt, sigma, tau = 2_000_000, 1.0, 1.0, 20.0
    x = noise.gauss_markov(np.random.default_rng(2), n, dt, sigma, tau)
    phi = np.exp(-dt / tau)
    factor = (1 + phi**2) / (1 - phi**2)
    assert abs(x.var() / sigma**2 - 1.0) < 5.0 * np.sqrt(2.0 / n * factor)
    lag = int(tau / dt)
    r = np.mean(x[:-lag] * x[lag:]) / x.var()
    assert abs(r - np.exp(-1.0)) < 5.0 * np.sqrt(factor / n)


def test_clock_mean_path_is_exact_and_drift_is_stationary():
    t = 0.25 + 0.5 * np.arange(20_000)
    bias, drift = noise.clock(np.random.default_rng(0), t, 30.0, 0.01, 0.0, 1800.0)
    np.testing.assert_allclose(drift, 0.01 * np.exp(-t / 1800.0), rtol=1e-12)
    np.testing.assert_allclose(bias, 30.0 + 1800.0 * 0.01 * (1 - np.exp(-t / 1800.0)), rtol=1e-13)
    # Stationary drift std sigma: one run of T = 2e6 s = 1111 tau, n = 4e6 samples; relative
    # standard error of the variance sqrt(2/n (1+phi^2)/(1-phi^2)) ~ sqrt(2 tau / T) = 4 %.
    t = 0.5 * np.arange(1, 4_000_001)
    bias, drift = noise.clock(np.random.default_rng(3), t, 0.0, 0.0, 0.01, 1800.0)
    phi = np.exp(-0.5 / 1800.0)
    tol = 5.0 * np.sqrt(2.0 / len(t) * (1 + phi**2) / (1 - phi**2))
    assert abs(drift[len(t) // 100 :].var() / 0.01**2 - 1.0) < tol
    # the bias integrates the drift: an increment minus the trapezoid of the drift is the
    # integral of a Brownian bridge, variance S dt^3 / 12 (S = 2 sigma^2 / tau the white-noise
    # intensity; O(dt/tau) = 3e-4 relative corrections), independent from step to step
    resid = np.diff(bias) - 0.25 * (drift[1:] + drift[:-1])
    assert _chi2_ok(np.mean(resid**2), 2 * 0.01**2 / 1800.0 * 0.5**3 / 12, len(resid))


def _imu_cfg(**kw):
    zero = [0.0, 0.0, 0.0]
    base = dict(
        rate_hz=100.0, gyro_bias_deg_per_h=zero, arw_deg_per_sqrt_h=zero, accel_bias_g0=zero, vrw_g0_per_sqrt_hz=zero
    )
    base.update(kw)
    return config.Imu(**base)


def _chi2_ok(s2, sigma2, dof, alpha=1e-6):
    """(dof) s^2 / sigma^2 is chi-square with dof degrees of freedom: accept inside the
    central 1 - alpha interval."""
    lo, hi = stats.chi2.ppf([alpha / 2, 1 - alpha / 2], dof) / dof
    return lo < s2 / sigma2 < hi


def test_random_walks_give_arw_and_vrw_sqrt_dt():
    n, g0 = 1_000_000, 9.7805
    t = np.arange(1, n + 1) / 100.0
    cfg = _imu_cfg(
        arw_deg_per_sqrt_h=[0.005, 0.01, 0.02],
        vrw_g0_per_sqrt_hz=[1e-5, 2e-5, 4e-5],
        gyro_bias_deg_per_h=[0.01, -0.02, 0.03],
        accel_bias_g0=[1e-4, 0.0, -1e-4],
    )
    zeros = np.zeros((n, 3))
    dth, dv = corrupt_increments(cfg.si(g0), t, zeros, zeros, seed=5)
    dt = 0.01
    arw = np.array([0.005, 0.01, 0.02]) * np.pi / 180 / 60 * np.sqrt(dt)
    vrw = np.array([1e-5, 2e-5, 4e-5]) * g0 * np.sqrt(dt)
    for x, std, mean in (
        (dth, arw, np.array([0.01, -0.02, 0.03]) * np.pi / 180 / 3600 * dt),
        (dv, vrw, np.array([1e-4, 0.0, -1e-4]) * g0 * dt),
    ):
        for j in range(3):
            assert _chi2_ok(x[:, j].var(ddof=1), std[j] ** 2, n - 1), (j, x[:, j].std(), std[j])
            assert abs(x[:, j].mean() - mean[j]) < 5.0 * std[j] / np.sqrt(n)  # 5 standard errors
    # ARW accumulates as a random walk: the angle after 1 h has std ARW * sqrt(1 h)
    assert np.corrcoef(dth[:-1, 0], dth[1:, 0])[0, 1] < 5.0 / np.sqrt(n)


def test_imu_scale_factor_and_bias_are_deterministic():
    n = 1000
    t = np.arange(1, n + 1) / 100.0
    ideal = np.random.default_rng(0).standard_normal((n, 3)) * 1e-3
    cfg = _imu_cfg(gyro_scale_factor_ppm=[100.0, 0.0, -50.0], gyro_bias_deg_per_h=[360.0, 0.0, 0.0])
    dth, dv = corrupt_increments(cfg.si(9.8), t, ideal, ideal, seed=0)
    np.testing.assert_allclose(dth[:, 1:], ideal[:, 1:] * [1.0, 1 - 50e-6], rtol=1e-15)
    # 360 deg/h = pi/1800 rad/s, over dt = 0.01 s
    np.testing.assert_allclose(dth[:, 0], ideal[:, 0] * (1 + 1e-4) + np.pi / 1800 * 0.01, rtol=1e-13)
    np.testing.assert_array_equal(dv, ideal)


# ---------------------------------------------------------------- noise-free streams


def _noise_free(exp):
    return load(
        **SHORT,
        **{
            "beidou.pseudorange_noise_m": 0,
            "beidou.pseudorange_rate_noise_mps": 0,
            "beidou.clock.bias_m": 0,
            "beidou.clock.drift_mps": 0,
            "beidou.clock.drift_sigma_mps": 0,
            "dvl.velocity_drift_sigma_mps": 0,
            "dvl.drift_angle_sigma_arcmin": 0,
            "dvl.scale_factor_ppm": 0,
            "dvl.speed_noise_mps": 0,
            "dvl.across_track_noise_mps": 0,
        },
    )


def _rz(a):
    """Active rotation by a about z, (..., 3, 3)."""
    c, s = np.cos(a), np.sin(a)
    o, one = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, o], -1), np.stack([s, c, o], -1), np.stack([o, o, one], -1)], -2)


def _sat_inertial(sat, t):
    """Inertial position (frame = ECEF at t = 0) of a config satellite at times t, written
    independently of the module: r_i = Rz(raan) Rx(inc) [r cos u, r sin u, 0]."""
    if sat.geo_lon_deg is not None:
        r, inc, raan, u0 = (MU / W**2) ** (1 / 3), 0.0, np.deg2rad(sat.geo_lon_deg), 0.0
        u = u0 + W * t
    else:
        r, inc, raan, u0 = (
            sat.radius_m,
            np.deg2rad(sat.inclination_deg),
            np.deg2rad(sat.raan_deg),
            np.deg2rad(sat.arg_lat_deg),
        )
        u = u0 + np.sqrt(MU / r**3) * t
    ci, si = np.cos(inc), np.sin(inc)
    rx = np.array([[1, 0, 0], [0, ci, -si], [0, si, ci]])
    orbit = np.stack([r * np.cos(u), r * np.sin(u), np.zeros_like(u)], -1)
    return np.einsum("ij,nj->ni", _rz(np.array(raan)) @ rx, orbit)


def _independent_range(sat, t, r_ecef):
    """Range in the inertial frame between the satellite at emission and the receiver at
    reception (ECEF at t rotated into inertial by Rz(omega t)), light time iterated to 1e-12 s."""
    r_rx_i = np.einsum("nij,nj->ni", _rz(W * t), r_ecef)
    tau = np.zeros_like(t)
    for _ in range(20):
        new = np.linalg.norm(_sat_inertial(sat, t - tau) - r_rx_i, axis=-1) / C
        if np.max(np.abs(new - tau)) < 1e-12:
            break
        tau = new
    return new * C


def test_noise_free_pseudoranges_equal_geometric_ranges(short):
    exp, motion = short
    exp = _noise_free(exp)
    rec = beidou.simulate(exp.beidou, motion, exp.duration_s, exp.seed)
    tr = motion.truth(rec.t_s)
    r = np.asarray(earth.geodetic_to_ecef(tr.lat, tr.lon, tr.h))
    for i, sat in enumerate(exp.beidou.satellites):
        np.testing.assert_allclose(rec.rho_m[:, i], _independent_range(sat, rec.t_s, r), rtol=0, atol=1e-3)
    # a GEO by hand: fixed in ECEF at the geostationary radius; without light time the range is
    # the plain distance, and the light-time / Sagnac terms change it by metres
    lon = np.deg2rad(exp.beidou.satellites[0].geo_lon_deg)
    p = (MU / W**2) ** (1 / 3) * np.array([np.cos(lon), np.sin(lon), 0.0])
    plain = np.linalg.norm(p - r, axis=-1)
    const = gnss.constellation(exp.beidou)
    rho_inst, _ = gnss.geometric_range_instant(const, rec.t_s, r, np.zeros_like(r))
    np.testing.assert_allclose(np.asarray(rho_inst)[:, 0], plain, rtol=0, atol=1e-6)
    assert 1.0 < np.max(np.abs(rec.rho_m[:, 0] - plain)) < 100.0


def test_light_time_refined_from_a_nearby_position_is_exact(short):
    """The filters' Beidou prediction refines the light times seen from the SINS position once
    for each sigma point: 100 km away that matches the converged range to 1e-4 m."""
    exp, motion = short
    const = gnss.constellation(exp.beidou)
    t = np.array([0.0, 1234.5, 3600.0])
    tr = motion.truth(t)
    r = np.asarray(earth.geodetic_to_ecef(tr.lat, tr.lon, tr.h))
    v = np.array([[3.0, -2.0, 0.5]] * len(t))
    offset = np.array([6.0e4, -7.0e4, 3.0e4])  # 99.5 km
    rho, rate = (np.asarray(a) for a in gnss.geometric_range(const, t, r, v))
    tau_near = gnss.light_time(const, t, r + offset)
    rho_r, rate_r = (np.asarray(a) for a in gnss.geometric_range(const, t, r, v, tau_near))
    assert 0.3 < np.max(np.abs(np.asarray(tau_near) * C - rho))  # the starting light times are off
    assert np.max(np.abs(rho_r - rho)) < 1e-4 and np.max(np.abs(rate_r - rate)) < 1e-6
    np.testing.assert_allclose(np.asarray(gnss.light_time(const, t, r)) * C, rho, rtol=0, atol=1e-6)


def test_noise_free_rates_match_numerical_derivative_of_range(short):
    exp, motion = short
    exp = _noise_free(exp)
    rec = beidou.simulate(exp.beidou, motion, exp.duration_s, exp.seed)
    h = exp.beidou.interval_s
    central = (rec.rho_m[2:] - rec.rho_m[:-2]) / (2 * h)
    # truncation h^2/6 rho''' and the kink of the receiver velocity at 300 s and 620 s (Table 1) aside:
    inner = (np.abs(rec.t_s[1:-1] - 300.0) > 1.0) & (np.abs(rec.t_s[1:-1] - 620.0) > 1.0)
    np.testing.assert_allclose(rec.rhodot_mps[1:-1][inner], central[inner], rtol=0, atol=1e-5)
    assert np.max(np.abs(rec.rhodot_mps[:, 2:])) > 10.0  # the IGSOs move: the check is not vacuous


def test_satellite_velocity_is_derivative_of_position(paper):
    exp, _ = paper
    const = gnss.constellation(exp.beidou)
    t = np.linspace(0.0, 10800.0, 50)
    h = 1e-2
    p1, _ = gnss.satellite_ecef(const, t + h)
    p0, _ = gnss.satellite_ecef(const, t - h)
    _, v = gnss.satellite_ecef(const, t)
    np.testing.assert_allclose(np.asarray(v), (np.asarray(p1) - np.asarray(p0)) / (2 * h), atol=1e-6)
    pos, _ = gnss.satellite_ecef(const, t)
    np.testing.assert_allclose(np.asarray(pos)[:, :2], np.asarray(pos)[:1, :2].repeat(50, 0), atol=1e-6)  # GEOs fixed


def test_noise_free_dvl_equals_truth(short):
    exp, motion = short
    exp = _noise_free(exp)
    rec = dvl.simulate(exp.dvl, motion, exp.duration_s, exp.seed)
    tr = motion.truth(rec.t_s)
    speed = np.sqrt(tr.v_n[:, 0] ** 2 + tr.v_n[:, 1] ** 2)
    course = np.arctan2(tr.v_n[:, 0], tr.v_n[:, 1])
    delta = np.angle(np.exp(1j * (course - tr.euler[:, 2])))
    delta[speed < 1e-6] = 0.0
    np.testing.assert_allclose(rec.speed_mps, speed, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rec.drift_angle_rad, delta, rtol=0, atol=1e-12)
    assert np.all(rec.drift_angle_rad[rec.t_s <= 300.0] == 0.0) and np.ptp(rec.drift_angle_rad) > 0.1
    table = rec.data()
    np.testing.assert_allclose(
        table[:, 4:6], np.column_stack([speed * np.cos(delta), speed * np.sin(delta)]), atol=1e-12
    )


def test_dvl_errors_follow_the_model(short):
    """Along the model's direction (Delta + dDelta) the measured velocity is (1 + dC)(V + dVd) plus
    the white speed noise (0.01 m/s), across it the white across-track noise (0.003 m/s)."""
    exp, motion = short
    rec = dvl.simulate(exp.dvl, motion, exp.duration_s, exp.seed)
    tr = motion.truth(rec.t_s)
    speed, delta = dvl.truth_speed_drift_angle(tr.v_n, tr.euler[:, 2])
    turn = rec.drift_angle_rad - (delta + rec.drift_angle_error_rad)
    along, across = rec.speed_mps * np.cos(turn), rec.speed_mps * np.sin(turn)
    resid = along - (1 + 1e-4) * (speed + rec.velocity_drift_mps)
    assert _chi2_ok(resid.var(ddof=1), 0.01**2, len(resid) - 1)  # chi-square on the residuals' variance
    assert _chi2_ok(across.var(ddof=1), 0.003**2, len(across) - 1)
    assert abs(resid.mean()) < 4 * 0.01 / np.sqrt(len(resid)) and abs(across.mean()) < 4 * 0.003 / np.sqrt(len(across))


# ---------------------------------------------------------------- sampling, latency, outages


def test_sampling_phase_latency_and_outages(short):
    exp, motion = short
    exp = load(
        **SHORT,
        **{
            "beidou.phase_s": 0.2,
            "beidou.latency_s": 0.35,
            "beidou.outages_s": "[[100, 150], [990, 1000]]",
            "dvl.outages_s": "[[10, 20]]",
        },
    )
    rec = beidou.simulate(exp.beidou, motion, exp.duration_s, exp.seed)
    assert rec.t_s[0] == 0.2 and np.allclose(np.diff(rec.t_s[:10]), 0.5)
    assert not np.any((rec.t_s >= 100) & (rec.t_s <= 150)) and rec.t_s[-1] < 990
    np.testing.assert_allclose(rec.arrival_s - rec.t_s, 0.35)
    full = beidou.simulate(load(**SHORT, **{"beidou.phase_s": 0.2}).beidou, motion, exp.duration_s, exp.seed)
    keep = noise.outside_outages(full.t_s, exp.beidou.outages_s)
    np.testing.assert_array_equal(rec.rho_m, full.rho_m[keep])  # outages do not reshuffle the noise
    d = dvl.simulate(exp.dvl, motion, exp.duration_s, exp.seed)
    assert len(d.t_s) == 10001 - 101 and not np.any((d.t_s >= 10) & (d.t_s <= 20))


# ---------------------------------------------------------------- seeds


def _same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(_arrays(a), _arrays(b)))


def _arrays(s):
    return [
        s.dtheta_rad,
        s.dv_mps,
        s.aiding["bd"].rho_m,
        s.aiding["bd"].rhodot_mps,
        s.aiding["dvl"].speed_mps,
        s.aiding["dvl"].drift_angle_rad,
    ]


def test_seeds_and_monte_carlo_runs(short):
    exp, motion = short
    one = simulation.monte_carlo_streams(exp, [3], motion)[0]
    ten = simulation.monte_carlo_streams(exp, range(10), motion)
    assert _same(one, ten[3])  # run 3 does not depend on the batch
    assert all(not np.array_equal(x, y) for x, y in zip(_arrays(ten[3]), _arrays(ten[4])))
    again = simulation.monte_carlo_streams(exp, [3], motion)[0]
    assert _same(one, again)
    other = simulation.monte_carlo_streams(load(**SHORT, seed=exp.seed + 1), [3], motion)[0]
    assert all(not np.array_equal(x, y) for x, y in zip(_arrays(one), _arrays(other)))
    # sensors draw from different streams: the DVL white noise is not the IMU's
    assert not np.array_equal(
        noise.rng(1, 0, noise.IMU).standard_normal(5), noise.rng(1, 0, noise.DVL).standard_normal(5)
    )
    # the documented equivalence with SeedSequence.spawn
    child = np.random.SeedSequence(7).spawn(3)[2].spawn(2)[1].spawn(1)[0]
    assert np.array_equal(np.random.default_rng(child).random(4), noise.rng(7, 2, 1, 0).random(4))


# ---------------------------------------------------------------- bad configs

BAD = [
    ({"beidou.interval_s": 0}, "beidou.interval_s: ", "greater than 0"),
    ({"dvl.interval_s": -0.1}, "dvl.interval_s: ", "greater than 0"),
    ({"beidou.latency_s": -0.01}, "beidou.latency_s: ", "greater than or equal to 0"),
    ({"dvl.latency_s": -1}, "dvl.latency_s: ", "greater than or equal to 0"),
    ({"beidou.outages_s": "[[200, 100]]"}, "beidou.outages_s.0: ", "must be greater than start"),
    ({"dvl.outages_s": "[[0, 10], [5000, 11000]]"}, "dvl.outages_s.1: ", "outside the run"),
    ({"beidou.outages_s": "[[-5, 10]]"}, "beidou.outages_s.0: ", "outside the run"),
    ({"beidou.phase_s": 0.5}, "beidou.phase_s: ", "smaller than interval_s"),
    ({"beidou.satellites.2.radius_m": "null"}, "beidou.satellites.2.radius_m: ", "required"),
    ({"beidou.satellites.1.name": "C03"}, "beidou.satellites.1.name: ", "duplicate"),
    ({"imu.arw_deg_per_sqrt_h": "[0.005, -1, 0]"}, "imu.arw_deg_per_sqrt_h.1: ", "greater than or equal to 0"),
    ({"dvl.unknown_m": 1}, "dvl.unknown_m: ", "unknown key"),
]


@pytest.mark.parametrize("over, key, words", BAD, ids=[next(iter(b[0])) for b in BAD])
def test_bad_sensor_config_names_the_key(over, key, words):
    with pytest.raises(config.ConfigError) as err:
        config.load(PAPER_BASE, [f"{k}={v}" for k, v in over.items()])
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{PAPER_BASE}: --set ") and key in msg and words in msg, msg


def test_mask_violation_names_the_satellite_and_time(paper):
    exp, motion = paper
    # a GEO over the Atlantic is below the horizon from the start
    raw = exp.model_dump()
    raw["beidou"]["satellites"].append({"name": "C99", "geo_lon_deg": -30.0})
    with pytest.raises(config.ConfigError) as err:
        visibility.check(config.validate(raw, "base.yaml"), motion, source="base.yaml")
    msg = str(err.value)
    assert (
        "\n" not in msg and msg.startswith("base.yaml: beidou.satellites.4: ") and "'C99'" in msg and "t = 0 s" in msg
    )
    # an IGSO setting during the run (elevation 51 deg at t = 0, 8.4 deg at the end)
    raw = exp.model_dump()
    raw["beidou"]["satellites"][3] = {
        "name": "IGSO-X",
        "radius_m": 42164172.0,
        "inclination_deg": 55.0,
        "raan_deg": -47.0,
        "arg_lat_deg": 165.0,
    }
    with pytest.raises(config.ConfigError) as err:
        visibility.check(config.validate(raw, "base.yaml"), motion, source="base.yaml")
    msg = str(err.value)
    assert msg.startswith("base.yaml: beidou.satellites.3: ") and "below elevation_mask_deg (10)" in msg
    t_bad = float(msg.split("t = ")[1].split(" s")[0])
    assert 5000.0 < t_bad < 10800.0
    # the paper's constellation passes, every satellite above 20 deg
    t, el = visibility.check(exp, motion)
    assert el.min() > 20.0 and len(t) == 21601
    # the check's own trajectory, in numpy (navbench validate without JAX), agrees with the jitted one
    t_np, el_np = visibility.check(exp, Motion(exp.trajectory, np))
    np.testing.assert_array_equal(t_np, t)
    np.testing.assert_allclose(el_np, el, rtol=0, atol=1e-9)


@pytest.mark.parametrize("key", sorted(config.SENSOR_SECTIONS))
def test_a_sensor_out_over_the_whole_run_leaves_a_free_inertial_run(key):
    """The class of a record with no samples (its outage covers the run): the run goes free
    inertial and is scored, the record's true errors are not known (NaN), never a traceback
    (np.interp of an empty record failed the run)."""
    from navbench.fusion.runner import run_experiment
    from navbench.scoring import series
    from navbench.sensors import registry

    section = config.SENSOR_SECTIONS[key]
    exp = config.load(
        PAPER_BASE,
        ["duration_s=20", "metrics.eval_start_s=0", f"sensors=[{key}]", f"{section}.outages_s=[[0.0, 20.0]]"],
    )
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)
    r = run_experiment(exp, 0, motion, s)
    ser = series.series(exp, r, s)
    assert not r.failure and len(ser["t_s"]) == 20 and np.isfinite(ser["position_error_m"]).all()
    (sensor,) = registry.aiding(exp)
    sampled = {k: v for k, v in sensor.true_errors(s.aiding[key], ser["t_s"]).items() if k != "dvl_scale_factor"}
    assert all(np.isnan(v).all() for v in sampled.values())  # (the DVL's scale factor is a constant: known)
    assert ("nees_17" in ser) == all(
        np.isfinite(ser[k]).all() for k in ser if k.startswith("true_")
    )  # no NEES of unknowns
