"""What a Doppler velocity log reads of a velocity over ground (paper eq. 9), in numpy: its speed
and drift angle from the heading, with the white across-track noise added and the velocity of a
mount at a lever arm from the IMU. navbench.sensors.dvl simulates the DVL's record with them."""

from __future__ import annotations

import numpy as np

from navbench.physics import attitude, earth


def truth_speed_drift_angle(v_n, heading, min_speed_mps: float = 1e-6):
    """Speed over ground and drift angle from ENU velocities and headings.

    Parameters
    ----------
    v_n : (N, 3), m/s
    heading : (N,), rad
    min_speed_mps : float, m/s
        Below it the drift angle is 0.

    Returns
    -------
    speed : (N,), m/s
    drift_angle : (N,), rad
        In (-pi, pi].
    """
    v_n, heading = np.asarray(v_n), np.asarray(heading)
    speed = np.hypot(v_n[..., 0], v_n[..., 1])
    course = np.arctan2(v_n[..., 0], v_n[..., 1])
    delta = -np.mod(-(course - heading) + np.pi, 2.0 * np.pi) + np.pi  # (-pi, pi]
    return speed, np.where(speed < min_speed_mps, 0.0, delta)


def lever_arm_velocity_n(motion, t, arm) -> np.ndarray:
    """C_b^n (w_eb^b x l): the velocity over ground of the point `arm` less the IMU's, along the truth.

    Parameters
    ----------
    motion : navbench.physics.trajectory.Motion
    t : (N,), s
    arm : (3,), m
        RFU body axes, from the IMU.

    Returns
    -------
    (N, 3), m/s
        ENU.
    """
    from navbench.sensors.imu import body_rates

    lat, _, _, _, euler, _ = (np.asarray(x) for x in motion.state_at(t))
    c_bn = np.asarray(attitude.euler_to_dcm(euler[:, 0], euler[:, 1], euler[:, 2]))
    w_eb = np.asarray(body_rates(motion, t)[0]) - np.einsum("nji,nj->ni", c_bn, np.asarray(earth.omega_ie_n(lat)))
    return np.einsum("nij,nj->ni", c_bn, np.cross(w_eb, np.asarray(arm, dtype=float)))


def with_lever_arm(speed, angle, heading, lever_n):
    """The speed and drift angle of a DVL reading plus the lever arm's velocity.

    truth_speed_drift_angle of the velocity `speed` along `angle` (from `heading`) plus lever_n,
    with no speed below which the angle is 0.

    Parameters
    ----------
    speed : (N,), m/s
    angle : (N,), rad
    heading : (N,), rad
    lever_n : (N, 3), m/s
        The mount's ENU velocity (lever_arm_velocity_n).

    Returns
    -------
    speed : (N,), m/s
    drift_angle : (N,), rad
    """
    course = heading + angle
    v_n = np.column_stack([speed * np.sin(course), speed * np.cos(course)]) + lever_n[:, :2]
    return truth_speed_drift_angle(v_n, heading, 0.0)


def with_across_track(speed, angle, across):
    """The signed speed and the angle of a DVL reading plus a velocity across it.

    Parameters
    ----------
    speed : (N,), m/s
    angle : (N,), rad
    across : (N,), m/s
        The white across-track noise, at angle + 90 deg.

    Returns
    -------
    speed : (N,), m/s
    drift_angle : (N,), rad
    """
    at_rest = speed == 0.0
    offset = np.where(at_rest, np.copysign(np.pi / 2, across), np.arctan(across / np.where(at_rest, 1.0, speed)))
    return np.copysign(np.hypot(speed, across), np.where(at_rest, 1.0, speed)), angle + offset
