"""Frames and Earth model against independent references (docs/model.md conventions)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from navbench.physics import attitude, earth

ANGLES = [(0.1, -0.3, 2.5), (-0.7, 1.2, 5.9), (0.0, 0.0, 0.0), (1.4, -2.9, 0.3), (-1.5, 3.0, 3.1)]


@pytest.mark.parametrize("pitch,roll,heading", ANGLES)
def test_bow_axis_maps_to_heading_and_pitch(pitch, roll, heading):
    bow = np.asarray(attitude.euler_to_dcm(pitch, roll, heading)) @ [0.0, 1.0, 0.0]
    expected = [np.sin(heading) * np.cos(pitch), np.cos(heading) * np.cos(pitch), np.sin(pitch)]
    np.testing.assert_allclose(bow, expected, atol=1e-15)


def test_starboard_down_is_positive_roll():
    starboard = np.asarray(attitude.euler_to_dcm(0.0, 0.2, 0.0)) @ [1.0, 0.0, 0.0]
    assert starboard[2] < 0


@pytest.mark.parametrize("pitch,roll,heading", ANGLES)
def test_matches_scipy_intrinsic_zxy(pitch, roll, heading):
    """C_b^n = Rz(-psi) Rx(theta) Ry(gamma) is scipy's intrinsic 'ZXY' with angles (-psi, theta, gamma)."""
    c = np.asarray(attitude.euler_to_dcm(pitch, roll, heading))
    ref = Rotation.from_euler("ZXY", [-heading, pitch, roll])
    np.testing.assert_allclose(c, ref.as_matrix(), atol=1e-15)
    q = np.asarray(attitude.dcm_to_quat(c))
    q_ref = ref.as_quat(scalar_first=True)
    assert min(np.abs(q - q_ref).max(), np.abs(q + q_ref).max()) < 1e-14  # q and -q are one rotation


def test_euler_dcm_quaternion_round_trips():
    rng = np.random.default_rng(1)
    pitch = rng.uniform(-1.5, 1.5, 500)
    roll = rng.uniform(-3.1, 3.1, 500)
    heading = rng.uniform(0, 2 * np.pi, 500)
    c = attitude.euler_to_dcm(pitch, roll, heading)
    p2, r2, h2 = attitude.dcm_to_euler(c)
    np.testing.assert_allclose(p2, pitch, atol=1e-12)
    np.testing.assert_allclose(r2, roll, atol=1e-12)
    np.testing.assert_allclose(h2, heading, atol=1e-12)
    q = attitude.dcm_to_quat(c)
    np.testing.assert_allclose(attitude.quat_to_dcm(q), c, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)


def test_rotation_vector_matches_scipy():
    rng = np.random.default_rng(2)
    r = np.vstack([rng.normal(size=(50, 3)), 1e-9 * rng.normal(size=(5, 3)), np.zeros((1, 3))])
    q = np.asarray(attitude.rotvec_to_quat(r))
    np.testing.assert_allclose(attitude.quat_to_dcm(q), Rotation.from_rotvec(r).as_matrix(), atol=1e-14)


def test_quaternion_product_composes_rotations():
    a, b = Rotation.from_rotvec([0.3, -0.2, 0.9]), Rotation.from_rotvec([-1.1, 0.4, 0.2])
    qa, qb = a.as_quat(scalar_first=True), b.as_quat(scalar_first=True)
    np.testing.assert_allclose(attitude.quat_to_dcm(attitude.quat_mul(qa, qb)), (a * b).as_matrix(), atol=1e-15)


def test_body_rate_from_euler_rates_matches_dcm_derivative():
    """[w_nb^b x] = C_n^b dC_b^n/dt, by central differences along a smooth attitude history."""
    t, h = 0.7, 1e-5
    ang = lambda t: (0.2 * np.sin(t), -0.4 * np.cos(1.3 * t), 1.0 + 0.8 * t)  # noqa: E731
    rates = (0.2 * np.cos(t), 0.4 * 1.3 * np.sin(1.3 * t), 0.8)
    c = np.asarray(attitude.euler_to_dcm(*ang(t)))
    dc = (np.asarray(attitude.euler_to_dcm(*ang(t + h))) - np.asarray(attitude.euler_to_dcm(*ang(t - h)))) / (2 * h)
    w_skew = c.T @ dc
    w = attitude.euler_rates_to_body_rate(ang(t)[0], ang(t)[1], *rates)
    np.testing.assert_allclose([w_skew[2, 1], w_skew[0, 2], w_skew[1, 0]], w, atol=1e-9)


def test_wgs84_radii_against_published_values_and_ecef_geometry():
    # Published WGS-84 values: R_M(0) = a(1-e^2), R_M(90) = R_N(90) = a / sqrt(1-e^2).
    r_m0, r_n0 = earth.radii(0.0)
    assert r_m0 == pytest.approx(6335439.327, abs=1e-3)
    assert r_n0 == pytest.approx(6378137.0, abs=1e-6)
    r_m90, r_n90 = earth.radii(np.pi / 2)
    assert r_m90 == pytest.approx(6399593.626, abs=1e-3) and r_n90 == pytest.approx(6399593.626, abs=1e-3)
    # Independent: the ECEF arc lengths per radian of latitude and longitude.
    lat, lon, d = np.deg2rad(45.7796), np.deg2rad(126.6705), 1e-6
    p = lambda la, lo: np.asarray(earth.geodetic_to_ecef(la, lo, 0.0))  # noqa: E731
    r_m, r_n = earth.radii(lat)
    assert np.linalg.norm(p(lat + d, lon) - p(lat - d, lon)) / (2 * d) == pytest.approx(float(r_m), rel=1e-9)
    assert np.linalg.norm(p(lat, lon + d) - p(lat, lon - d)) / (2 * d) == pytest.approx(
        float(r_n) * np.cos(lat), rel=1e-9
    )


@pytest.mark.parametrize("lat_deg", [0.0, 30.0, 45.7796, 60.0, 89.0])
def test_normal_gravity_against_somigliana(lat_deg):
    """The series, with its equatorial value set to WGS-84's, against Somigliana's closed form
    g = g_e (1 + k sin^2) / sqrt(1 - e^2 sin^2) (NIMA TR8350.2); the series drops the
    sin^6 term (1.3e-7 g_e at the pole)."""
    g_e, k = 9.7803253359, 0.00193185265241
    s2 = np.sin(np.deg2rad(lat_deg)) ** 2
    somigliana = g_e * (1 + k * s2) / np.sqrt(1 - earth.E2 * s2)
    assert float(earth.gravity(np.deg2rad(lat_deg), 0.0, g0=g_e)) == pytest.approx(somigliana, abs=2e-6)
    # free-air gradient
    assert float(earth.gravity(0.3, 0.0) - earth.gravity(0.3, 100.0)) == pytest.approx(3.086e-4, rel=1e-12)


def test_earth_and_transport_rates():
    lat = np.deg2rad(45.0)
    np.testing.assert_allclose(earth.omega_ie_n(lat), [0, 7.2921151467e-5 * np.cos(lat), 7.2921151467e-5 * np.sin(lat)])
    r_m, r_n = earth.radii(lat)
    w = earth.omega_en_n(lat, 0.0, np.array([3.0, 4.0, 0.0]))
    np.testing.assert_allclose(w, [-4.0 / r_m, 3.0 / r_n, 3.0 * np.tan(lat) / r_n], rtol=1e-14)


def test_enu_basis_in_ecef():
    lat, lon = np.deg2rad(45.7796), np.deg2rad(126.6705)
    c = np.asarray(earth.c_ne(lat, lon))
    np.testing.assert_allclose(c.T @ c, np.eye(3), atol=1e-15)
    d = 1e-7
    up_dir = np.asarray(earth.geodetic_to_ecef(lat, lon, 1.0)) - np.asarray(earth.geodetic_to_ecef(lat, lon, 0.0))
    north_dir = np.asarray(earth.geodetic_to_ecef(lat + d, lon, 0.0)) - np.asarray(
        earth.geodetic_to_ecef(lat - d, lon, 0.0)
    )
    np.testing.assert_allclose(c[:, 2], up_dir / np.linalg.norm(up_dir), atol=1e-9)
    np.testing.assert_allclose(c[:, 1], north_dir / np.linalg.norm(north_dir), atol=1e-9)


def test_the_numpy_earth_functions_agree_with_the_jax_ones():
    """radii, c_ne and geodetic_to_ecef with xp=np (the checks and figures that run without
    JAX) are the JAX functions to rounding, and return numpy arrays."""
    lat, lon, h = (
        np.deg2rad([-60.0, 0.0, 45.7796, 89.0]),
        np.deg2rad([-170.0, 0.0, 126.6705, 10.0]),
        np.array([0.0, 5.0, -3.0, 1e3]),
    )
    for f, args in ((earth.radii, (lat,)), (earth.c_ne, (lat, lon)), (earth.geodetic_to_ecef, (lat, lon, h))):
        out_np, out_jax = f(*args, xp=np), f(*args)
        for a, b in zip(
            out_np if isinstance(out_np, tuple) else [out_np], out_jax if isinstance(out_jax, tuple) else [out_jax]
        ):
            assert type(a) is np.ndarray
            np.testing.assert_allclose(a, np.asarray(b), rtol=1e-15, atol=1e-9)
