"""Coarse alignment on the swinging mooring (navbench.models.alignment, alignment: kind coarse): exact
from error-free increments, its error the IMU biases' J b plus the gyro noise's part, the filters'
P0 correlating the two, and a 10 deg initial azimuth error gone from the run that aligns (not from
the one that does not)."""

import numpy as np
import pytest

from helpers import PAPER_BASE
from navbench import config
from navbench.fusion.runner import initial_carry, initial_covariance, initial_sigma, run_experiment, setup
from navbench.models import alignment
from navbench.models import error_state as es
from navbench.physics import attitude, earth
from navbench.physics.trajectory import Motion
from navbench.sensors import registry, simulation

MOORING = ["duration_s=300", "metrics.eval_start_s=0"]
ERROR_FREE = [
    "imu.gyro_bias_deg_per_h=[0,0,0]",
    "imu.arw_deg_per_sqrt_h=[0,0,0]",
    "imu.accel_bias_g0=[0,0,0]",
    "imu.vrw_g0_per_sqrt_hz=[0,0,0]",
]


def _alignment(exp, run_index: int):
    """The alignment's error angles (computed minus true), its bias_sensitivity J, the run's true
    IMU biases (accelerometer x, y, gyro x, y, z) and the aligned C_b^n."""
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, run_index)
    t0 = motion.truth(np.array([0.0]))
    window = (s.dtheta_rad, s.dv_mps, 1.0 / exp.imu.rate_hz, float(t0.lat[0]), exp.earth.g0_mps2)
    c_bn = alignment.coarse_attitude(*window)
    error = np.asarray(es.error_angles(c_bn @ np.asarray(attitude.euler_to_dcm(*t0.euler[0])).T))
    biases = np.concatenate([s.imu_si.accel_bias_mps2[:2], s.imu_si.gyro_bias_radps])
    return error, alignment.bias_sensitivity(*window), biases, c_bn


def test_error_free_increments_give_the_swinging_ship_s_attitude():
    error, *_ = _alignment(config.load(PAPER_BASE, MOORING + ERROR_FREE), 0)
    assert np.all(np.abs(error) < np.deg2rad(2e-4)), np.rad2deg(error)  # the first-order sculling term's residual


def test_the_alignment_error_is_the_biases_through_its_sensitivity_plus_the_gyro_noise():
    """phi = J b + the white noise's part (initial_covariance's model). With biases alone the
    error is J b; J is the textbook one: tilt = the accelerometer biases in n over g, heading =
    -eps_E / (Omega cos L); over 12 drawn IMUs with their noise, what J b leaves is within the
    stated noise sigma."""
    biased = ["imu.gyro_bias_deg_per_h=[0.02,-0.03,0.05]", "imu.accel_bias_g0=[2.0e-4,-1.0e-4,0]"]
    exp = config.load(PAPER_BASE, MOORING + ERROR_FREE[1:2] + ERROR_FREE[3:] + biased)
    error, j, b, c_bn = _alignment(exp, 0)
    np.testing.assert_allclose(error, j @ b, rtol=0.02, atol=np.deg2rad(2e-4))
    lat0 = np.deg2rad(exp.trajectory.start_lat_deg)
    g = exp.earth.g0_mps2
    rate = earth.OMEGA_IE_RADPS * np.cos(lat0)  # to 5 % of their scale: the body swings over the window
    np.testing.assert_allclose(j[0, :2], -c_bn[1, :2] / g, atol=0.05 / g)  # phi_x = -b_N / g
    np.testing.assert_allclose(j[1, :2], c_bn[0, :2] / g, atol=0.05 / g)  # phi_y = b_E / g
    np.testing.assert_allclose(j[2, 2:4], -c_bn[0, :2] / rate, atol=0.05 / rate)  # phi_z = -eps_E / (Omega cos L)

    exp = config.load(PAPER_BASE, MOORING + ["monte_carlo_draws=[imu_biases]"])
    noise = alignment.noise_sigma_rad(exp.imu_si.arw_rad_per_sqrt_s, exp.alignment.duration_s, lat0)
    rest = np.array([e - j @ b for e, j, b, _ in (_alignment(exp, k) for k in range(12))])
    rms = np.sqrt(np.mean(rest**2, axis=0))
    assert np.all((0.5 * noise < rms) & (rms < 1.5 * noise)), (rms, noise)
    assert np.deg2rad(0.05) < noise[2] < np.deg2rad(0.15)  # about 0.1 deg of heading from the paper's gyros' noise


def test_aligned_the_filters_start_with_the_attitude_correlated_with_the_imu_biases():
    """P0 = diag(initial_sigma^2) plus the alignment's J b: P_phi,b = J P_bb, P_phi,phi += J P_bb J^T,
    symmetric and positive definite; heading and the east gyro drift anti-correlated; unaligned, diagonal."""
    exp = config.load(PAPER_BASE, MOORING + ["alignment.kind=coarse"])
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)
    lat0 = float(motion.truth(np.array([0.0])).lat[0])
    p = initial_covariance(exp, s, lat0, lat0)
    j = alignment.bias_sensitivity(s.dtheta_rad[:30_000], s.dv_mps[:30_000], 0.01, lat0, exp.earth.g0_mps2)
    biases = slice(es.ACC.start, es.GYRO.stop)
    np.testing.assert_allclose(p[es.ATT, biases], j @ p[biases, biases], rtol=1e-12)
    np.testing.assert_allclose(p, p.T, rtol=0, atol=0)
    assert np.all(np.linalg.eigvalsh(p) > 0)
    sigma = initial_sigma(exp, lat0)
    np.testing.assert_allclose(
        np.diag(p)[es.ATT], sigma[es.ATT] ** 2 + np.diag(j @ p[biases, biases] @ j.T), rtol=1e-12
    )
    c_bn = alignment.coarse_attitude(s.dtheta_rad[:30_000], s.dv_mps[:30_000], 0.01, lat0, exp.earth.g0_mps2)
    east_gyro = c_bn[0, :2] / np.linalg.norm(c_bn[0, :2])  # the body x/y gyros' share of the east axis
    rho = (east_gyro @ p[6, 9:11]) / np.sqrt(p[6, 6] * (east_gyro @ p[9:11, 9:11] @ east_gyro))
    assert -0.7 < rho < -0.3  # the bias's share of the heading's variance: about a quarter
    unaligned = config.load(PAPER_BASE, MOORING)
    np.testing.assert_array_equal(
        initial_covariance(unaligned, s, lat0, lat0), np.diag(initial_sigma(unaligned, lat0) ** 2)
    )


def test_a_10_deg_azimuth_error_is_aligned_away_on_the_mooring():
    exp = config.load(
        PAPER_BASE,
        MOORING
        + ["sensors=[dvl]", "initial_errors.phi_z_deg=10", "initial_errors.lat_deg=0", "initial_errors.lon_deg=0"],
    )
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)
    heading_error = {}
    for kind in ("none", "coarse"):
        e = exp.model_copy(update={"alignment": exp.alignment.model_copy(update={"kind": kind})})
        r = run_experiment(e, 0, motion, s)
        q = [initial_carry(e, motion, setup(e, registry.aiding(e)), 0, s).nav.q, r.records["q"][-1]]
        c_nb = np.swapaxes(
            np.asarray(attitude.euler_to_dcm(*motion.truth(np.array([0.0, r.t_record_s[-1]])).euler.T)), -1, -2
        )
        phi = es.error_angles(np.asarray(attitude.quat_to_dcm(np.asarray(q))) @ c_nb)
        heading_error[kind] = np.abs(np.rad2deg(np.asarray(phi)[:, 2]))  # at the start, at the end of the mooring
    assert heading_error["none"][0] == pytest.approx(10.0) and np.all(heading_error["coarse"] < 0.5), heading_error


def test_alignment_needs_the_ship_at_rest():
    with pytest.raises(
        config.ConfigError,
        match=r"alignment\.duration_s: the ship must be at rest over it, but "
        r"trajectory\.segments\.1 accelerates from 300\.0 s \(got 400\.0 s\)",
    ):
        config.load(PAPER_BASE, ["alignment.kind=coarse", "alignment.duration_s=400"])
    with pytest.raises(config.ConfigError, match=r"alignment\.duration_s: must be within the run"):
        config.load(
            PAPER_BASE, MOORING[:1] + ["metrics.eval_start_s=0", "alignment.kind=coarse", "alignment.duration_s=350"]
        )
