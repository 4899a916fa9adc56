"""Seeded random streams and the sensor error processes (white noise, Gauss-Markov, clock).

Streams: every random draw of a sensor comes from its own generator,

    np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(run_index, sensor, component)))

which is the child that `SeedSequence(seed).spawn(...)` would give at that position of the spawn
tree (spawn appends the child's index to the parent's spawn_key). A run's streams therefore
depend only on (seed, run_index), never on how many runs a batch holds, and each sensor and
each error component of a sensor (e.g. the clock and the pseudo-range noise) has its own
stream, so that adding a satellite or enabling a scale factor does not reshuffle the others.

Gauss-Markov processes are discretised exactly: x_k = phi x_{k-1} + sqrt(q) n_k with
phi = exp(-dt/tau), q = sigma^2 (1 - phi^2), started from the stationary N(0, sigma^2); the
recursion runs in scipy.signal.lfilter (no Python loop).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

# Sensor ids of the spawn key (fixed: changing them changes every stored stream). DRAWS: the
# per-run draws of what a run does not know (navbench.sensors.draws); BDFIX: the Beidou fix.
IMU, BEIDOU, DVL, DRAWS, BDFIX = 0, 1, 2, 3, 4


def rng(seed: int, run_index: int, sensor: int, component: int = 0) -> np.random.Generator:
    """The generator of one error component of one sensor in Monte Carlo run `run_index`.

    Parameters
    ----------
    seed : int
    run_index : int
    sensor : int
        IMU, BEIDOU, DVL, DRAWS or BDFIX.
    component : int

    Returns
    -------
    numpy.random.Generator
    """
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(run_index, sensor, component)))


def gauss_markov(gen: np.random.Generator, n: int, dt: float, sigma, tau, x0=None) -> np.ndarray:
    """n samples, dt apart, of first-order Gauss-Markov processes x' = -x/tau + w.

    Parameters
    ----------
    gen : numpy.random.Generator
    n : int
    dt : float, s
    sigma : float or (channels,)
        The stationary std, in the process's unit.
    tau : float or (channels,), s
        The correlation time.
    x0 : float or (channels,), optional
        The first sample (default: a draw from the stationary law).

    Returns
    -------
    (n,) or (n, channels)
    """
    sigma = np.asarray(sigma, dtype=float)
    tau = np.broadcast_to(np.asarray(tau, dtype=float), sigma.shape)
    phi = np.exp(-dt / tau)
    shape = (n,) + sigma.shape
    e = gen.standard_normal(shape) * (sigma * np.sqrt(1.0 - phi**2))
    e[0] = gen.standard_normal(sigma.shape) * sigma if x0 is None else x0
    if sigma.ndim == 0:
        return lfilter([1.0], [1.0, -float(phi)], e)
    out = np.empty(shape)
    for j in np.ndindex(sigma.shape):  # one lfilter per channel (a handful)
        out[(slice(None),) + j] = lfilter([1.0], [1.0, -phi[j]], e[(slice(None),) + j])
    return out


def _clock_q(dt: float, sigma: float, tau: float):
    """Exact process-noise covariance over dt of [bias, drift] with bias' = drift,
    drift' = -drift/tau + w, E[w w] = 2 sigma^2 / tau (stationary drift std sigma)."""
    x = dt / tau
    s = 2.0 * sigma**2 / tau
    em = -np.expm1(-x)  # 1 - exp(-x)
    if x < 1e-3:  # x - em - em^2/2 cancels: its series
        i1 = tau * (x**3 / 3.0 - x**4 / 4.0 + 7.0 * x**5 / 60.0)
    else:
        i1 = tau * (x - em - 0.5 * em**2)
    i2 = 0.5 * tau * em**2
    q11 = s * tau**2 * i1
    q12 = s * tau * i2
    q22 = sigma**2 * (1.0 - np.exp(-2.0 * x))
    return q11, q12, q22


def clock(gen: np.random.Generator, t: np.ndarray, bias0: float, drift0: float, sigma: float, tau: float):
    """Receiver clock bias and drift by the exact discretisation of docs/model.md's eq. (8).

    bias' = drift, drift' = -drift/tau + w, the white noise w scaled so that the drift's stationary
    std is sigma, from (bias0, drift0) at t = 0.

    Parameters
    ----------
    gen : numpy.random.Generator
    t : (N,), s
        Sample times, t[0] >= 0, then uniform.
    bias0 : float, m
    drift0 : float, m/s
    sigma : float, m/s
    tau : float, s

    Returns
    -------
    bias : (N,), m
    drift : (N,), m/s
    """
    t = np.asarray(t, dtype=float)
    n = len(t)
    dts = np.diff(np.concatenate([[0.0], t]))
    z = gen.standard_normal((n, 2))
    bias, drift = np.empty(n), np.empty(n)

    def step(b, d, dt, zk):
        if dt <= 0.0:
            return b, d
        phi = np.exp(-dt / tau)
        q11, q12, q22 = _clock_q(dt, sigma, tau)
        w2 = np.sqrt(q22) * zk[0]
        w1 = (q12 / np.sqrt(q22) * zk[0] + np.sqrt(max(q11 - q12**2 / q22, 0.0)) * zk[1]) if q22 > 0 else 0.0
        return b + tau * (1.0 - phi) * d + w1, phi * d + w2

    bias[0], drift[0] = step(bias0, drift0, dts[0], z[0])
    if n == 1:
        return bias, drift
    dt = dts[1]
    phi = np.exp(-dt / tau)
    q11, q12, q22 = _clock_q(dt, sigma, tau)
    if q22 > 0:
        w2 = np.sqrt(q22) * z[1:, 0]
        w1 = q12 / np.sqrt(q22) * z[1:, 0] + np.sqrt(max(q11 - q12**2 / q22, 0.0)) * z[1:, 1]
    else:
        w1 = w2 = np.zeros(n - 1)
    e = np.concatenate([[drift[0]], w2])
    drift[:] = lfilter([1.0], [1.0, -phi], e)
    bias[1:] = bias[0] + np.cumsum(tau * (1.0 - phi) * drift[:-1] + w1)
    return bias, drift


def outside_outages(t: np.ndarray, outages_s) -> np.ndarray:
    """Mask of the samples outside every [start_s, end_s] outage window (closed intervals).

    Parameters
    ----------
    t : (N,), s
    outages_s : list of (start_s, end_s), s

    Returns
    -------
    (N,) bool
    """
    keep = np.ones(len(t), dtype=bool)
    for start, end in outages_s:
        keep &= ~((t >= start) & (t <= end))
    return keep
