"""Quaternion kernels for numba loops (strapdown, the error-state filter, rest detection).

Conventions of :mod:`phonenav.frames`: quaternions are scalar-last ``[x, y, z, w]``, unit, and
represent ``R_nb`` (body -> n). Products are Hamilton's, ``(p (x) r)`` rotates by ``r`` first.
Everything here is ``@njit(inline="always")`` scalar code (no allocation), so a caller's loop
compiles as if the formulas were written in it. The scalar functions take and return the four
components as separate floats; the array ones work in place on ``(4,)`` arrays.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always", error_model="numpy")
def quat_mul(px, py, pz, pw, rx, ry, rz, rw):
    """Hamilton product ``p (x) r`` of ``[x, y, z, w]`` quaternions, as a 4-tuple."""
    x = pw * rx + rw * px + py * rz - pz * ry
    y = pw * ry + rw * py + pz * rx - px * rz
    z = pw * rz + rw * pz + px * ry - py * rx
    w = pw * rw - px * rx - py * ry - pz * rz
    return x, y, z, w


@numba.njit(cache=True, inline="always", error_model="numpy")
def rotate_vector(qx, qy, qz, qw, vx, vy, vz):
    """``R(q) v`` without forming ``R``: ``v + 2 w (u x v) + 2 u x (u x v)``, ``u = (x, y, z)``."""
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (vx + qw * tx + qy * tz - qz * ty,
            vy + qw * ty + qz * tx - qx * tz,
            vz + qw * tz + qx * ty - qy * tx)


@numba.njit(cache=True, inline="always", error_model="numpy")
def body_rate_derivative(qx, qy, qz, qw, wx, wy, wz):
    """Attitude kinematics ``dq/dt = q (x) (w, 0) / 2`` for a body rate ``w`` (rad/s), 4-tuple."""
    return (0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy + qz * wx - qx * wz),
            0.5 * (qw * wz + qx * wy - qy * wx),
            -0.5 * (qx * wx + qy * wy + qz * wz))


@numba.njit(cache=True, inline="always", error_model="numpy")
def nav_rate_derivative(qx, qy, qz, qw, ex, ey, ez):
    """``(e, 0) (x) q / 2``: the rate of ``q`` due to the n frame turning at ``e`` (rad/s, in n).

    The attitude kinematics with a rotating n frame are ``dq/dt = q (x) w / 2 - (e, 0) (x) q / 2``.
    """
    return (0.5 * (qw * ex + ey * qz - ez * qy),
            0.5 * (qw * ey + ez * qx - ex * qz),
            0.5 * (qw * ez + ex * qy - ey * qx),
            -0.5 * (ex * qx + ey * qy + ez * qz))


@numba.njit(cache=True, inline="always", error_model="numpy")
def rotvec_to_quat(ex, ey, ez, exact):
    """Quaternion of the rotation vector ``e`` (rad): ``[sin(|e|/2) e/|e|, cos(|e|/2)]`` when
    ``exact`` (and ``|e| > 1e-12``), else the first-order ``[e/2, 1]`` (not normalised)."""
    th = math.sqrt(ex * ex + ey * ey + ez * ez)
    if exact and th > 1e-12:
        s = math.sin(0.5 * th) / th
        return ex * s, ey * s, ez * s, math.cos(0.5 * th)
    return 0.5 * ex, 0.5 * ey, 0.5 * ez, 1.0


@numba.njit(cache=True, inline="always", error_model="numpy")
def normalized(x, y, z, w):
    """``q / |q|`` as a 4-tuple."""
    inv = 1.0 / math.sqrt(x * x + y * y + z * z + w * w)
    return x * inv, y * inv, z * inv, w * inv


@numba.njit(cache=True, inline="always", error_model="numpy")
def quat_to_dcm_into(q, R):
    """Fill the (3,3) ``R`` with the DCM of the unit quaternion ``q`` (4,)."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - z * w)
    R[0, 2] = 2.0 * (x * z + y * w)
    R[1, 0] = 2.0 * (x * y + z * w)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - x * w)
    R[2, 0] = 2.0 * (x * z - y * w)
    R[2, 1] = 2.0 * (y * z + x * w)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@numba.njit(cache=True, inline="always", error_model="numpy")
def apply_rotation_error(q, e, left, exact):
    """Correct ``q`` (4,) in place by the small rotation ``e`` (3,), rad, then normalise.

    ``left``: ``q <- dq(e) (x) q`` (error referred to n, ``R = (I + S(e)) R~``); else
    ``q <- q (x) dq(e)`` (referred to the body, ``R = R~ (I + S(e))``). ``dq`` is exact or
    first order (:func:`rotvec_to_quat`).
    """
    ax, ay, az, aw = rotvec_to_quat(e[0], e[1], e[2], exact)
    if left:
        x, y, z, w = quat_mul(ax, ay, az, aw, q[0], q[1], q[2], q[3])
    else:
        x, y, z, w = quat_mul(q[0], q[1], q[2], q[3], ax, ay, az, aw)
    q[0], q[1], q[2], q[3] = normalized(x, y, z, w)


@numba.njit(cache=True, inline="always", error_model="numpy")
def yaw_of(q):
    """321 yaw ``atan2(R[1,0], R[0,0])`` of the unit quaternion ``q`` (4,), rad."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    return math.atan2(2.0 * (x * y + z * w), 1.0 - 2.0 * (y * y + z * z))


@numba.njit(cache=True, error_model="numpy")
def dcm_to_quat_rows(R, q_out):
    """Shepperd's method per row, normalised, ``w >= 0``: DCM stack (N,3,3) -> (N,4) ``[x,y,z,w]``."""
    for k in range(R.shape[0]):
        m00, m01, m02 = R[k, 0, 0], R[k, 0, 1], R[k, 0, 2]
        m10, m11, m12 = R[k, 1, 0], R[k, 1, 1], R[k, 1, 2]
        m20, m21, m22 = R[k, 2, 0], R[k, 2, 1], R[k, 2, 2]
        tr = m00 + m11 + m22
        if tr >= m00 and tr >= m11 and tr >= m22:
            w = 1.0 + tr
            x, y, z = m21 - m12, m02 - m20, m10 - m01
        elif m00 >= m11 and m00 >= m22:
            x = 1.0 + m00 - m11 - m22
            y, z, w = m01 + m10, m02 + m20, m21 - m12
        elif m11 >= m22:
            y = 1.0 + m11 - m00 - m22
            x, z, w = m01 + m10, m12 + m21, m02 - m20
        else:
            z = 1.0 + m22 - m00 - m11
            x, y, w = m02 + m20, m12 + m21, m10 - m01
        inv = 1.0 / np.sqrt(x * x + y * y + z * z + w * w)
        if w < 0.0:
            inv = -inv
        q_out[k, 0], q_out[k, 1], q_out[k, 2], q_out[k, 3] = x * inv, y * inv, z * inv, w * inv
