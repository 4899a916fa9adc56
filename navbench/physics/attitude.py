"""Attitude in the docs/model.md conventions: n = ENU, b = Right-Forward-Up.

Euler angles (pitch theta, roll gamma, heading psi clockwise from North) define
C_b^n = Rz(-psi) Rx(theta) Ry(gamma). Quaternions are scalar-first [w, x, y, z] and
q_b^n rotates b-vectors into n: v^n = q ⊗ v^b ⊗ q*. All functions broadcast over
leading dimensions and work on JAX or NumPy arrays.
"""

import jax.numpy as jnp


def skew(v):
    """Cross-product matrix [v×].

    Parameters
    ----------
    v : (..., 3)

    Returns
    -------
    (..., 3, 3)
    """
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    o = jnp.zeros_like(x)
    return jnp.stack([jnp.stack([o, -z, y], -1), jnp.stack([z, o, -x], -1), jnp.stack([-y, x, o], -1)], -2)


def euler_to_dcm(pitch, roll, heading):
    """C_b^n = Rz(-psi) Rx(theta) Ry(gamma) from the Euler angles.

    Parameters
    ----------
    pitch, roll, heading : (...), rad
        theta, gamma, psi (heading clockwise from North).

    Returns
    -------
    (..., 3, 3)
    """
    st, ct = jnp.sin(pitch), jnp.cos(pitch)
    sg, cg = jnp.sin(roll), jnp.cos(roll)
    sp, cp = jnp.sin(heading), jnp.cos(heading)
    rows = [
        [cp * cg + sp * st * sg, sp * ct, cp * sg - sp * st * cg],
        [-sp * cg + cp * st * sg, cp * ct, -sp * sg - cp * st * cg],
        [-ct * sg, st, ct * cg],
    ]
    return jnp.stack([jnp.stack(r, -1) for r in rows], -2)


def dcm_to_euler(c):
    """The Euler angles of C_b^n.

    Parameters
    ----------
    c : (..., 3, 3)

    Returns
    -------
    pitch, roll, heading : (...), rad
        Heading in [0, 2 pi).
    """
    pitch = jnp.arcsin(jnp.clip(c[..., 2, 1], -1.0, 1.0))
    roll = jnp.arctan2(-c[..., 2, 0], c[..., 2, 2])
    heading = jnp.mod(jnp.arctan2(c[..., 0, 1], c[..., 1, 1]), 2.0 * jnp.pi)
    return pitch, roll, heading


def euler_rates_to_body_rate(pitch, roll, d_pitch, d_roll, d_heading):
    """w_nb^b from Euler angle rates, for C_b^n = Rz(-psi) Rx(theta) Ry(gamma).

    Parameters
    ----------
    pitch, roll : (...), rad
    d_pitch, d_roll, d_heading : (...), rad/s

    Returns
    -------
    (..., 3), rad/s
    """
    st, ct = jnp.sin(pitch), jnp.cos(pitch)
    sg, cg = jnp.sin(roll), jnp.cos(roll)
    return jnp.stack(
        [cg * d_pitch + sg * ct * d_heading, d_roll - st * d_heading, sg * d_pitch - cg * ct * d_heading], -1
    )


def quat_mul(p, q):
    """Hamilton product p ⊗ q.

    Parameters
    ----------
    p, q : (..., 4)

    Returns
    -------
    (..., 4)
    """
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return jnp.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        -1,
    )


def quat_normalize(q):
    """q scaled to unit norm.

    Parameters
    ----------
    q : (..., 4)

    Returns
    -------
    (..., 4)
    """
    return q / jnp.linalg.norm(q, axis=-1, keepdims=True)


def rotvec_to_quat(r):
    """Quaternion of a rotation vector, exact for any angle, smooth at 0.

    Parameters
    ----------
    r : (..., 3), rad

    Returns
    -------
    (..., 4)
    """
    angle2 = jnp.sum(r * r, axis=-1, keepdims=True)
    angle = jnp.sqrt(angle2)
    small = angle2 < 1e-12
    safe = jnp.where(small, 1.0, angle)
    half_sinc = jnp.where(small, 0.5 - angle2 / 48.0, jnp.sin(0.5 * safe) / safe)
    cos_half = jnp.where(small, 1.0 - angle2 / 8.0, jnp.cos(0.5 * safe))
    return jnp.concatenate([cos_half, half_sinc * r], axis=-1)


def quat_to_dcm(q):
    """DCM of a unit quaternion (for q_b^n this is C_b^n).

    Parameters
    ----------
    q : (..., 4)

    Returns
    -------
    (..., 3, 3)
    """
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
    ]
    return jnp.stack([jnp.stack(r, -1) for r in rows], -2)


def dcm_to_quat(c):
    """Unit quaternion (w >= 0) of a DCM, by Shepperd's method (stable for every rotation).

    Parameters
    ----------
    c : (..., 3, 3)

    Returns
    -------
    (..., 4)
    """
    tr = c[..., 0, 0] + c[..., 1, 1] + c[..., 2, 2]
    cands = jnp.stack(
        [
            jnp.stack(
                [1 + tr, c[..., 2, 1] - c[..., 1, 2], c[..., 0, 2] - c[..., 2, 0], c[..., 1, 0] - c[..., 0, 1]], -1
            ),
            jnp.stack(
                [
                    c[..., 2, 1] - c[..., 1, 2],
                    1 + 2 * c[..., 0, 0] - tr,
                    c[..., 0, 1] + c[..., 1, 0],
                    c[..., 0, 2] + c[..., 2, 0],
                ],
                -1,
            ),
            jnp.stack(
                [
                    c[..., 0, 2] - c[..., 2, 0],
                    c[..., 0, 1] + c[..., 1, 0],
                    1 + 2 * c[..., 1, 1] - tr,
                    c[..., 1, 2] + c[..., 2, 1],
                ],
                -1,
            ),
            jnp.stack(
                [
                    c[..., 1, 0] - c[..., 0, 1],
                    c[..., 0, 2] + c[..., 2, 0],
                    c[..., 1, 2] + c[..., 2, 1],
                    1 + 2 * c[..., 2, 2] - tr,
                ],
                -1,
            ),
        ],
        -2,
    )
    diag = jnp.stack([tr, c[..., 0, 0], c[..., 1, 1], c[..., 2, 2]], -1)
    best = jnp.argmax(diag, axis=-1)
    q = jnp.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    q = quat_normalize(q)
    return q * jnp.where(q[..., :1] < 0, -1.0, 1.0)


def euler_to_quat(pitch, roll, heading):
    """The quaternion of C_b^n for these Euler angles (euler_to_dcm).

    Parameters
    ----------
    pitch, roll, heading : (...), rad
        theta, gamma, psi (heading clockwise from North).

    Returns
    -------
    (..., 4)
    """
    return dcm_to_quat(euler_to_dcm(pitch, roll, heading))
