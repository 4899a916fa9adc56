"""Measurement functions of the aiding sensors (paper section 3.1), in nonlinear form.

SINS/BD (eq. 17): pseudo-ranges and pseudo-range rates of every satellite predicted from the
corrected position and velocity (computed minus the error states) plus the clock states;
the paper's hand-linearised coefficients are the first-order form of this.
SINS/DVL (eqs. 10, 18): the DVL output (1 + dC)(V_d + dVd) at course + phi_z + dDelta,
resolved into n' with the SINS heading, predicted from the corrected velocity.
"""

from __future__ import annotations

import jax.numpy as jnp

from navbench.models import error_state as es
from navbench.models.error_state import Nominal
from navbench.models.shapes import ErrorState, PerSatellite, Ranges, Scalar, Vector2, Vector3
from navbench.physics import earth, gnss


def _beidou(x, nom: Nominal, ranges):
    lat, lon, v_n = es.corrected(x, nom.lat, nom.lon, nom.v)
    r, v = gnss.receiver_ecef(lat, lon, nom.h, v_n)
    rho, rhodot = ranges(r, v)
    return jnp.concatenate([rho + x[es.CLOCK_BIAS], rhodot + x[es.CLOCK_DRIFT]])


def beidou_predicted(
    x: ErrorState, nom: Nominal, const: gnss.Constellation, t: Scalar, light_time_s: PerSatellite
) -> Ranges:
    """[rho_1..rho_S, rhodot_1..rhodot_S] at reception time t (eq. 17, nonlinear).

    With the light time and the Earth's rotation during it, as the data were made; the light times
    seen from the SINS position are refined for the corrected position.

    Parameters
    ----------
    x : (17,)
        The error states.
    nom : Nominal
        The SINS solution.
    const : Constellation
    t : (), s
    light_time_s : (S,), s
        The light times seen from the SINS position (sins_light_time).

    Returns
    -------
    (2 S,), m and m/s
    """
    return _beidou(x, nom, lambda r, v: gnss.geometric_range(const, t, r, v, light_time_s))


def beidou_predicted_instant(x: ErrorState, nom: Nominal, const: gnss.Constellation, t: Scalar) -> Ranges:
    """As beidou_predicted for data made without the light time (beidou.light_time: false).

    Parameters
    ----------
    x : (17,)
        The error states.
    nom : Nominal
        The SINS solution.
    const : Constellation
    t : (), s

    Returns
    -------
    (2 S,), m and m/s
    """
    return _beidou(x, nom, lambda r, v: gnss.geometric_range_instant(const, t, r, v))


def sins_light_time(nom: Nominal, const: gnss.Constellation, t: Scalar) -> PerSatellite:
    """The light times of the signals received at time t at the SINS position.

    Parameters
    ----------
    nom : Nominal
    const : Constellation
    t : (), s

    Returns
    -------
    (S,), s
    """
    return gnss.light_time(const, t, earth.geodetic_to_ecef(nom.lat, nom.lon, nom.h))


def dvl_observed(speed_mps: Scalar | float, drift_angle_rad: Scalar, sins_heading_rad: Scalar) -> Vector2:
    """The DVL velocity resolved into n' with the SINS heading: V'[sin K', cos K'], K' = psi' + Delta'.

    Parameters
    ----------
    speed_mps : (), m/s
    drift_angle_rad : (), rad
    sins_heading_rad : (), rad

    Returns
    -------
    (2,), m/s
        East, North.
    """
    k = sins_heading_rad + drift_angle_rad
    return speed_mps * jnp.array([jnp.sin(k), jnp.cos(k)])


def heading_error(x: ErrorState, nom: Nominal) -> Scalar:
    """SINS heading minus true heading implied by the error angles (phi_z to first order).

    The headings of the body's forward (y) axis in n' and, turned by C_n'^n, in n.

    Parameters
    ----------
    x : (17,)
        The error states.
    nom : Nominal
        The SINS solution.

    Returns
    -------
    (), rad
        In [-pi, pi).
    """
    forward = nom.c_bn[:, 1]
    forward_t = es.corrected_attitude(x, forward)
    d = jnp.arctan2(forward[0], forward[1]) - jnp.arctan2(forward_t[0], forward_t[1])
    return jnp.mod(d + jnp.pi, 2.0 * jnp.pi) - jnp.pi


def turn(a: Scalar, v: Vector2) -> Vector2:
    """v (East, North) turned by the angle a, clockwise: R(a) v.

    Parameters
    ----------
    a : (), rad
    v : (2,)

    Returns
    -------
    (2,)
    """
    ca, sa = jnp.cos(a), jnp.sin(a)
    return jnp.array([ca * v[0] + sa * v[1], -sa * v[0] + ca * v[1]])


UNDER_WAY_MPS = (0.5, 1.0)  # the measured speeds between which the DVL model moves from rest to under way


def under_way(measured: Vector2) -> Scalar:
    """0 at rest, 1 under way: the DVL's measured speed |z| ramped linearly over UNDER_WAY_MPS.

    Parameters
    ----------
    measured : (2,), m/s

    Returns
    -------
    (), in [0, 1]
    """
    lo, hi = UNDER_WAY_MPS
    return jnp.clip((jnp.sqrt(measured @ measured + 1e-24) - lo) / (hi - lo), 0.0, 1.0)


def dvl_direction(velocity: Vector2, reference: Vector2, w: Scalar) -> Vector2:
    """The unit direction of the DVL's velocity drift dVd in n'.

    Under way (w = 1) that of the predicted DVL velocity (eq. 10: the course turned by
    alpha_z + dDelta), at low speed (w = 0) the reference direction of the DVL's earlier samples
    (sensors.dvl.reference_angle_rad), since there the course is ill-defined and at rest the drift
    angle is 0. The sample's own measured direction would make the model's Jacobian carry the
    measurement's noise, a pseudo-linear model whose gain then correlates with the noise: it biased
    the dVd estimate by 0.3-0.4 m/s within 600 s under way, and made the velocity error 6 sigma as
    the ship got under way (docs/model.md, "The DVL's across-track noise").

    Parameters
    ----------
    velocity : (2,), m/s
        The predicted DVL velocity.
    reference : (2,)
        The reference direction.
    w : ()
        The blend (under_way).

    Returns
    -------
    (2,)
    """
    speed = jnp.sqrt(velocity @ velocity + 1e-24)
    d = w * velocity / speed + (1.0 - w) * reference
    return d / jnp.sqrt(d @ d + 1e-24)


def _dvl_terms(x, nom: Nominal, reference, measured):
    """What both DVL models share: the corrected velocity v, the angle a = alpha_z + dDelta that
    turns it, the blend w (under_way) and dVd's direction d (dvl_direction)."""
    v = es.corrected(x, nom.lat, nom.lon, nom.v)[2][:2]
    a = heading_error(x, nom) + x[es.DVL_ANGLE]
    w = under_way(measured)
    return v, a, w, dvl_direction(turn(a, v), reference, w)


def dvl_predicted(
    x: ErrorState,
    nom: Nominal,
    reference: Vector2,
    measured: Vector2,
    recent: Vector2 | None = None,
    lever_b: Vector3 | None = None,
) -> Vector2:
    """Predicted n' DVL velocity (eq. 10).

    The corrected velocity turned by the heading error (alpha_z) plus dDelta, plus dVd along that
    turned velocity (dvl_direction; the earlier samples' reference direction at low speed), all
    scaled by (1 + dC).

    Parameters
    ----------
    x : (17,)
        The error states.
    nom : Nominal
        The SINS solution.
    reference : (2,)
        The unit direction in n' of the earlier samples' reference drift angle
        (sensors.dvl.reference_angle_rad).
    measured : (2,), m/s
        The DVL's n' velocity z.
    recent : (2,), m/s, optional
        Unused here (dvl_predicted_measured_heading's).
    lever_b : (3,), m/s, optional
        w_eb^b x l of a DVL at a lever arm (_at_mount).

    Returns
    -------
    (2,), m/s
    """
    v, a, _, d = _dvl_terms(x, nom, reference, measured)
    return _at_mount(x, nom, (1.0 + x[es.DVL_SCALE]) * (turn(a, v) + x[es.DVL_VELOCITY] * d), lever_b)


def _at_mount(x, nom: Nominal, predicted, lever_b):
    """A DVL at a lever arm (lever_b = w_eb^b x l, sensors.dvl) measures besides its mount's velocity
    C_b^n lever_b, of the corrected attitude, resolved into n' with the SINS heading (turned by alpha_z)."""
    if lever_b is None:
        return predicted
    return predicted + turn(heading_error(x, nom), (es.corrected_attitude(x, nom.c_bn) @ lever_b)[:2])


def dvl_predicted_measured_heading(
    x: ErrorState, nom: Nominal, reference: Vector2, measured: Vector2, recent: Vector2, lever_b: Vector3 | None = None
) -> Vector2:
    """dvl_predicted with the heading error turning, at rest, the velocity the DVL measured.

    v + (R(a) - I) u with u = recent / (1 + dC) - dVd d, the measured velocity with its own errors
    removed instead of the corrected one, blended into the corrected velocity as the ship gets
    under way (under_way). Equal to first order (u is the velocity up to the errors), but at rest
    the heading Jacobian is u's, about zero: neither a SINS velocity error nor the DVL's velocity
    drift (which the heading does not turn) makes a moored ship's DVL reading look like heading
    information. u is not the sample's own reading: its speed noise, turned across the track where
    R is tightest, read as heading (on a mooring the east gyro drift, which a moored SINS cannot
    tell from its heading, then came out of the noise: docs/model.md); the earlier samples' mean
    carries none of the sample's noise and a third of its spread.

    Parameters
    ----------
    x : (17,)
        The error states.
    nom : Nominal
        The SINS solution.
    reference : (2,)
        The unit direction in n' of the earlier samples' reference drift angle
        (sensors.dvl.reference_angle_rad).
    measured : (2,), m/s
        The DVL's n' velocity z.
    recent : (2,), m/s
        The mean n' velocity of the earlier samples (sensors.dvl._recent_mean).
    lever_b : (3,), m/s, optional
        As dvl_predicted's.

    Returns
    -------
    (2,), m/s
    """
    v, a, w, d = _dvl_terms(x, nom, reference, measured)
    u = w * v + (1.0 - w) * (recent / (1.0 + x[es.DVL_SCALE]) - x[es.DVL_VELOCITY] * d)
    return _at_mount(x, nom, (1.0 + x[es.DVL_SCALE]) * (v + turn(a, u) - u + x[es.DVL_VELOCITY] * d), lever_b)
