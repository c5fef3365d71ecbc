"""Strapdown mechanisation: the navigation equations integrated from IMU samples (seed ch. 4, 5.4).

Model (flat earth, n = the level frame of :mod:`phonenav.frames`)::

    dp/dt = v
    dv/dt = R f + g_n                      g_n = [0, 0, -g]
    dR/dt = R S(w)                         R = R_nb, w = w_nb^b (gyro)

With ``latitude`` (rad) given, the n frame is fixed to a flat earth that spins at ``Omega``
about its axis: ``w_ie^n = Omega [0, cos(lat), sin(lat)]``, which takes n's heading as known
(x east, y north: a simulation's truth; no recording without a magnetometer gives it). The gyro
then reads ``w_ib^b = w_nb^b + R^T w_ie^n`` and the equations become::

    dR/dt = R S(w_ib^b) - S(w_ie^n) R
    dv/dt = R f + g_n - 2 w_ie^n x v

Approximations (fine for a phone moved over metres for minutes): no transport rate
(``w_en = 0``, the local-level frame does not turn as the phone moves over the curved earth),
``g`` is the plumb-bob gravity (centrifugal term included in it), position is in local metres.

Integrators:

- ``euler``: the seed's forward Euler in DCM form, ``x_{k+1} = x_k + Ts f(x_k, u_k)``:
  ``p_{k+1} = p_k + Ts v_k``, ``v_{k+1} = v_k + Ts (R_k f_k + g)``,
  ``R_{k+1} = R_k + Ts R_k S(w_k)`` (optionally re-orthonormalised each step). Order 1.
- ``high``: classical RK4 on the quaternion/velocity/position ODE over each sample interval,
  with the inputs at the interval midpoint from a 4-point (cubic) interpolation of the samples
  ``k-1 .. k+2`` (shifted at the ends, and next to a kink in the input: see ``ENO_RATIO``).
  Global order 4 in the sample interval for smooth motion (attitude, coning and sculling
  included: the rotation within the interval is integrated, not frozen). The quaternion is
  renormalised after each step.

The single-step kernels :func:`nav_step` (RK4 with *linear* interpolation between two
samples, order 2 for sampled smooth inputs, exact to RK4 order for piecewise-linear inputs)
and :func:`nav_step_euler` are numba functions for reuse inside other numba loops; they are
``inline="always"`` (inlined into the caller's numba IR, which avoids per-call array-view
reference counting) and allocate nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from .frames import GRAVITY, dcm_to_euler, dcm_to_quat, gravity_n, quat_to_dcm
from .data import ImuData
from .quat import body_rate_derivative, dcm_to_quat_rows, nav_rate_derivative, normalized, rotate_vector
from .units import EARTH_RATE


METHODS = ("high", "euler")

ENO_RATIO = 300.0
"""``high``: a shifted interpolation stencil replaces the centred one only where the centred
stencil's third divided difference is this many times larger (a kink in the input, not noise)."""


def earth_rate_n(latitude: float) -> np.ndarray:
    """Earth rate in the level frame n with x east, y north at ``latitude``: ``Omega [0, cos lat, sin lat]``, rad/s.

    Args:
        latitude: geodetic latitude, rad.
    """
    return EARTH_RATE * np.array([0.0, np.cos(latitude), np.sin(latitude)])


@dataclass
class NavSolution:
    """Mechanised trajectory, one state per IMU sample (the first is the initial state).

    Attributes:
        t: (N,) time, s.
        p: (N, 3) position in n, m.
        v: (N, 3) velocity in n, m/s.
        q: (N, 4) attitude ``R_nb`` as unit quaternions ``[x, y, z, w]``.
        dcm: (N, 3, 3) the integrator's own DCM, kept only for ``method="euler"`` (whose
            matrices are not exactly orthonormal: that drift is part of what it shows); else None.
        meta: method, gravity, latitude.
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    q: np.ndarray
    dcm: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def R(self) -> np.ndarray:
        """(N, 3, 3) attitude ``R_nb`` (the raw DCM for Euler, else from ``q``)."""
        if self.dcm is not None:
            return self.dcm
        return quat_to_dcm(self.q)

    def euler(self) -> np.ndarray:
        """(N, 3) 321 Euler angles ``[roll, pitch, yaw]``, rad."""
        return dcm_to_euler(self.R)

    def __len__(self) -> int:
        return self.t.shape[0]


# --------------------------------------------------------------------------------------------
# numba kernels (scalar code, no allocation per step)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _deriv(qx, qy, qz, qw, vx, vy, vz, wx, wy, wz, fx, fy, fz, gx, gy, gz, ex, ey, ez, earth):
    """Right-hand side: ``dq = q (x) w/2 - e (x) q/2``, ``dv = R(q) f + g - 2 e x v`` (e terms if ``earth``).

    Scalars, not tuples: the same function taking ``(q, v, w, f, g, e)`` tuples ran the high-order
    integrator at half the speed (3.8e6 instead of 7.5-8.1e6 samples/s, benchmarks/bench_strapdown.py).
    """
    dqx, dqy, dqz, dqw = body_rate_derivative(qx, qy, qz, qw, wx, wy, wz)
    rfx, rfy, rfz = rotate_vector(qx, qy, qz, qw, fx, fy, fz)
    dvx = rfx + gx
    dvy = rfy + gy
    dvz = rfz + gz
    if earth:
        ndx, ndy, ndz, ndw = nav_rate_derivative(qx, qy, qz, qw, ex, ey, ez)
        dqx -= ndx
        dqy -= ndy
        dqz -= ndz
        dqw -= ndw
        dvx -= 2.0 * (ey * vz - ez * vy)
        dvy -= 2.0 * (ez * vx - ex * vz)
        dvz -= 2.0 * (ex * vy - ey * vx)
    return (dqx, dqy, dqz, dqw, dvx, dvy, dvz)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _rk4_step(q, v, p, w0, wm, w1, f0, fm, f1, dt, g_n, e):
    """One RK4 step in place, inputs at the start (0), midpoint (m) and end (1) of the interval."""
    gx, gy, gz = g_n[0], g_n[1], g_n[2]
    ex, ey, ez = e[0], e[1], e[2]
    earth = ex != 0.0 or ey != 0.0 or ez != 0.0
    qx, qy, qz, qw = q[0], q[1], q[2], q[3]
    vx, vy, vz = v[0], v[1], v[2]
    h = 0.5 * dt

    a1 = _deriv(qx, qy, qz, qw, vx, vy, vz, w0[0], w0[1], w0[2], f0[0], f0[1], f0[2], gx, gy, gz, ex, ey, ez, earth)
    p1x, p1y, p1z = vx, vy, vz

    v2x, v2y, v2z = vx + h * a1[4], vy + h * a1[5], vz + h * a1[6]
    a2 = _deriv(qx + h * a1[0], qy + h * a1[1], qz + h * a1[2], qw + h * a1[3], v2x, v2y, v2z,
                wm[0], wm[1], wm[2], fm[0], fm[1], fm[2], gx, gy, gz, ex, ey, ez, earth)

    v3x, v3y, v3z = vx + h * a2[4], vy + h * a2[5], vz + h * a2[6]
    a3 = _deriv(qx + h * a2[0], qy + h * a2[1], qz + h * a2[2], qw + h * a2[3], v3x, v3y, v3z,
                wm[0], wm[1], wm[2], fm[0], fm[1], fm[2], gx, gy, gz, ex, ey, ez, earth)

    v4x, v4y, v4z = vx + dt * a3[4], vy + dt * a3[5], vz + dt * a3[6]
    a4 = _deriv(qx + dt * a3[0], qy + dt * a3[1], qz + dt * a3[2], qw + dt * a3[3], v4x, v4y, v4z,
                w1[0], w1[1], w1[2], f1[0], f1[1], f1[2], gx, gy, gz, ex, ey, ez, earth)

    s = dt / 6.0
    nqx = qx + s * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0])
    nqy = qy + s * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1])
    nqz = qz + s * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2])
    nqw = qw + s * (a1[3] + 2.0 * a2[3] + 2.0 * a3[3] + a4[3])
    q[0], q[1], q[2], q[3] = normalized(nqx, nqy, nqz, nqw)
    p[0] += s * (p1x + 2.0 * v2x + 2.0 * v3x + v4x)
    p[1] += s * (p1y + 2.0 * v2y + 2.0 * v3y + v4y)
    p[2] += s * (p1z + 2.0 * v2z + 2.0 * v3z + v4z)
    v[0] = vx + s * (a1[4] + 2.0 * a2[4] + 2.0 * a3[4] + a4[4])
    v[1] = vy + s * (a1[5] + 2.0 * a2[5] + 2.0 * a3[5] + a4[5])
    v[2] = vz + s * (a1[6] + 2.0 * a2[6] + 2.0 * a3[6] + a4[6])


@numba.njit(cache=True, error_model="numpy", inline="always")
def nav_step_earth(q, v, p, w0, w1, f0, f1, dt, g_n, w_ie_n):
    """:func:`nav_step` with earth rate ``w_ie_n`` (3,) in n, rad/s; gyro inputs are ``w_ib^b``."""
    wm = (0.5 * (w0[0] + w1[0]), 0.5 * (w0[1] + w1[1]), 0.5 * (w0[2] + w1[2]))
    fm = (0.5 * (f0[0] + f1[0]), 0.5 * (f0[1] + f1[1]), 0.5 * (f0[2] + f1[2]))
    _rk4_step(q, v, p, w0, wm, w1, f0, fm, f1, dt, g_n, (w_ie_n[0], w_ie_n[1], w_ie_n[2]))


@numba.njit(cache=True, error_model="numpy", inline="always")
def nav_step(q, v, p, w0, w1, f0, f1, dt, g_n):
    """Advance ``(q, v, p)`` in place by one sample interval ``dt`` (s), flat non-rotating earth.

    ``q`` (4,) is ``R_nb`` as ``[x, y, z, w]``, ``v``/``p`` (3,) velocity/position in n.
    ``w0, f0`` are the body rate (rad/s) and specific force (m/s^2) at the start of the interval
    (previous sample), ``w1, f1`` at its end (current sample); they are interpolated linearly
    inside the interval and the ODE is integrated by classical RK4, the quaternion renormalised.
    Order: 4 for piecewise-linear inputs, 2 for smooth inputs known only at the samples.
    ``g_n`` (3,) is gravity in n, e.g. ``[0, 0, -9.81]``. No allocation.
    """
    wm = (0.5 * (w0[0] + w1[0]), 0.5 * (w0[1] + w1[1]), 0.5 * (w0[2] + w1[2]))
    fm = (0.5 * (f0[0] + f1[0]), 0.5 * (f0[1] + f1[1]), 0.5 * (f0[2] + f1[2]))
    _rk4_step(q, v, p, w0, wm, w1, f0, fm, f1, dt, g_n, (0.0, 0.0, 0.0))


@numba.njit(cache=True, error_model="numpy", inline="always")
def _euler_step(R, v, p, w, f, dt, g_n, e):
    ex, ey, ez = e[0], e[1], e[2]
    vx, vy, vz = v[0], v[1], v[2]
    p[0] += dt * vx
    p[1] += dt * vy
    p[2] += dt * vz
    v[0] = vx + dt * (R[0, 0] * f[0] + R[0, 1] * f[1] + R[0, 2] * f[2] + g_n[0] - 2.0 * (ey * vz - ez * vy))
    v[1] = vy + dt * (R[1, 0] * f[0] + R[1, 1] * f[1] + R[1, 2] * f[2] + g_n[1] - 2.0 * (ez * vx - ex * vz))
    v[2] = vz + dt * (R[2, 0] * f[0] + R[2, 1] * f[1] + R[2, 2] * f[2] + g_n[2] - 2.0 * (ex * vy - ey * vx))
    wx, wy, wz = w[0], w[1], w[2]
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    # R S(w): row i = R_i x ... (r_i1 wz - r_i2 wy, r_i2 wx - r_i0 wz, r_i0 wy - r_i1 wx)
    # S(e) R: column j = e x R_:j
    R[0, 0] = r00 + dt * (r01 * wz - r02 * wy - (ey * r20 - ez * r10))
    R[0, 1] = r01 + dt * (r02 * wx - r00 * wz - (ey * r21 - ez * r11))
    R[0, 2] = r02 + dt * (r00 * wy - r01 * wx - (ey * r22 - ez * r12))
    R[1, 0] = r10 + dt * (r11 * wz - r12 * wy - (ez * r00 - ex * r20))
    R[1, 1] = r11 + dt * (r12 * wx - r10 * wz - (ez * r01 - ex * r21))
    R[1, 2] = r12 + dt * (r10 * wy - r11 * wx - (ez * r02 - ex * r22))
    R[2, 0] = r20 + dt * (r21 * wz - r22 * wy - (ex * r10 - ey * r00))
    R[2, 1] = r21 + dt * (r22 * wx - r20 * wz - (ex * r11 - ey * r01))
    R[2, 2] = r22 + dt * (r20 * wy - r21 * wx - (ex * r12 - ey * r02))


@numba.njit(cache=True, error_model="numpy", inline="always")
def nav_step_euler_earth(R, v, p, w, f, dt, g_n, w_ie_n):
    """:func:`nav_step_euler` with earth rate: ``R += dt (R S(w) - S(w_ie) R)``, ``v += dt (R f + g - 2 w_ie x v)``."""
    _euler_step(R, v, p, w, f, dt, g_n, w_ie_n)


@numba.njit(cache=True, error_model="numpy", inline="always")
def nav_step_euler(R, v, p, w, f, dt, g_n):
    """The seed's forward Euler step in place: ``p += dt v``, ``v += dt (R f + g_n)``, ``R += dt R S(w)``.

    ``R`` (3,3) is ``R_nb``, ``w`` (rad/s) and ``f`` (m/s^2) the sample at the start of the interval.
    Every right-hand side uses the state at the start of the step. Order 1. No allocation.
    """
    _euler_step(R, v, p, w, f, dt, g_n, (0.0, 0.0, 0.0))


@numba.njit(cache=True, error_model="numpy")
def _orthonormalize_inplace(R):
    U, _, Vt = np.linalg.svd(R)
    M = U @ Vt
    if np.linalg.det(M) < 0.0:
        for i in range(3):
            U[i, 2] = -U[i, 2]
        M = U @ Vt
    R[:, :] = M


@numba.njit(cache=True, error_model="numpy")
def _mechanise_euler(t, gyro, accel, R0, v0, p0, g_n, e, ortho, R_out, v_out, p_out):
    R = R0.copy()
    v = v0.copy()
    p = p0.copy()
    R_out[0] = R
    v_out[0] = v
    p_out[0] = p
    for k in range(t.shape[0] - 1):
        _euler_step(R, v, p, gyro[k], accel[k], t[k + 1] - t[k], g_n, e)
        if ortho:
            _orthonormalize_inplace(R)
        R_out[k + 1] = R
        v_out[k + 1] = v
        p_out[k + 1] = p


@numba.njit(cache=True, error_model="numpy", inline="always")
def _newton_stencil(t, gyro, accel, s, slot, tt, coef):
    """Newton divided differences of samples ``s .. s+3`` of the 6 input channels into ``slot``.

    ``tt[slot] = t_s, t_s+1, t_s+2``; ``coef[slot, j, ch]`` = ``x_s``, ``x[s,s+1]``,
    ``x[s,s+1,s+2]``, ``x[s..s+3]`` for channels 0-2 gyro, 3-5 accel.
    """
    t0, t1, t2, t3 = t[s], t[s + 1], t[s + 2], t[s + 3]
    r01, r12, r23 = 1.0 / (t1 - t0), 1.0 / (t2 - t1), 1.0 / (t3 - t2)
    r02, r13, r03 = 1.0 / (t2 - t0), 1.0 / (t3 - t1), 1.0 / (t3 - t0)
    tt[slot, 0], tt[slot, 1], tt[slot, 2] = t0, t1, t2
    for ch in range(6):
        x = gyro if ch < 3 else accel
        c = ch % 3
        x0, x1, x2, x3 = x[s, c], x[s + 1, c], x[s + 2, c], x[s + 3, c]
        a01, a12, a23 = (x1 - x0) * r01, (x2 - x1) * r12, (x3 - x2) * r23
        b0, b1 = (a12 - a01) * r02, (a23 - a12) * r13
        coef[slot, 0, ch] = x0
        coef[slot, 1, ch] = a01
        coef[slot, 2, ch] = b0
        coef[slot, 3, ch] = (b1 - b0) * r03


@numba.njit(cache=True, error_model="numpy", inline="always")
def _eno_midpoint(k, n, tm, tt, coef, wm, fm, ratio):
    """ENO cubic value of the inputs at ``tm``, the midpoint of ``[t_k, t_k+1]``.

    Each channel uses the centred 4-sample stencil (samples k-1 .. k+2), unless its third
    divided difference is more than ``ratio`` (:data:`ENO_RATIO`) times that of a shifted stencil that also
    contains k and k+1: then the smoothest one. 4th order where the signal is smooth; a kink
    (a move starting at a sample) is not smeared into the neighbouring intervals; white noise
    almost never moves the stencil (which would change how the noise is weighted).
    """
    s_lo = max(k - 2, 0)
    s_hi = min(k, n - 4)
    centre = min(max(k - 1, s_lo), s_hi)
    jc = centre % 3
    for ch in range(6):
        j = jc
        limit = abs(coef[jc, 3, ch]) / ratio
        if limit > 0.0:
            best_d = limit
            for s in range(s_lo, s_hi + 1):
                d = abs(coef[s % 3, 3, ch])
                if d < best_d:
                    best_d = d
                    j = s % 3
        u0 = tm - tt[j, 0]
        u1 = u0 * (tm - tt[j, 1])
        u2 = u1 * (tm - tt[j, 2])
        val = coef[j, 0, ch] + u0 * coef[j, 1, ch] + u1 * coef[j, 2, ch] + u2 * coef[j, 3, ch]
        if ch < 3:
            wm[ch] = val
        else:
            fm[ch - 3] = val


@numba.njit(cache=True, error_model="numpy")
def _mechanise_high(t, gyro, accel, q0, v0, p0, g_n, e, q_out, v_out, p_out, eno_ratio):
    n = t.shape[0]
    q = q0.copy()
    v = v0.copy()
    p = p0.copy()
    wm = np.empty(3)
    fm = np.empty(3)
    tt = np.empty((3, 3))
    coef = np.empty((3, 4, 6))
    q_out[0] = q
    v_out[0] = v
    p_out[0] = p
    for k in range(n - 1):
        if n >= 4:
            if k <= n - 4:
                _newton_stencil(t, gyro, accel, k, k % 3, tt, coef)
            _eno_midpoint(k, n, 0.5 * (t[k] + t[k + 1]), tt, coef, wm, fm, eno_ratio)
        else:
            for i in range(3):
                wm[i] = 0.5 * (gyro[k, i] + gyro[k + 1, i])
                fm[i] = 0.5 * (accel[k, i] + accel[k + 1, i])
        _rk4_step(q, v, p, gyro[k], wm, gyro[k + 1], accel[k], fm, accel[k + 1], t[k + 1] - t[k], g_n, e)
        for i in range(4):
            q_out[k + 1, i] = q[i]
        for i in range(3):
            v_out[k + 1, i] = v[i]
            p_out[k + 1, i] = p[i]


# --------------------------------------------------------------------------------------------


def _initial_attitude(R0) -> tuple[np.ndarray, np.ndarray]:
    """``R0`` as (3,3) DCM or (4,) quaternion ``[x,y,z,w]`` -> (DCM, unit quaternion)."""
    R0 = np.asarray(R0, dtype=float)
    if R0.shape == (4,):
        q0 = R0 / np.linalg.norm(R0)
        return quat_to_dcm(q0), q0
    if R0.shape != (3, 3):
        raise ValueError(f"R0 must be a (3,3) DCM or a (4,) quaternion, got shape {R0.shape}")
    if not np.allclose(R0 @ R0.T, np.eye(3), atol=1e-6) or np.linalg.det(R0) < 0:
        raise ValueError("R0 is not a rotation matrix (R R^T != I or det < 0)")
    return R0, dcm_to_quat(R0)


def mechanise(
    imu: ImuData,
    p0=(0.0, 0.0, 0.0),
    v0=(0.0, 0.0, 0.0),
    R0=None,
    g: float = GRAVITY,
    method: str = "high",
    orthonormalize: bool = False,
    latitude: float | None = None,
) -> NavSolution:
    """Integrate the navigation equations over ``imu`` from the state at ``imu.t[0]``.

    Args:
        imu: body specific force ``accel`` (m/s^2) and rate ``gyro`` (rad/s; ``w_nb^b``, or
            ``w_ib^b`` when ``latitude`` is given).
        p0, v0: initial position (m) and velocity (m/s) in n.
        R0: initial ``R_nb`` as (3,3) DCM or (4,) quaternion ``[x,y,z,w]``; default identity.
        g: local gravity magnitude, m/s^2 (``g_n = [0, 0, -g]``).
        method: ``"high"`` (RK4, cubic input interpolation, order 4) or ``"euler"`` (the seed's).
        orthonormalize: Euler only: project ``R`` back onto SO(3) (SVD) after every step.
        latitude: rad; turns the earth-rate terms on (see module docstring).

    Returns:
        :class:`NavSolution` with one state per sample, the first equal to the initial state.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; use one of {METHODS}")
    R0m, q0 = _initial_attitude(np.eye(3) if R0 is None else R0)
    p0 = np.array(p0, dtype=float).reshape(3)
    v0 = np.array(v0, dtype=float).reshape(3)
    g_n = gravity_n(g)
    e = np.zeros(3) if latitude is None else earth_rate_n(float(latitude))
    n = len(imu)
    t = imu.t
    v_out = np.empty((n, 3))
    p_out = np.empty((n, 3))
    meta = {"method": method, "g": float(g), "latitude": latitude, "orthonormalize": bool(orthonormalize)}
    if method == "euler":
        R_out = np.empty((n, 3, 3))
        _mechanise_euler(t, imu.gyro, imu.accel, np.ascontiguousarray(R0m), v0, p0, g_n, e,
                         bool(orthonormalize), R_out, v_out, p_out)
        q_out = np.empty((n, 4))
        dcm_to_quat_rows(R_out, q_out)
        return NavSolution(t, p_out, v_out, q_out, dcm=R_out, meta=meta)
    q_out = np.empty((n, 4))
    _mechanise_high(t, imu.gyro, imu.accel, q0, v0, p0, g_n, e, q_out, v_out, p_out, float(ENO_RATIO))
    return NavSolution(t, p_out, v_out, q_out, meta=meta)
