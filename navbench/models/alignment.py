"""Coarse alignment of a moored, swinging ship: the inertial-frame analytic method.

Over the window the body turns (the swings), but in the frame of the body at t = 0 (b0, fixed
in inertial space) the integrated specific force V_b0(t) = int C_b^b0 f^b is the same vector as
its counterpart in the frame of the ENU navigation frame at t = 0 (n0), where a site at rest
feels f^n = (0, 0, g) turned by the Earth's rotation: V_n0(t) = int C_n^n0 f^n. Two epochs
(half the window and all of it) fix C_b0^n0 = C_b^n(0) by TRIAD: the first vector gives the
tilt, the second one's small turn by the Earth's rate the heading. The gyro bias eps and the
white gyro noise limit the heading to about sqrt(eps^2 + ARW^2 / T) / (Omega cos L), the
accelerometer bias the tilt to about b / g: the biases' part is linear in them (bias_sensitivity),
so the filter starts with the attitude errors correlated with its IMU bias states.
"""

from __future__ import annotations

import numpy as np

from navbench.lazy_jax import jax, jnp
from navbench.models import error_state
from navbench.models.shapes import AttitudeSigma, BiasSensitivity, Increments, Rotation
from navbench.physics import attitude, earth


def _body_turns(dtheta):
    """C_b^b0 before each increment (N, 3, 3): the gyro increments chained from the identity."""

    def body(q, d):
        return attitude.quat_normalize(attitude.quat_mul(q, attitude.rotvec_to_quat(d))), q

    _, before = jax.lax.scan(body, jnp.array([1.0, 0.0, 0.0, 0.0]), jnp.asarray(dtheta))
    return np.asarray(attitude.quat_to_dcm(before))


def _earth_turns(t_s, lat):
    """C_n^n0 at times t (N, 3, 3): the ENU frame of a site at rest turned by the Earth's rate."""
    w = np.asarray(earth.omega_ie_n(lat))
    axis = w / np.linalg.norm(w)
    a = np.linalg.norm(w) * np.asarray(t_s)[:, None, None]
    k = np.asarray(attitude.skew(axis))
    return np.eye(3) + np.sin(a) * k + (1.0 - np.cos(a)) * (k @ k)


def _triad(r1, r2, b1, b2):
    """The rotation C with r = C b for the first pair exactly and the second pair's plane."""

    def frame(u, v):
        e1 = u / np.linalg.norm(u)
        e2 = np.cross(u, v)
        e2 /= np.linalg.norm(e2)
        return np.column_stack([e1, e2, np.cross(e1, e2)])

    return frame(r1, r2) @ frame(b1, b2).T


def _site_integrals(n: int, dt: float, lat: float, g_mps2: float) -> tuple:
    """V_n0 at the end of the window and at its half: the specific force of a site at rest,
    integrated in the navigation frame at t = 0."""
    f_n0 = _earth_turns((np.arange(n) + 0.5) * dt, lat) @ np.array([0.0, 0.0, g_mps2]) * dt
    v_n0 = np.cumsum(f_n0, axis=0)
    return v_n0[n - 1], v_n0[n // 2 - 1]


def _body_integrals(turns, dtheta, dv) -> tuple:
    """V_b0 at the end of the window and at its half, from the body's turns (_body_turns)."""
    dv_b0 = np.einsum("kij,kj->ki", turns, dv + 0.5 * np.cross(dtheta, dv))  # sculling, first order
    v_b0 = np.cumsum(dv_b0, axis=0)
    return v_b0[len(dv) - 1], v_b0[len(dv) // 2 - 1]


def coarse_attitude(dtheta: Increments, dv: Increments, dt: float, lat: float, g_mps2: float) -> Rotation:
    """C_b^n at the start of the window from the increments of a site at rest.

    V at half the window (the tilt) and at its end (the heading), by TRIAD.

    Parameters
    ----------
    dtheta, dv : (N, 3), rad and m/s
        The gyro and accelerometer increments over the window.
    dt : float, s
        The IMU interval.
    lat : float, rad
    g_mps2 : float, m/s^2
        Gravity at the site.

    Returns
    -------
    (3, 3)
    """
    dtheta, dv = np.asarray(dtheta), np.asarray(dv)
    return _triad(*_site_integrals(len(dv), dt, lat, g_mps2), *_body_integrals(_body_turns(dtheta), dtheta, dv))


_STEPS = (1e-4, 1e-4, 1e-8, 1e-8, 1e-8)  # m/s^2 and rad/s: inside the alignment's linear range


def bias_sensitivity(dtheta: Increments, dv: Increments, dt: float, lat: float, g_mps2: float) -> BiasSensitivity:
    """d phi / d b: how coarse_attitude's error angles (eq. 1) move with constant IMU biases b.

    b: the biases over the window (accelerometer x, y, gyro x, y, z: the filter's IMU states,
    "computed minus true"), by differences of the alignment of the same increments plus b. About
    phi_x, phi_y = the accelerometer biases in n over g and phi_z = -eps_E / (Omega cos L): the
    alignment turns the biases into attitude errors, so the filter's initial attitude errors and IMU
    biases are correlated. The site's integrals are the same for every b, and so are the body's
    turns for an accelerometer bias.

    Parameters
    ----------
    dtheta, dv : (N, 3), rad and m/s
        The gyro and accelerometer increments over the window.
    dt : float, s
        The IMU interval.
    lat : float, rad
    g_mps2 : float, m/s^2
        Gravity at the site.

    Returns
    -------
    (3, 5), rad per (m/s^2) and rad per (rad/s)
    """
    dtheta, dv = np.asarray(dtheta), np.asarray(dv)
    site = _site_integrals(len(dv), dt, lat, g_mps2)
    turns = _body_turns(dtheta)
    c0 = _triad(*site, *_body_integrals(turns, dtheta, dv))
    columns = []
    for k, step in enumerate(_STEPS):
        bias = np.zeros(6)
        bias[[0, 1, 3, 4, 5][k]] = step  # (accel x, y, z, gyro x, y, z)
        biased_dtheta = dtheta + bias[3:] * dt
        biased_turns = _body_turns(biased_dtheta) if bias[3:].any() else turns
        c = _triad(*site, *_body_integrals(biased_turns, biased_dtheta, dv + bias[:3] * dt))
        columns.append(np.asarray(error_state.error_angles(jnp.asarray(c @ c0.T))) / step)
    return np.column_stack(columns)


def noise_sigma_rad(arw_rad_per_sqrt_s: AttitudeSigma, window_s: float, lat: float) -> AttitudeSigma:
    """The 1-sigma errors (phi_x, phi_y, phi_z) of coarse_attitude not made by the biases.

    From the gyros' white noise: the heading's over the Earth's horizontal rate,
    ARW / sqrt(T) / (Omega cos L); the level axes' the random walk of the body's turns, averaged over
    the first half of the window (the TRIAD's first vector), ARW sqrt(T / 6). The accelerometers'
    white noise adds below 1e-6 rad and is left out.

    Parameters
    ----------
    arw_rad_per_sqrt_s : (3,), rad/sqrt(s)
        The gyros' angle random walk.
    window_s : float, s
    lat : float, rad

    Returns
    -------
    (3,), rad
    """
    arw = np.asarray(arw_rad_per_sqrt_s)
    tilt = arw[:2] * np.sqrt(window_s / 6.0)
    return np.array([tilt[0], tilt[1], np.max(arw[:2]) / np.sqrt(window_s) / (earth.OMEGA_IE_RADPS * np.cos(lat))])
