"""GNSS geometry: circular satellite orbits, ECEF positions, light time, Sagnac, elevation.

Satellites (config `beidou.satellites`) are circular orbits in an inertial frame i that
coincides with ECEF at t = 0; a GEO is the orbit of radius R_GEO = (mu / omega_ie^2)^(1/3) in
the equator turning at omega_ie, i.e. fixed in ECEF. ECEF = R3(omega_ie t) i, with
R3(a) = [[cos a, sin a, 0], [-sin a, cos a, 0], [0, 0, 1]].

Geometric range at reception time t (ECEF receiver position r):
    rho = | R3(omega_ie tau) r_sat(t - tau) - r |,   tau = rho / c,
solved by fixed-point iteration (the light time; the rotation is the Sagnac term of the
Earth turning while the signal travels). Range rate is the exact time derivative of that
function for a receiver moving at v (forward-mode differentiation), i.e. the line-of-sight
projection of the relative velocity with the light-time and Earth-rotation terms.

Everything here is pure JAX and jit-able, so that the simulator (navbench.sensors.beidou)
makes its data with the same functions that the filters call inside their measurement models
(navbench.models.measurements) and differentiate; the orbits and the elevation also compute
with numpy (xp=np: the elevation-mask check of navbench.sensors.visibility, without JAX).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from navbench.lazy_jax import jax, jit, jnp
from navbench.physics import earth

MU_M3PS2 = 3.986004418e14  # CGCS2000 / WGS-84 gravitational constant
R_GEO_M = (MU_M3PS2 / earth.OMEGA_IE_RADPS**2) ** (1.0 / 3.0)
LIGHT_TIME_ITERATIONS = 3  # from tau = 0; each divides the error by c / |v_rel| > 7e4: 2e-8 m after 2, rounding after 3


class Constellation(NamedTuple):
    """Circular orbits, arrays of shape (S,): radius (m), inclination, RAAN at t = 0, argument
    of latitude at t = 0 (rad), angular rate (rad/s). A pytree: pass it to jitted functions."""

    radius_m: jax.Array
    inclination_rad: jax.Array
    raan_rad: jax.Array
    arg_lat_rad: jax.Array
    rate_radps: jax.Array


def constellation(cfg, xp=jnp) -> Constellation:
    """The satellites of the Beidou config section, in config order.

    Parameters
    ----------
    cfg : navbench.config.Beidou
        Or anything with a `satellites` list of the same fields.
    xp : module
        The array namespace (jax.numpy, or numpy without JAX).

    Returns
    -------
    Constellation
        Arrays (S,).
    """
    rows = []
    for s in cfg.satellites:
        if s.geo_lon_deg is not None:
            rows.append((R_GEO_M, 0.0, np.deg2rad(s.geo_lon_deg), 0.0, earth.OMEGA_IE_RADPS))
        else:
            rows.append(
                (
                    s.radius_m,
                    np.deg2rad(s.inclination_deg),
                    np.deg2rad(s.raan_deg),
                    np.deg2rad(s.arg_lat_deg),
                    np.sqrt(MU_M3PS2 / s.radius_m**3),
                )
            )
    return Constellation(*(xp.asarray(c, dtype=xp.float64) for c in zip(*rows)))


def _rot3(a, v, xp=jnp):
    """R3(a) v over the last axis of v (a broadcasts against v[..., 0])."""
    c, s = xp.cos(a), xp.sin(a)
    return xp.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1], v[..., 2]], -1)


@jit
def satellite_ecef(const: Constellation, t):
    """ECEF positions and velocities of every satellite at times t.

    Parameters
    ----------
    const : Constellation
        S satellites.
    t : (...), s

    Returns
    -------
    pos : (..., S, 3), m
    vel : (..., S, 3), m/s
    """
    return _orbit(const, jnp.asarray(t, dtype=jnp.float64)[..., None])


def _orbit(const, t, xp=jnp):
    """ECEF position and velocity of satellite j at time t[..., j] (t broadcasts against (S,))."""
    u = const.arg_lat_rad + const.rate_radps * t
    cu, su = xp.cos(u), xp.sin(u)
    co, so = xp.cos(const.raan_rad), xp.sin(const.raan_rad)
    ci, si = xp.cos(const.inclination_rad), xp.sin(const.inclination_rad)
    r, n = const.radius_m, const.rate_radps
    pos_i = r[..., None] * xp.stack([co * cu - so * su * ci, so * cu + co * su * ci, su * si], -1)
    vel_i = (r * n)[..., None] * xp.stack([-co * su - so * cu * ci, -so * su + co * cu * ci, cu * si], -1)
    w = earth.OMEGA_IE_RADPS
    pos = _rot3(w * t, pos_i, xp)
    vel = _rot3(w * t, vel_i, xp) + w * xp.stack([pos[..., 1], -pos[..., 0], xp.zeros_like(pos[..., 2])], -1)
    return pos, vel


def _range(const, t, r_rx, tau, iterations):
    """Geometric range (..., S) at reception times t (...,) from receiver ECEF positions (..., 3):
    the light-time fixed point iterated `iterations` times from the light times tau (..., S)
    (tau = 0 and no iteration: the instantaneous range)."""
    r_rx = r_rx[..., None, :]
    for _ in range(iterations):
        tau = jnp.linalg.norm(_emission_position(const, t, tau) - r_rx, axis=-1) / earth.C_MPS
    return jnp.linalg.norm(_emission_position(const, t, tau) - r_rx, axis=-1)


def emission_state(const, t, tau):
    """Satellite positions and velocities at t - tau, in the ECEF axes of time t.

    The Earth's rotation during the light time tau applied.

    Parameters
    ----------
    const : Constellation
        S satellites.
    t : (...), s
    tau : (..., S), s
        The light times.

    Returns
    -------
    pos : (..., S, 3), m
    vel : (..., S, 3), m/s
    """
    pos, vel = _orbit(const, jnp.asarray(t, dtype=jnp.float64)[..., None] - tau)
    turn = earth.OMEGA_IE_RADPS * tau
    return _rot3(turn, pos), _rot3(turn, vel)


def _emission_position(const, t, tau):
    """Satellite positions at t - tau (tau per satellite, (..., S)), in the ECEF axes of time t."""
    pos, _ = _orbit(const, t[..., None] - tau)
    return _rot3(earth.OMEGA_IE_RADPS * tau, pos)


def _no_light_time(const, t):
    """Light times of 0 for every satellite at times t: the start of the iteration."""
    return jnp.zeros(t.shape + const.radius_m.shape)


def _range_and_rate(const, t, r_rx, v_rx, tau, iterations):
    """_range and its time derivative for a receiver moving at v_rx (forward mode); t a float64 array."""

    def moved(s):
        return _range(const, t + s, r_rx + v_rx * s[..., None], tau, iterations)

    return jax.jvp(moved, (jnp.zeros_like(t),), (jnp.ones_like(t),))


@jit
def light_time(const: Constellation, t, r_rx):
    """Light times of every satellite's signal, converged from 0 (LIGHT_TIME_ITERATIONS).

    Parameters
    ----------
    const : Constellation
        S satellites.
    t : (...), s
        Reception times.
    r_rx : (..., 3), m
        Receiver ECEF positions.

    Returns
    -------
    (..., S), s
    """
    t = jnp.asarray(t, dtype=jnp.float64)
    r = _range(const, t, r_rx, _no_light_time(const, t), LIGHT_TIME_ITERATIONS - 1)
    return r / earth.C_MPS


@jit
def geometric_range(const: Constellation, t, r_rx, v_rx, light_time_s=None):
    """Range and range rate of every satellite, light time and Earth rotation included.

    Given the light times light_time_s of a nearby position (within d metres), one iteration
    refines them for r_rx: the range is then exact to about (d / c)(|v_rel| / c)|v_rel|, 2e-5 m for
    d = 100 km.

    Parameters
    ----------
    const : Constellation
        S satellites.
    t : (...), s
        Reception times.
    r_rx : (..., 3), m
        Receiver ECEF positions.
    v_rx : (..., 3), m/s
        Receiver ECEF velocities.
    light_time_s : (..., S), s, optional

    Returns
    -------
    rho : (..., S), m
    rhodot : (..., S), m/s
    """
    t = jnp.asarray(t, dtype=jnp.float64)
    if light_time_s is None:
        return _range_and_rate(const, t, r_rx, v_rx, _no_light_time(const, t), LIGHT_TIME_ITERATIONS)
    return _range_and_rate(const, t, r_rx, v_rx, light_time_s, 1)


@jit
def geometric_range_instant(const: Constellation, t, r_rx, v_rx):
    """As geometric_range without the light time (the satellite at t, no Sagnac term).

    Parameters
    ----------
    const : Constellation
        S satellites.
    t : (...), s
        Reception times.
    r_rx : (..., 3), m
    v_rx : (..., 3), m/s

    Returns
    -------
    rho : (..., S), m
    rhodot : (..., S), m/s
    """
    t = jnp.asarray(t, dtype=jnp.float64)
    return _range_and_rate(const, t, r_rx, v_rx, _no_light_time(const, t), 0)


@jit
def receiver_ecef(lat, lon, h, v_n):
    """ECEF position and velocity of a receiver.

    Parameters
    ----------
    lat, lon : (...), rad
    h : (...), m
    v_n : (..., 3), m/s
        ENU velocity.

    Returns
    -------
    r : (..., 3), m
    v : (..., 3), m/s
    """
    return earth.geodetic_to_ecef(lat, lon, h), jnp.einsum("...ij,...j->...i", earth.c_ne(lat, lon), v_n)


def elevation(const: Constellation, t, lat, lon, h, xp=jnp):
    """Elevation of every satellite at times t above the geodetic horizon.

    Parameters
    ----------
    const : Constellation
        S satellites.
    t : (...), s
    lat, lon : (...), rad
    h : (...), m
    xp : module
        The array namespace (jax.numpy, or numpy without JAX).

    Returns
    -------
    (..., S), rad
    """
    pos, _ = _orbit(const, xp.asarray(t, dtype=xp.float64)[..., None], xp)
    d = pos - earth.geodetic_to_ecef(lat, lon, h, xp)[..., None, :]
    up = earth.c_ne(lat, lon, xp)[..., :, 2]
    return xp.arcsin(xp.einsum("...sk,...k->...s", d, up) / xp.linalg.norm(d, axis=-1))
