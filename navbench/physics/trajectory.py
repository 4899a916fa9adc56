"""Truth trajectory of the paper's section 4: attitude swings over Table 1 accelerations.

Attitude: angle(t) = mean + amplitude sin(2 pi t / period + phase) for pitch, roll and heading.
Velocity in n (ENU) is the integral of the piecewise-constant East/North accelerations of
Table 1, starting at rest; the vehicle stays at sea level (h constant, vU = 0). Latitude
and longitude integrate lat' = vN/(R_M+h), lon' = vE/((R_N+h) cos lat) segment by segment
with an 8th-order Runge-Kutta solver whose dense output evaluates the truth at any time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import solve_ivp

from navbench.lazy_jax import jit, jnp
from navbench.physics import earth
from navbench.physics.earth import MAX_ABS_LAT_DEG

if TYPE_CHECKING:
    from navbench.config import Trajectory


KNOT_S = 1.0


class PolarTrack(ValueError):
    """The trajectory's track reaches MAX_ABS_LAT_DEG of latitude."""


@dataclass(frozen=True)
class Truth:
    """Truth samples: times (s), geodetic position (rad, m), ENU velocity and acceleration
    (m/s, m/s^2, shape (N, 3)), Euler angles (rad) and their rates (rad/s)."""

    t_s: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    h: np.ndarray
    v_n: np.ndarray
    a_n: np.ndarray
    euler: np.ndarray  # (N, 3): pitch, roll, heading
    euler_rate: np.ndarray  # (N, 3)


class Reference:
    """A recorded reference trajectory (a recording's reference.csv) evaluable like Motion.truth:
    linear between its epochs (longitude and heading unwrapped), exact at them; no
    accelerations or attitude rates (NaN)."""

    def __init__(self, t_s, lat, lon, h, v_n, euler):
        self.t_s = np.asarray(t_s, dtype=float)
        self._y = np.column_stack([lat, np.unwrap(lon), h, v_n, euler[:, :2], np.unwrap(euler[:, 2])])

    def truth(self, t) -> Truth:
        """The reference at times t (s) inside its epochs."""
        t = np.asarray(t, dtype=float)
        y = np.column_stack([np.interp(t, self.t_s, col) for col in self._y.T]).reshape(len(t), -1)
        nan = np.full((len(t), 3), np.nan)
        return Truth(t, y[:, 0], y[:, 1], y[:, 2], y[:, 3:6], nan, y[:, 6:9], nan)


class Track:
    """A recorded track (a recording's reference: navbench.recordings.tracks) made evaluable like Motion, so
    that the configured sensors are simulated along it (issue 21 item 7).

    The horizontal velocity and the Euler angles (heading unwrapped) are C2 cubic splines through
    the reference's epochs; their derivatives are the acceleration and the attitude rates. The
    position is integrated from that velocity by eq. (7)'s kinematics, as in Motion (Gauss-Legendre
    quadrature per interval, iterated on the latitude the radii depend on), from the first epoch,
    and interpolated by cubic Hermite between the epochs with the exact derivatives there. So the
    truth is consistent with itself (the IMU follows it), while its position departs from the
    reference's by what the reference's own velocity does not explain. The height is held at the
    first epoch's and vU is 0, as for the paper's ship (the simulated IMU has no vertical motion).
    """

    def __init__(self, t_s, lat, lon, h, v_n, euler, xp=jnp):
        from scipy.interpolate import CubicSpline

        t = np.asarray(t_s, dtype=float)
        self.height_m, self._numpy = float(np.asarray(h)[0]), xp is np
        velocity = CubicSpline(t, np.asarray(v_n, dtype=float)[:, :2])
        angles = CubicSpline(t, np.column_stack([euler[:, 0], euler[:, 1], np.unwrap(euler[:, 2])]))
        self._p = dict(x=t, vel=velocity.c, att=angles.c)
        v_knots = np.column_stack([velocity(t), np.zeros(len(t))])
        latlon = _integrated_position(self._p, np.array([lat[0], lon[0]], dtype=float), v_knots, self.height_m)
        self._p.update(latlon=latlon, dlatlon=_latlon_rate(latlon, v_knots, self.height_m, np))

    def truth(self, t) -> Truth:
        """The truth at times t (s) within the track's epochs."""
        t = np.asarray(t, dtype=float)
        lat, lon, v, a, euler, rate = (np.asarray(x) for x in self.state_at(t))
        return Truth(t, lat, lon, np.full_like(t, self.height_m), v, a, euler, rate)

    def state_at(self, t):
        """(lat, lon, v_n, a_n, euler, euler_rate) at times t, as arrays of xp (jitted for JAX)."""
        if self._numpy:
            return _track_at(self._p, np.asarray(t, dtype=np.float64), np)
        return _track_at_jitted(self._p, jnp.asarray(t, dtype=jnp.float64))


_GL4 = np.polynomial.legendre.leggauss(4)  # nodes and weights on [-1, 1]: exact to degree 7


def _pieces(p, t, xp):
    """The spline interval of each t and the time since its start."""
    i = xp.clip(xp.searchsorted(p["x"], t, side="right") - 1, 0, len(p["x"]) - 2)
    return i, t - p["x"][i]


def _spline(c, i, dt, xp):
    """A scipy CubicSpline's value and derivative (coefficients c (4, N-1, ...)) in interval i at dt."""
    d = dt[..., None]
    value = ((c[0][i] * d + c[1][i]) * d + c[2][i]) * d + c[3][i]
    return value, (3.0 * c[0][i] * d + 2.0 * c[1][i]) * d + c[2][i]


def _hermite(x, y, dy, i, t, xp):
    """Cubic Hermite interpolation of y (knots x, derivatives dy) in interval i at t."""
    step = (x[i + 1] - x[i])[..., None]
    s = ((t - x[i]) / (x[i + 1] - x[i]))[..., None]
    h00, h10 = (1 + 2 * s) * (1 - s) ** 2, s * (1 - s) ** 2
    h01, h11 = s * s * (3 - 2 * s), s * s * (s - 1)
    return h00 * y[i] + h10 * step * dy[i] + h01 * y[i + 1] + h11 * step * dy[i + 1]


def _integrated_position(p, latlon0, v_knots, h, passes: int = 3) -> np.ndarray:
    """The latitude and longitude (N, 2) at the epochs x, integrated from latlon0 by eq. (7)'s
    kinematics along the velocity spline: 4-point Gauss-Legendre quadrature per interval, at the
    latitude of the previous pass (the radii vary with it by about 1e-8 an interval)."""
    x = p["x"]
    nodes, weights = _GL4
    half = 0.5 * np.diff(x)
    t_nodes = (x[:-1, None] + half[:, None] * (1.0 + nodes)).ravel()
    i_nodes = np.repeat(np.arange(len(x) - 1), len(nodes))
    v_nodes = np.column_stack([_spline(p["vel"], i_nodes, t_nodes - x[i_nodes], np)[0], np.zeros(len(t_nodes))])
    latlon = np.tile(latlon0, (len(x), 1))
    for _ in range(passes):
        at_nodes = _hermite(x, latlon, _latlon_rate(latlon, v_knots, h, np), i_nodes, t_nodes, np)
        rate = _latlon_rate(at_nodes, v_nodes, h, np).reshape(len(x) - 1, len(nodes), 2)
        steps = (rate * weights[None, :, None]).sum(1) * half[:, None]
        latlon = latlon0 + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    return latlon


def _track_at(p, t, xp):
    i, dt = _pieces(p, t, xp)
    v2, a2 = _spline(p["vel"], i, dt, xp)
    zero = xp.zeros_like(t)[..., None]
    euler, rate = _spline(p["att"], i, dt, xp)
    latlon = _hermite(p["x"], p["latlon"], p["dlatlon"], i, t, xp)
    return (latlon[..., 0], latlon[..., 1], xp.concatenate([v2, zero], -1), xp.concatenate([a2, zero], -1), euler, rate)


@jit
def _track_at_jitted(p, t):
    return _track_at(p, t, jnp)


class Motion:
    """A trajectory config made evaluable at any time in [0, end of the last segment].

    Position comes from the 8th-order solution sampled on a knot grid (every KNOT_S seconds)
    and cubic Hermite interpolation with the exact derivatives at the knots, so that millions
    of times evaluate in one jitted pass. Between knots the latitude is a cubic to rounding
    (velocity is linear there); a segment boundary off the knot grid adds at most
    |a| KNOT_S^2 / 8 (5 mm for Table 1's largest acceleration). xp is the array namespace it
    evaluates with: jax.numpy, jitted (the runs), or numpy (navbench.sensors.visibility, without JAX).
    """

    def __init__(self, traj: Trajectory, xp=jnp):
        if traj.recording is not None:
            raise ValueError(
                "trajectory.recording: a recorded track is read by the pipeline (navbench.recordings.tracks.motion), "
                "which passes it to the simulator"
            )
        self.height_m, self._numpy = traj.height_m, xp is np
        seg_t = np.array([s.start_s for s in traj.segments] + [traj.segments[-1].end_s])
        acc = np.array([[s.accel_east_mps2, s.accel_north_mps2, 0.0] for s in traj.segments])
        v0 = np.vstack([np.zeros(3), np.cumsum(acc * np.diff(seg_t)[:, None], axis=0)])
        swings = (traj.pitch, traj.roll, traj.heading)
        self._p = dict(
            seg_t=seg_t,
            acc=acc,
            v0=v0[:-1],
            amp=np.deg2rad([s.amplitude_deg for s in swings]),
            omega=np.array([2 * np.pi / s.period_s for s in swings]),
            mean=np.deg2rad([s.mean_deg for s in swings]),
            phase=np.deg2rad([s.phase_deg for s in swings]),
            h=np.float64(self.height_m),
        )
        knots = np.arange(0.0, seg_t[-1] + KNOT_S, KNOT_S)
        latlon = self._integrate_position(np.deg2rad([traj.start_lat_deg, traj.start_lon_deg]), knots)
        v_knots, _ = _velocity_accel(self._p, xp.asarray(knots))
        self._p.update(knots=knots, latlon=latlon, dlatlon=_latlon_rate(latlon, v_knots, self.height_m, xp))

    def _integrate_position(self, latlon0, knots):
        h, seg_t = self.height_m, self._p["seg_t"]

        p_np = {k: np.asarray(v) for k, v in self._p.items()}

        def rhs(t, y):
            k = np.searchsorted(p_np["seg_t"][1:-1], t, side="right")
            v = p_np["v0"][k] + p_np["acc"][k] * (t - p_np["seg_t"][k])
            return _latlon_rate(y, v, h, np)

        def polar(t, y):
            return np.deg2rad(MAX_ABS_LAT_DEG) - abs(y[0])

        polar.terminal = True
        out, y = [latlon0], latlon0
        for t_a, t_b in zip(seg_t[:-1], np.append(seg_t[1:-1], knots[-1])):
            inside = knots[(knots > t_a) & (knots <= t_b)]
            sol = solve_ivp(
                rhs,
                (t_a, t_b),
                y,
                method="DOP853",
                rtol=1e-13,
                atol=1e-15,
                t_eval=inside,
                dense_output=True,
                events=polar,
            )
            if sol.status == 1:
                raise PolarTrack(
                    f"the track reaches latitude {MAX_ABS_LAT_DEG:g} deg at t = {sol.t_events[0][0]:.6g} s "
                    "(the navigation frame is singular at the poles)"
                )
            out.append(sol.y.T)
            y = sol.sol(t_b)
        return np.vstack(out)

    def truth(self, t) -> Truth:
        """The truth at times t (s)."""
        t = np.asarray(t, dtype=float)
        lat, lon, v, a, euler, rate = (np.asarray(x) for x in self._evaluate(t))
        return Truth(t, lat, lon, np.full_like(t, self.height_m), v, a, euler, rate)

    def state_at(self, t):
        """(lat, lon, v_n, a_n, euler, euler_rate) at times t, as arrays of xp (jitted for JAX)."""
        return self._evaluate(np.asarray(t, dtype=np.float64) if self._numpy else jnp.asarray(t, dtype=jnp.float64))

    def _evaluate(self, t):
        return _state_at(self._p, t, np) if self._numpy else _state_at_jitted(self._p, t)


def _latlon_rate(latlon, v_n, h, xp):
    """[lat', lon'] of eq. (7)'s kinematics: vN/(R_M+h), vE/((R_N+h) cos lat)."""
    r_m, r_n = earth.radii(latlon[..., 0], xp)
    return xp.stack([v_n[..., 1] / (r_m + h), v_n[..., 0] / ((r_n + h) * xp.cos(latlon[..., 0]))], -1)


def _velocity_accel(p, t):
    k = (t[..., None] >= p["seg_t"][1:-1]).sum(-1)  # the segment of each t: searchsorted(side="right") by comparisons
    a = p["acc"][k]
    return p["v0"][k] + a * (t - p["seg_t"][k])[..., None], a


@jit
def _state_at_jitted(p, t):
    return _state_at(p, t, jnp)


def _state_at(p, t, xp):
    v, a = _velocity_accel(p, t)
    arg = t[..., None] * p["omega"] + p["phase"]
    euler = p["mean"] + p["amp"] * xp.sin(arg)
    rate = p["amp"] * p["omega"] * xp.cos(arg)
    i = xp.clip(xp.floor(t / KNOT_S).astype(xp.int32), 0, len(p["knots"]) - 2)  # the knot grid: no search
    latlon = _hermite(p["knots"], p["latlon"], p["dlatlon"], i, t, xp)
    return latlon[..., 0], latlon[..., 1], v, a, euler, rate
