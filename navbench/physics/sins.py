"""Strapdown inertial navigation in ENU with the vertical channel held (docs/model.md).

One step consumes an IMU increment pair (dtheta_k, dv_k) over T = t_k - t_{k-1}:
  attitude  q_b^n <- q(-w_in^n T) ⊗ q_b^n ⊗ q(phi),  phi = dtheta_k + dtheta_{k-1} x dtheta_k / 12   (coning)
  velocity  v^n  <- v^n + (I - [w_in^n T x]/2) C_b^n dv_b + (g^n - (2 w_ie^n + w_en^n) x v^n) T,
            dv_b = dv_k + dtheta_k x dv_k / 2 + (dtheta_{k-1} x dv_k + dv_{k-1} x dtheta_k) / 12  (rotation, sculling)
  position  lat, lon from the mean velocity over the step (eq. 7's kinematics); h and vU held at 0.
The single-sample-plus-previous coning and sculling corrections are those of Savage (1998)
for a linearly varying rate. Pure JAX functions; `propagate` scans a whole record.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from navbench.physics import attitude, earth


class NavState(NamedTuple):
    """SINS solution: q_b^n, ENU velocity (m/s), latitude and longitude (rad), height (m),
    and the previous increments that the coning/sculling corrections need."""

    q: jax.Array
    v: jax.Array
    lat: jax.Array
    lon: jax.Array
    h: jax.Array
    dtheta_prev: jax.Array
    dv_prev: jax.Array


def initial_state(lat, lon, h, v_n, pitch, roll, heading) -> NavState:
    """A SINS state at the given position, ENU velocity and Euler angles.

    Parameters
    ----------
    lat, lon : float, rad
    h : float, m
    v_n : (3,), m/s
        vU is set to 0.
    pitch, roll, heading : float, rad

    Returns
    -------
    NavState
    """
    z = jnp.zeros(3)
    v = jnp.asarray(v_n, dtype=jnp.float64).at[2].set(0.0)
    return NavState(
        attitude.euler_to_quat(pitch, roll, heading), v, jnp.float64(lat), jnp.float64(lon), jnp.float64(h), z, z
    )


def step(s: NavState, dtheta, dv, dt, g0=earth.G0_MPS2) -> NavState:
    """Advance the SINS by one IMU interval.

    Parameters
    ----------
    s : NavState
    dtheta : (3,), rad
    dv : (3,), m/s
    dt : float, s
    g0 : float, m/s^2
        Equatorial normal gravity.

    Returns
    -------
    NavState
    """
    w_ie = earth.omega_ie_n(s.lat)
    w_en = earth.omega_en_n(s.lat, s.h, s.v)
    zeta = (w_ie + w_en) * dt
    phi = dtheta + jnp.cross(s.dtheta_prev, dtheta) / 12.0
    dv_b = dv + 0.5 * jnp.cross(dtheta, dv) + (jnp.cross(s.dtheta_prev, dv) + jnp.cross(s.dv_prev, dtheta)) / 12.0
    c_bn = attitude.quat_to_dcm(s.q)
    dv_sf = c_bn @ dv_b - 0.5 * jnp.cross(zeta, c_bn @ dv_b)
    dv_gc = (earth.gravity_n(s.lat, s.h, g0) - jnp.cross(2.0 * w_ie + w_en, s.v)) * dt
    v = (s.v + dv_sf + dv_gc).at[2].set(0.0)
    v_mid = 0.5 * (s.v + v)
    r_m, _ = earth.radii(s.lat)
    lat = s.lat + v_mid[1] / (r_m + s.h) * dt
    _, r_n = earth.radii(0.5 * (s.lat + lat))
    lon = s.lon + v_mid[0] / ((r_n + s.h) * jnp.cos(0.5 * (s.lat + lat))) * dt
    q = attitude.quat_mul(attitude.rotvec_to_quat(-zeta), attitude.quat_mul(s.q, attitude.rotvec_to_quat(phi)))
    return NavState(attitude.quat_normalize(q), v, lat, lon, s.h, dtheta, dv)


@jax.jit
def propagate(s0: NavState, dtheta, dv, dt, g0=earth.G0_MPS2) -> NavState:
    """Run the SINS over a record of increments.

    Parameters
    ----------
    s0 : NavState
    dtheta : (N, 3), rad
    dv : (N, 3), m/s
    dt : float, s
    g0 : float, m/s^2

    Returns
    -------
    NavState
        The N states after each step, fields with a leading N axis.
    """

    def body(s, inc):
        s = step(s, inc[0], inc[1], dt, g0)
        return s, s

    _, states = jax.lax.scan(body, s0, (dtheta, dv), unroll=4)
    return states
