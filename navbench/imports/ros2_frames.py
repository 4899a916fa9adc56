"""ROS's frames (REP-103/105) and navbench's (docs/model.md), in numpy without JAX: the body axes
FLU (ROS) and RFU (navbench); an Odometry's world frame, the East-North-Up local tangent plane at
an origin, against navbench's local-level ENU at the vehicle; the body attitude as a quaternion
against navbench's pitch, roll, heading (C_b^n = Rz(-psi) Rx(theta) Ry(gamma)); a DVL's speed and
drift angle as a body velocity."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from navbench.physics import earth
from navbench.recordings.recording_meta import AXES

FLU = AXES["FLU"]  # RFU = FLU @ (a vector in FLU axes)


def euler_to_dcm(pitch, roll, heading) -> np.ndarray:
    """C_b^n (N, 3, 3), b = RFU, n = ENU, as navbench.physics.attitude.euler_to_dcm."""
    return Rotation.from_euler("ZXY", np.column_stack([-np.asarray(heading), pitch, roll])).as_matrix()


def dcm_to_euler(c: np.ndarray):
    """(pitch, roll, heading in [0, 2 pi)) of C_b^n (N, 3, 3), as navbench.physics.attitude.dcm_to_euler."""
    pitch = np.arcsin(np.clip(c[:, 2, 1], -1.0, 1.0))
    return pitch, np.arctan2(-c[:, 2, 0], c[:, 2, 2]), np.mod(np.arctan2(c[:, 0, 1], c[:, 1, 1]), 2.0 * np.pi)


def ecef_to_geodetic(r: np.ndarray):
    """Latitude, longitude (rad) and height (m) of ECEF positions (N, 3): fixed-point iteration,
    converged to float precision for heights within 100 km of the ellipsoid."""
    x, y, z = r.T
    p, lon = np.hypot(x, y), np.arctan2(y, x)
    lat = np.arctan2(z, p * (1.0 - earth.E2))
    for _ in range(8):
        r_n = earth.A_M / np.sqrt(1.0 - earth.E2 * np.sin(lat) ** 2)
        h = p / np.cos(lat) - r_n
        lat = np.arctan2(z, p * (1.0 - earth.E2 * r_n / (r_n + h)))
    r_n = earth.A_M / np.sqrt(1.0 - earth.E2 * np.sin(lat) ** 2)
    return lat, lon, p / np.cos(lat) - r_n


class TangentPlane:
    """The ENU local tangent plane at an origin (lat, lon in rad, h in m): an Odometry's world frame."""

    def __init__(self, lat: float, lon: float, h: float):
        self.origin = earth.geodetic_to_ecef(lat, lon, h, xp=np)
        self.c_n0e = earth.c_ne(lat, lon, xp=np)

    def to_enu(self, lat, lon, h) -> np.ndarray:
        """ENU coordinates (N, 3) in the plane of geodetic points."""
        return (earth.geodetic_to_ecef(lat, lon, h, xp=np) - self.origin) @ self.c_n0e

    def to_geodetic(self, enu: np.ndarray):
        """(lat, lon, h) of points at ENU coordinates (N, 3) in the plane."""
        return ecef_to_geodetic(self.origin + enu @ self.c_n0e.T)

    def level_to_plane(self, lat, lon) -> np.ndarray:
        """R (N, 3, 3): vectors in the local-level ENU at (lat, lon) into the plane's axes."""
        return np.einsum("ji,njk->nik", self.c_n0e, earth.c_ne(np.asarray(lat), np.asarray(lon), xp=np))


def body_to_plane(plane: TangentPlane, lat, lon, pitch, roll, heading) -> np.ndarray:
    """C (N, 3, 3) from the FLU body axes to the plane's ENU axes, of navbench's attitude at (lat, lon)."""
    return plane.level_to_plane(lat, lon) @ euler_to_dcm(pitch, roll, heading) @ FLU


def attitude_of(plane: TangentPlane, lat, lon, c_flu_plane: np.ndarray):
    """navbench's (pitch, roll, heading) at (lat, lon) of C (N, 3, 3) from FLU body axes to the plane's."""
    r = plane.level_to_plane(lat, lon)
    return dcm_to_euler(np.swapaxes(r, 1, 2) @ c_flu_plane @ FLU.T)


def quaternion(c: np.ndarray) -> np.ndarray:
    """ROS quaternions (N, 4: x, y, z, w, w >= 0) of rotations C (N, 3, 3) (v_parent = C v_child)."""
    q = Rotation.from_matrix(c).as_quat()
    return q * np.where(q[:, 3:] < 0, -1.0, 1.0)


def rotation(q: np.ndarray) -> np.ndarray:
    """C (N, 3, 3) of ROS quaternions (N, 4: x, y, z, w; normalised)."""
    return Rotation.from_quat(q).as_matrix()


def dvl_twist(speed, drift_angle) -> np.ndarray:
    """FLU body velocities (N, 3) of DVL speeds over ground and drift angles (rad, course right
    of the heading): the level-frame velocity along (x) and across (y, to the left) the heading."""
    return np.column_stack([speed * np.cos(drift_angle), -speed * np.sin(drift_angle), np.zeros_like(speed)])


def dvl_speed_drift(v_flu: np.ndarray):
    """Speed over ground and drift angle (rad) of FLU body velocities (N, 3), their horizontal part
    (x, y; z is left out: the DVL model is horizontal). A velocity pointing aft (x < 0) is a
    negative speed at a drift angle within +-90 deg, navbench's convention at rest (the drift
    angle 0, the speed's sign the noise's): its simulated DVL reads back exactly."""
    x, y = v_flu[:, 0], v_flu[:, 1]
    aft = x < 0
    return np.where(aft, -1.0, 1.0) * np.hypot(x, y), np.where(aft, np.arctan2(y, -x), np.arctan2(-y, x))
