"""Physics oracles of the truth, the ideal IMU and the SINS (issue: foundation)."""

import numpy as np
import pytest

from navbench import config
from navbench.physics import attitude, earth, sins
from navbench.physics.trajectory import Motion
from navbench.sensors.imu import ideal_increments


def _still(base_raw, duration_s, pitch_deg=2.0, roll_deg=-3.0, heading_deg=30.0):
    """The paper's base config made stationary: no swing, no acceleration."""
    raw = base_raw
    raw["duration_s"] = duration_s
    raw["metrics"] = {"eval_start_s": 0.0}
    for axis, mean in (("pitch", pitch_deg), ("roll", roll_deg), ("heading", heading_deg)):
        raw["trajectory"][axis] = {"amplitude_deg": 0.0, "period_s": 10.0, "mean_deg": mean}
    raw["trajectory"]["segments"] = [{"start_s": 0.0, "end_s": duration_s}]
    return config.validate(raw, "base.yaml")


def test_stationary_imu_senses_earth_rate_and_gravity(base_raw):
    exp = _still(base_raw, 10.0)
    motion = Motion(exp.trajectory)
    t, dtheta, dv = ideal_increments(motion, 100.0, 10.0, exp.earth.g0_mps2)
    lat = np.deg2rad(exp.trajectory.start_lat_deg)
    c_nb = np.asarray(attitude.euler_to_dcm(*np.deg2rad([2.0, -3.0, 30.0]))).T
    gyro = c_nb @ np.asarray(earth.omega_ie_n(lat))
    accel = -c_nb @ np.asarray(earth.gravity_n(lat, 0.0, exp.earth.g0_mps2))
    np.testing.assert_allclose(dtheta / 0.01, np.broadcast_to(gyro, dtheta.shape), rtol=1e-12, atol=0)
    np.testing.assert_allclose(dv / 0.01, np.broadcast_to(accel, dv.shape), rtol=1e-12, atol=0)


def test_truth_follows_table1_and_swings(base_raw):
    exp = config.validate(base_raw, "base.yaml")
    truth = Motion(exp.trajectory).truth(np.array([0.0, 300.0, 620.0, 2.0, 10800.0]))
    np.testing.assert_allclose(truth.v_n[2], [0.025 * 320, 0.035 * 320, 0.0], atol=1e-12)
    np.testing.assert_allclose(truth.v_n[-1], [11.0, 7.6, 0.0], atol=1e-9)
    np.testing.assert_allclose(
        truth.euler[3], np.deg2rad([5 * np.sin(np.pi / 2), 3 * np.sin(2 * np.pi / 3), 8 * np.sin(0.4 * np.pi) + 30])
    )
    # position: lat' = vN / R_M integrates the north velocity; check the mooring stays put
    assert truth.lat[1] == pytest.approx(np.deg2rad(45.7796), abs=1e-15)


def test_truth_position_interpolation_matches_ode_solution(base_raw):
    """Hermite interpolation between knots against a direct fine integration of eq. (7)'s kinematics."""
    from scipy.integrate import solve_ivp

    exp = config.validate(base_raw, "base.yaml")
    motion = Motion(exp.trajectory)
    t = np.linspace(1000.0, 1700.0, 7001)

    def rhs(tt, y):
        v = motion.truth(np.array([tt])).v_n[0]
        r_m, r_n = (float(r) for r in earth.radii(y[0]))
        return [v[1] / r_m, v[0] / (r_n * np.cos(y[0]))]

    y0 = motion.truth(np.array([1000.0]))
    ref = solve_ivp(
        rhs, (1000.0, 1700.0), [y0.lat[0], y0.lon[0]], t_eval=t, rtol=1e-13, atol=1e-16, method="DOP853", max_step=5.0
    )
    truth = motion.truth(t)
    dn, de = earth.north_east_error_m(truth.lat, truth.lon, ref.y[0], ref.y[1])
    assert np.max(np.hypot(dn, de)) < 1e-3


@pytest.mark.slow
def test_error_free_round_trip_over_the_paper_run(base_raw):
    """Error-free increments through the SINS reproduce the 10,800 s truth (1 m, 1e-3 m/s)."""
    exp = config.validate(base_raw, "base.yaml")
    motion = Motion(exp.trajectory)
    t, dtheta, dv = ideal_increments(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)
    t0 = motion.truth(np.array([0.0]))
    s0 = sins.initial_state(t0.lat[0], t0.lon[0], 0.0, t0.v_n[0], *t0.euler[0])
    states = sins.propagate(s0, dtheta, dv, 1.0 / exp.imu.rate_hz, exp.earth.g0_mps2)
    truth = motion.truth(t)
    dn, de = earth.north_east_error_m(states.lat, states.lon, truth.lat, truth.lon)
    horizontal = np.hypot(dn, de)
    velocity = np.abs(np.asarray(states.v) - truth.v_n).max(axis=1)
    euler = np.stack(attitude.dcm_to_euler(attitude.quat_to_dcm(states.q)), -1)
    att = np.abs(np.mod(euler - truth.euler + np.pi, 2 * np.pi) - np.pi).max()
    print(
        f"round trip: max horizontal {horizontal.max():.3f} m, max velocity {velocity.max():.2e} m/s, "
        f"max attitude {att:.2e} rad"
    )
    assert horizontal.max() < 1.0
    assert velocity.max() < 1e-3
    assert att < 1e-6


@pytest.mark.slow
def test_schuler_oscillation(base_raw):
    """A 0.1 m/s north velocity error on a still vehicle: north error of period 84.4 min,
    amplitude v0 / w_s with w_s = sqrt(g / R)."""
    duration, rate, v0 = 10800.0, 20.0, 0.1
    exp = _still(base_raw, duration, pitch_deg=0.0, roll_deg=0.0, heading_deg=0.0)
    motion = Motion(exp.trajectory)
    t, dtheta, dv = ideal_increments(motion, rate, duration, exp.earth.g0_mps2)
    lat = np.deg2rad(exp.trajectory.start_lat_deg)
    s0 = sins.initial_state(lat, np.deg2rad(exp.trajectory.start_lon_deg), 0.0, [0.0, v0, 0.0], 0.0, 0.0, 0.0)
    states = sins.propagate(s0, dtheta, dv, 1.0 / rate, exp.earth.g0_mps2)
    north, east = earth.north_east_error_m(states.lat, states.lon, lat, np.deg2rad(exp.trajectory.start_lon_deg))
    north = np.asarray(north)
    # downward zero crossings of the north error mark whole Schuler periods
    down = np.nonzero((north[:-1] > 0) & (north[1:] <= 0))[0]
    crossings = t[down] + north[down] / (north[down] - north[down + 1]) / rate
    period_min = (crossings[1] - crossings[0]) / 60.0
    r_m, r_n = (float(r) for r in earth.radii(lat))
    w_s = np.sqrt(float(earth.gravity(lat, 0.0, exp.earth.g0_mps2)) / np.sqrt(r_m * r_n))
    full = t < 2 * np.pi / w_s
    amplitude = np.max(np.hypot(north, np.asarray(east))[full])
    print(f"Schuler: period {period_min:.2f} min, amplitude {amplitude:.2f} m (v0/w_s = {v0 / w_s:.2f} m)")
    assert period_min == pytest.approx(84.4, abs=0.5)
    assert amplitude == pytest.approx(v0 / w_s, rel=0.05)
