"""Ideal strapdown IMU increments by inverse strapdown (docs/model.md "Truth, IMU and SINS").

w_ib^b = w_nb^b + C_n^b (w_ie^n + w_en^n),   f^b = C_n^b (dv^n/dt + (2 w_ie^n + w_en^n) x v^n - g^n).
The increments dtheta_k, dv_k are the integrals of w_ib^b and f^b over (t_{k-1}, t_k], by
two-point Gauss-Legendre quadrature (exact to degree 3; the integrands are smooth within an
interval as long as the Table 1 boundaries fall on IMU sample times).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from navbench.physics import attitude, earth
from navbench.physics.trajectory import Motion

_GL_NODES = np.array([0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0)])


def body_rates(motion: Motion, t, g0=earth.G0_MPS2):
    """Angular rate w_ib^b and specific force f^b along the truth.

    Parameters
    ----------
    motion : navbench.physics.trajectory.Motion
    t : (N,), s
    g0 : float, m/s^2
        Equatorial normal gravity.

    Returns
    -------
    w_ib_b : (N, 3), rad/s
    f_b : (N, 3), m/s^2
    """
    return _body_rates(*motion.state_at(t), motion.height_m, g0)


@jax.jit
def _body_rates(lat, lon, v, a, euler, rate, h, g0):
    c_bn = attitude.euler_to_dcm(euler[..., 0], euler[..., 1], euler[..., 2])
    c_nb = jnp.swapaxes(c_bn, -1, -2)
    w_ie = earth.omega_ie_n(lat)
    w_en = earth.omega_en_n(lat, h, v)
    w_nb_b = attitude.euler_rates_to_body_rate(euler[..., 0], euler[..., 1], rate[..., 0], rate[..., 1], rate[..., 2])
    w_ib_b = w_nb_b + jnp.einsum("...ij,...j->...i", c_nb, w_ie + w_en)
    f_n = a + jnp.cross(2.0 * w_ie + w_en, v) - earth.gravity_n(lat, h, g0)
    return w_ib_b, jnp.einsum("...ij,...j->...i", c_nb, f_n)


def ideal_increments(motion: Motion, rate_hz: float, duration_s: float, g0=earth.G0_MPS2):
    """Ideal IMU increments at the sample times t_k = k / rate_hz (k = 1..N).

    Parameters
    ----------
    motion : navbench.physics.trajectory.Motion
    rate_hz : float, Hz
    duration_s : float, s
    g0 : float, m/s^2

    Returns
    -------
    t : (N,), s
    dtheta : (N, 3), rad
    dv : (N, 3), m/s
    """
    dt = 1.0 / rate_hz
    n = int(round(duration_s * rate_hz))
    t = np.arange(1, n + 1) * dt
    nodes = (t[:, None] - dt) + _GL_NODES * dt
    w, f = body_rates(motion, nodes.ravel(), g0)
    dtheta = 0.5 * dt * jnp.sum(w.reshape(n, 2, 3), axis=1)
    dv = 0.5 * dt * jnp.sum(f.reshape(n, 2, 3), axis=1)
    return t, np.asarray(dtheta), np.asarray(dv)


def corrupt_increments(si, t, dtheta, dv, seed: int, run_index: int = 0):
    """Measured increments from the ideal ones.

        dtheta_m = (1 + sf_g) dtheta + (eps + b_g(t)) dt + ARW sqrt(dt) N(0, 1)
        dv_m     = (1 + sf_a) dv     + (nabla + b_a(t)) dt + VRW sqrt(dt) N(0, 1)

    eps, nabla: constant gyro drift and accelerometer bias; b_g, b_a: first-order Gauss-Markov bias
    instabilities sampled at t; sf: scale factors.

    Parameters
    ----------
    si : navbench.config.ImuSI
        The config's Imu in SI units.
    t : (N,), s
    dtheta : (N, 3), rad
    dv : (N, 3), m/s
    seed, run_index : int
        The random streams' keys (navbench.sensors.noise.rng).

    Returns
    -------
    dtheta_m : (N, 3), rad
    dv_m : (N, 3), m/s
    """
    from navbench.sensors import noise

    dt = si.dt_s
    n = len(t)
    out = []
    for k, (inc, sf, bias, walk, gm_sigma, gm_tau) in enumerate(
        [
            (
                dtheta,
                si.gyro_scale_factor,
                si.gyro_bias_radps,
                si.arw_rad_per_sqrt_s,
                si.gyro_instability_radps,
                si.gyro_instability_tau_s,
            ),
            (
                dv,
                si.accel_scale_factor,
                si.accel_bias_mps2,
                si.vrw_mps_per_sqrt_s,
                si.accel_instability_mps2,
                si.accel_instability_tau_s,
            ),
        ]
    ):
        m = inc * (1.0 + sf) + bias * dt
        if np.any(walk > 0):
            m = m + noise.rng(seed, run_index, noise.IMU, k).standard_normal((n, 3)) * (walk * np.sqrt(dt))
        if np.any(gm_sigma > 0):
            m = m + noise.gauss_markov(noise.rng(seed, run_index, noise.IMU, 2 + k), n, dt, gm_sigma, gm_tau) * dt
        out.append(m)
    return out[0], out[1]
