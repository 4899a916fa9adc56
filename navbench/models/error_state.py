"""The 17-state nonlinear SINS/BD/DVL error model of the paper's section 3.1 (eqs. 1-13, 16).

State order (docs/model.md), errors "computed minus true":
    0 dlat, 1 dlon (rad) | 2 dvE, 3 dvN (m/s) | 4-6 phi_x, phi_y, phi_z (rad, eq. 1)
    7-8 accelerometer biases x, y (m/s^2) | 9-11 gyro drifts x, y, z (rad/s)
    12 clock bias (m) | 13 clock drift (m/s) | 14 DVL velocity drift dVd (m/s)
    15 DVL drift-angle error dDelta (rad) | 16 DVL scale factor error dC.

The error dynamics are nonlinear in every term: the attitude error of eq. (2) through C_n^n'
(eq. 1) and C_w (eq. 3), the velocity error of eq. (5), and the position error and
delta-omega_in^n taken as exact differences between the computed and the corrected
navigation state (eq. 7 is their first-order form). delta-g is neglected as in eq. (5).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from navbench.models.shapes import Dcm, Dcms, ErrorCov, ErrorState, ErrorStates, Scalars, Vector3, Vectors3
from navbench.physics import earth

STATE_NAMES = (
    "dlat_rad",
    "dlon_rad",
    "dvE_mps",
    "dvN_mps",
    "phi_x_rad",
    "phi_y_rad",
    "phi_z_rad",
    "accel_bias_x_mps2",
    "accel_bias_y_mps2",
    "gyro_drift_x_radps",
    "gyro_drift_y_radps",
    "gyro_drift_z_radps",
    "clock_bias_m",
    "clock_drift_mps",
    "dvl_velocity_drift_mps",
    "dvl_drift_angle_rad",
    "dvl_scale_factor",
)
N = len(STATE_NAMES)
DLAT, DLON, DVE, DVN = 0, 1, 2, 3
CLOCK_BIAS, CLOCK_DRIFT, DVL_VELOCITY, DVL_ANGLE, DVL_SCALE = 12, 13, 14, 15, 16
POS, VEL, ATT = slice(DLAT, DLON + 1), slice(DVE, DVN + 1), slice(4, 7)
ACC, GYRO, CLOCK, DVL = (
    slice(7, 9),
    slice(9, 12),
    slice(CLOCK_BIAS, CLOCK_DRIFT + 1),
    slice(DVL_VELOCITY, DVL_SCALE + 1),
)
NAV = slice(0, 7)
FED_BACK = slice(0, 12)  # corrected into the SINS in closed loop: position, velocity, attitude, IMU biases


class Nominal(NamedTuple):
    """The computed SINS solution over one filter step, about which the error model is written:
    position (rad, m), ENU velocity (m/s), C_b^n' and the mean specific force in n' (m/s^2)."""

    lat: jax.Array
    lon: jax.Array
    h: jax.Array
    v: jax.Array
    c_bn: jax.Array
    f_n: jax.Array


class Params(NamedTuple):
    """Correlation times (s) of the Gauss-Markov states (eqs. 8 and 13)."""

    clock_tau_s: float
    dvl_velocity_tau_s: float
    dvl_angle_tau_s: float


def corrected(x: ErrorStates, lat: Scalars, lon: Scalars, v: Vectors3) -> tuple[Scalars, Scalars, Vectors3]:
    """The navigation state corrected by the error states, "computed minus true".

    The estimate is lat - dlat, lon - dlon, v - [dvE, dvN, 0] (the vertical channel is held).

    Parameters
    ----------
    x : (..., 17)
        The error states (at least the first 4).
    lat, lon : (...), rad
    v : (..., 3), m/s
        ENU velocity.

    Returns
    -------
    lat, lon : (...), rad
    v : (..., 3), m/s
    """
    dv = jnp.stack([x[..., DVE], x[..., DVN], jnp.zeros_like(x[..., DVE])], -1)
    return lat - x[..., DLAT], lon - x[..., DLON], v - dv


def corrected_attitude(x: ErrorState, c_bn: Dcm | Vector3) -> Dcm | Vector3:
    """C_b^n of the corrected attitude: C_n'^n C_b^n' with C_n^n' of the error angles (eq. 1).

    Parameters
    ----------
    x : (17,)
    c_bn : (3, 3) or (3,)
        C_b^n', or a body vector resolved in n' (then the result is that vector in n).

    Returns
    -------
    (3, 3) or (3,)
    """
    return error_dcm(x[ATT]).T @ c_bn


def error_dcm(phi: Vector3) -> Dcm:
    """C_n^n' of the Euler error angles, n -> n' by phi_z, phi_x, phi_y in turn (eq. 1).

    Parameters
    ----------
    phi : (3,), rad

    Returns
    -------
    (3, 3)
    """
    sx, cx = jnp.sin(phi[0]), jnp.cos(phi[0])
    sy, cy = jnp.sin(phi[1]), jnp.cos(phi[1])
    sz, cz = jnp.sin(phi[2]), jnp.cos(phi[2])
    return jnp.array(
        [
            [cy * cz - sy * sx * sz, cy * sz + sy * sx * cz, -sy * cx],
            [-cx * sz, cx * cz, sx],
            [sy * cz + cy * sx * sz, sy * sz - cy * sx * cz, cy * cx],
        ]
    )


def error_angles(c_nn: Dcms) -> Vectors3:
    """The Euler error angles phi of a C_n^n' (inverse of eq. 1).

    Parameters
    ----------
    c_nn : (..., 3, 3)

    Returns
    -------
    (..., 3), rad
    """
    return jnp.stack(
        [
            jnp.arcsin(jnp.clip(c_nn[..., 1, 2], -1.0, 1.0)),
            jnp.arctan2(-c_nn[..., 0, 2], c_nn[..., 2, 2]),
            jnp.arctan2(-c_nn[..., 1, 0], c_nn[..., 1, 1]),
        ],
        -1,
    )


def c_omega_inv(phi: Vector3) -> Dcm:
    """C_w^-1 of eq. (3), in closed form (det C_w = cos phi_x).

    Parameters
    ----------
    phi : (3,), rad

    Returns
    -------
    (3, 3)
    """
    sx, cx = jnp.sin(phi[0]), jnp.cos(phi[0])
    sy, cy = jnp.sin(phi[1]), jnp.cos(phi[1])
    return jnp.array([[cy * cx, 0.0, sy * cx], [sx * sy, cx, -sx * cy], [-sy, 0.0, cy]]) / cx


def _rates(lat, h, v):
    w_ie = earth.omega_ie_n(lat)
    return w_ie, earth.omega_en_n(lat, h, v)


def derivative(x: ErrorState, nom: Nominal, p: Params) -> ErrorState:
    """dX/dt = f(X) of eq. (16) without its noise: eqs. (2), (5), (6), (7) exact, (8), (13).

    Parameters
    ----------
    x : (17,)
    nom : Nominal
        The SINS solution about which the model is written.
    p : Params

    Returns
    -------
    (17,), state units per s
    """
    phi = x[ATT]
    lat_t, _, v_t = corrected(x, nom.lat, nom.lon, nom.v)  # the corrected (true) navigation state
    dv = jnp.concatenate([x[VEL], jnp.zeros(1)])
    w_ie_c, w_en_c = _rates(nom.lat, nom.h, nom.v)
    w_ie_t, w_en_t = _rates(lat_t, nom.h, v_t)
    c_nn = error_dcm(phi)
    c_bn_t = c_nn.T @ nom.c_bn  # C_b^n = C_n'^n C_b^n' (the paper prints C_n^n' C_b^n')
    # eq. (2): attitude error
    w_in_c = w_ie_c + w_en_c
    dw_in = w_in_c - (w_ie_t + w_en_t)
    phi_dot = c_omega_inv(phi) @ ((jnp.eye(3) - c_nn) @ w_in_c + c_nn @ dw_in - nom.c_bn @ x[GYRO])
    # eq. (5): velocity error
    acc_bias = jnp.concatenate([x[ACC], jnp.zeros(1)])
    dv_dot = (
        nom.f_n
        - c_nn.T @ nom.f_n
        + c_bn_t @ acc_bias
        - jnp.cross(2.0 * (w_ie_c - w_ie_t) + (w_en_c - w_en_t), v_t)
        - jnp.cross(2.0 * w_ie_c + w_en_c, dv)
    )
    # eq. (7), exact: lat' = vN / (R_M + h), lon' = vE / ((R_N + h) cos lat)
    r_m_c, r_n_c = earth.radii(nom.lat)
    r_m_t, r_n_t = earth.radii(lat_t)
    dlat_dot = nom.v[1] / (r_m_c + nom.h) - v_t[1] / (r_m_t + nom.h)
    dlon_dot = nom.v[0] / ((r_n_c + nom.h) * jnp.cos(nom.lat)) - v_t[0] / ((r_n_t + nom.h) * jnp.cos(lat_t))
    zeros = jnp.zeros(5)  # eq. (6): random constants
    clock = jnp.array([x[CLOCK_DRIFT], -x[CLOCK_DRIFT] / p.clock_tau_s])  # eq. (8), docs/model.md reading
    dvl = jnp.array([-x[DVL_VELOCITY] / p.dvl_velocity_tau_s, -x[DVL_ANGLE] / p.dvl_angle_tau_s, 0.0])  # eq. (13)
    return jnp.concatenate([jnp.array([dlat_dot, dlon_dot]), dv_dot[:2], phi_dot, zeros, clock, dvl])


def transition(x: ErrorState, nom0: Nominal, nom1: Nominal, p: Params, dt: float) -> ErrorState:
    """X_k = f(X_{k-1}) over one filter step dt by Heun's method.

    Second order: the error dynamics' fastest time constant, the Schuler period, is 5,000 s
    against a step of 0.05-0.5 s.

    Parameters
    ----------
    x : (17,)
    nom0, nom1 : Nominal
        The SINS solution at the start and the end of the step.
    p : Params
    dt : float, s

    Returns
    -------
    (17,)
    """
    k1 = derivative(x, nom0, p)
    k2 = derivative(x + dt * k1, nom1, p)
    return x + 0.5 * dt * (k1 + k2)


class NoiseDensities(NamedTuple):
    """White-noise power spectral densities of the paper's W vector (eq. 16)."""

    accel_m2ps3: jax.Array  # (3,) per body axis: VRW^2
    gyro_rad2ps: jax.Array  # (3,) per body axis: ARW^2
    clock_drift_m2ps3: float
    dvl_velocity_m2ps3: float
    dvl_angle_rad2ps: float


def process_noise(x: ErrorState, nom: Nominal, q: NoiseDensities, dt: float) -> ErrorCov:
    """Q_k = G Q_c G^T dt of eq. (16)'s W.

    The accelerometer noise enters eq. (5) through C_b^n and the gyro noise eq. (2) through
    C_w^-1 C_b^n' (both at the current estimate).

    Parameters
    ----------
    x : (17,)
    nom : Nominal
        The SINS solution about which the model is written.
    q : NoiseDensities
    dt : float, s

    Returns
    -------
    (17, 17), state units squared
    """
    c_bn_t = corrected_attitude(x, nom.c_bn)
    g_att = c_omega_inv(x[ATT]) @ nom.c_bn
    qd = jnp.zeros((N, N))
    qd = qd.at[VEL, VEL].set((c_bn_t[:2] * q.accel_m2ps3) @ c_bn_t[:2].T)
    qd = qd.at[ATT, ATT].set((g_att * q.gyro_rad2ps) @ g_att.T)
    qd = (
        qd.at[CLOCK_DRIFT, CLOCK_DRIFT]
        .set(q.clock_drift_m2ps3)
        .at[DVL_VELOCITY, DVL_VELOCITY]
        .set(q.dvl_velocity_m2ps3)
        .at[DVL_ANGLE, DVL_ANGLE]
        .set(q.dvl_angle_rad2ps)
    )
    return qd * dt
