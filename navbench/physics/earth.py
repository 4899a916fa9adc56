"""WGS-84 Earth model in the docs/model.md conventions (n = East-North-Up).

Functions take JAX or NumPy arrays and return JAX arrays (angles in rad, lengths in m, rates
in rad/s), broadcasting over leading dimensions; those with an `xp` argument compute with that
array namespace instead (numpy: the checks and figures of the commands that run without JAX).
"""

from navbench.lazy_jax import jnp

A_M = 6378137.0  # semi-major axis
FLATTENING = 1.0 / 298.257223563
E2 = FLATTENING * (2.0 - FLATTENING)  # first eccentricity squared
OMEGA_IE_RADPS = 7.2921151467e-5  # Earth rotation rate
G0_MPS2 = 9.7805  # equatorial normal gravity, the paper's g0 (section 4, item 3)
C_MPS = 299792458.0  # speed of light
MAX_ABS_LAT_DEG = (
    89.0  # the start, the SINS's start and the whole track (the navigation frame is singular at the poles)
)


def radii(lat, xp=jnp):
    """Meridian and prime-vertical radii of curvature of the paper's eq. (7).

    Parameters
    ----------
    lat : (...), rad
    xp : module
        The array namespace (jax.numpy, or numpy without JAX).

    Returns
    -------
    R_M, R_N : (...), m
    """
    w2 = 1.0 - E2 * xp.sin(lat) ** 2
    w = xp.sqrt(w2)  # w2**1.5 as w2 * w: a power is an exp and a log, 15x the cost of a sqrt
    return A_M * (1.0 - E2) / (w2 * w), A_M / w


def gravity(lat, h, g0=G0_MPS2):
    """Normal gravity magnitude g(lat, h): the series of Somigliana's formula.

    The project's design brief printed the sin^2 coefficient as 5.27094e-3 (a digit transposition
    found in several INS codes); the expansion of WGS-84's closed form gives 5.2790414e-3, used here.

    Parameters
    ----------
    lat : (...), rad
    h : (...), m
    g0 : float, m/s^2
        Equatorial normal gravity.

    Returns
    -------
    (...), m/s^2
    """
    s2 = jnp.sin(lat) ** 2
    return g0 * (1.0 + 5.2790414e-3 * s2 + 2.32718e-5 * s2**2) - 3.086e-6 * h


def gravity_n(lat, h, g0=G0_MPS2):
    """Gravity vector in n: [0, 0, -g] (gravity).

    Parameters
    ----------
    lat : (...), rad
    h : (...), m
    g0 : float, m/s^2

    Returns
    -------
    (..., 3), m/s^2
    """
    g = gravity(lat, h, g0)
    return jnp.stack([jnp.zeros_like(g), jnp.zeros_like(g), -g], axis=-1)


def omega_ie_n(lat):
    """Earth rate in n: [0, w cos lat, w sin lat].

    Parameters
    ----------
    lat : (...), rad

    Returns
    -------
    (..., 3), rad/s
    """
    return jnp.stack([jnp.zeros_like(lat), OMEGA_IE_RADPS * jnp.cos(lat), OMEGA_IE_RADPS * jnp.sin(lat)], axis=-1)


def omega_en_n(lat, h, v_n):
    """Transport rate of n over the Earth: [-vN/(R_M+h), vE/(R_N+h), vE tan(lat)/(R_N+h)].

    Parameters
    ----------
    lat : (...), rad
    h : (...), m
    v_n : (..., 3), m/s
        ENU velocity.

    Returns
    -------
    (..., 3), rad/s
    """
    r_m, r_n = radii(lat)
    ve, vn = v_n[..., 0], v_n[..., 1]
    return jnp.stack([-vn / (r_m + h), ve / (r_n + h), ve * jnp.tan(lat) / (r_n + h)], axis=-1)


def c_ne(lat, lon, xp=jnp):
    """C_n^e, from n (ENU) to e (ECEF): columns are the East, North and Up unit vectors in e.

    Parameters
    ----------
    lat, lon : (...), rad
    xp : module
        The array namespace (jax.numpy, or numpy without JAX).

    Returns
    -------
    (..., 3, 3)
    """
    sl, cl = xp.sin(lat), xp.cos(lat)
    so, co = xp.sin(lon), xp.cos(lon)
    zero = xp.zeros_like(sl)
    east = xp.stack([-so, co, zero], axis=-1)
    north = xp.stack([-sl * co, -sl * so, cl], axis=-1)
    up = xp.stack([cl * co, cl * so, sl], axis=-1)
    return xp.stack([east, north, up], axis=-1)


def geodetic_to_ecef(lat, lon, h, xp=jnp):
    """ECEF position of a geodetic point.

    Parameters
    ----------
    lat, lon : (...), rad
    h : (...), m
    xp : module
        The array namespace (jax.numpy, or numpy without JAX).

    Returns
    -------
    (..., 3), m
    """
    _, r_n = radii(lat, xp)
    cl = xp.cos(lat)
    return xp.stack(
        [(r_n + h) * cl * xp.cos(lon), (r_n + h) * cl * xp.sin(lon), (r_n * (1.0 - E2) + h) * xp.sin(lat)],
        axis=-1,
    )


def north_east_error_m(lat_hat, lon_hat, lat, lon, h=0.0):
    """North and East position errors, computed minus true (docs/model.md).

    Parameters
    ----------
    lat_hat, lon_hat : (...), rad
        Computed.
    lat, lon : (...), rad
        True.
    h : (...), m

    Returns
    -------
    north, east : (...), m
    """
    r_m, r_n = radii(lat)
    dlon = jnp.mod(lon_hat - lon + jnp.pi, 2.0 * jnp.pi) - jnp.pi
    return (lat_hat - lat) * (r_m + h), dlon * (r_n + h) * jnp.cos(lat)
