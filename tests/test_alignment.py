"""Coarse alignment on the swinging mooring (navbench.alignment, alignment: kind coarse): exact
from error-free increments, within its stated sigma from the paper's IMU, and a 10 deg initial
azimuth error gone from the run that aligns (not from the one that does not)."""

import numpy as np
import pytest

from conftest import PAPER_BASE
from navbench import alignment, attitude, config, simulation
from navbench.integration import initial_carry, run_experiment, setup
from navbench.sensors import registry
from navbench.models import error_state as es
from navbench.trajectory import Motion

MOORING = ["duration_s=300", "metrics.eval_start_s=0"]
ERROR_FREE = ["imu.gyro_bias_deg_per_h=[0,0,0]", "imu.arw_deg_per_sqrt_h=[0,0,0]", "imu.accel_bias_g0=[0,0,0]",
              "imu.vrw_g0_per_sqrt_hz=[0,0,0]"]


def _alignment_error_rad(exp, run_index: int) -> np.ndarray:
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, run_index)
    t0 = motion.truth(np.array([0.0]))
    c_bn = alignment.coarse_attitude(s.dtheta_rad, s.dv_mps, 1.0 / exp.imu.rate_hz, float(t0.lat[0]), exp.earth.g0_mps2)
    return np.asarray(es.error_angles(c_bn @ np.asarray(attitude.euler_to_dcm(*t0.euler[0])).T))


def test_error_free_increments_give_the_swinging_ship_s_attitude():
    error = _alignment_error_rad(config.load(PAPER_BASE, MOORING + ERROR_FREE), 0)
    assert np.all(np.abs(error) < np.deg2rad(2e-4)), np.rad2deg(error)  # the first-order sculling term's residual


def test_the_paper_imu_s_alignment_errors_are_within_their_stated_sigma():
    exp = config.load(PAPER_BASE, MOORING + ["monte_carlo_draws=[imu_biases]"])
    errors = np.array([_alignment_error_rad(exp, k) for k in range(12)])
    lat0 = np.deg2rad(exp.trajectory.start_lat_deg)
    sigma = alignment.alignment_sigma_rad(exp.imu_si.gyro_bias_radps, exp.imu_si.arw_rad_per_sqrt_s,
                                          exp.imu_si.accel_bias_mps2, exp.alignment.duration_s, lat0, exp.earth.g0_mps2)
    rms = np.sqrt(np.mean(errors**2, axis=0))
    assert np.all(rms < 2.0 * sigma) and rms[2] > 0.2 * sigma[2], (np.rad2deg(rms), np.rad2deg(sigma))
    assert np.deg2rad(0.05) < sigma[2] < np.deg2rad(0.2)  # about 0.11 deg of heading with the paper's gyros


def test_a_10_deg_azimuth_error_is_aligned_away_on_the_mooring():
    exp = config.load(PAPER_BASE, MOORING + ["sensors=[dvl]", "initial_errors.phi_z_deg=10", "initial_errors.lat_deg=0",
                                             "initial_errors.lon_deg=0"])
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)
    heading_error = {}
    for kind in ("none", "coarse"):
        e = exp.model_copy(update={"alignment": exp.alignment.model_copy(update={"kind": kind})})
        r = run_experiment(e, 0, motion, s)
        q = [initial_carry(e, motion, setup(e, registry.aiding(e)), 0, s).nav.q, r.records["q"][-1]]
        c_nb = np.swapaxes(np.asarray(attitude.euler_to_dcm(*motion.truth(np.array([0.0, r.t_record_s[-1]])).euler.T)), -1, -2)
        phi = es.error_angles(np.asarray(attitude.quat_to_dcm(np.asarray(q))) @ c_nb)
        heading_error[kind] = np.abs(np.rad2deg(np.asarray(phi)[:, 2]))  # at the start, at the end of the mooring
    assert heading_error["none"][0] == pytest.approx(10.0) and np.all(heading_error["coarse"] < 0.5), heading_error


def test_alignment_needs_the_ship_at_rest():
    with pytest.raises(config.ConfigError, match=r"alignment\.duration_s: the ship must be at rest over it, but "
                                                 r"trajectory\.segments\.1 accelerates from 300\.0 s \(got 400\.0 s\)"):
        config.load(PAPER_BASE, ["alignment.kind=coarse", "alignment.duration_s=400"])
    with pytest.raises(config.ConfigError, match=r"alignment\.duration_s: must be within the run"):
        config.load(PAPER_BASE, MOORING[:1] + ["metrics.eval_start_s=0", "alignment.kind=coarse", "alignment.duration_s=350"])
