"""The error model of a tracked walk: its noise levels from its own innovations, and the heading
error the gyro's scale and misalignment leave, which no innovation shows.

**Stance noise** (:func:`stance_noise`). Inside a ZUPT window the foot's IMU moves at most at the
speed bound ``s_k`` (:mod:`phonenav.stance`), in practice at ``|w| r`` with ``r`` its distance
from the point the foot turns about, plus the sole's give ``sigma_0``. The velocity the ZUPT holds
to zero then has the variance per axis ``sigma_0^2 + c s_k^2 / 3`` (``c = <r^2> / L^2``, the
share of the bound the foot uses). Each innovation of a pass has ``E[nu^2] = H P H' + r_k``, so
``nu^2 - H P H'`` regressed on ``[1, s_k^2 / 3]`` (non-negative least squares over the epochs
after each window's first) gives ``sigma_0^2`` and ``c``: the stance NIS per degree of freedom
is then 1 on the walk itself.

**Swing noise** (:func:`swing_density`). The velocity error a swing builds beyond the sensor's
white noise (the accelerometer's scale and misalignment, the sole's flex, dynamics the samples do
not resolve) is modelled as white noise of density ``d |f_dyn|`` (``f_dyn = R f + g``, the
dynamic specific force). The first innovation of each window is that error: per axis
``S_j(d) = S_j(d_1) + (d^2 - d_1^2) A_j``, ``A_j = int |f_dyn|^2 dt`` over the swing, and ``d``
is the most likely density given the walk's own swings (a break inside a stance is the rolling
foot's motion, not a swing's error) -- not a constant fitted elsewhere.

**Heading** (:func:`gyro_heading_cov`). A gyro scale or misalignment error ``M`` turns the rate
into ``w + M w``. The tilt part of the attitude error it builds is observed at every stance; the
heading part is not (nothing observes yaw). With ``psi(t) = int e_z' R M w dt = sum_ij M_ij
A_ij(t)`` the horizontal position error is ``dp(t) = int psi (e_z x v) dt``; with the profile's
``gyro_scale_sigma`` and ``gyro_misalignment_sigma`` as independent 1-sigma for the three scale
factors and six misalignments, ``Cov(dp(t)) = B(t) Sigma B(t)'``. The U-turn's 180 deg times the
scale error dominates an out-and-back walk; the swing's pitch rotations, turned back within each
stride, add little.

**The still point** (:func:`stance_point_cov`). The ZUPTs hold the IMU still, but a foot on the
ground turns about a point of its sole, a few cm from the IMU, which then moves at ``w x r``; which
point that is no innovation tells apart (the innovations of a walk barely change with it), while
the height and the stride lengths do. Its offset is carried as an unknown constant with a
physical 1-sigma (:data:`phonenav.track.STILL_POINT_SIGMA_M`) through the walk's own rotations.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import nnls

from .frames import GRAVITY

#: Bounds of the swing noise density, 1/sqrt(Hz).
SWING_DENSITY_BOUNDS = (1e-3, 0.2)
#: Bounds of the share ``c`` of the speed bound a stance uses.
SPEED_SHARE_BOUNDS = (1e-3, 1.0)


def _first_epochs(sol, t, pairs):
    """Index into the ZUPT epochs of each window's first epoch (-1: none) and every epoch's window."""
    k = np.searchsorted(t, np.asarray(sol.zupt_t, float))
    starts = np.array([a for a, _ in pairs], np.int64)
    ends = np.array([b for _, b in pairs], np.int64)
    w = np.searchsorted(starts, k, side="right") - 1
    inside = (w >= 0) & (k < ends[np.maximum(w, 0)])
    w = np.where(inside, w, -1)
    first = np.full(len(pairs), -1, np.int64)
    for e in range(len(k) - 1, -1, -1):
        if w[e] >= 0:
            first[w[e]] = e
    return k, w, first


def stance_noise(sol, t, pairs, speed, r_used, sigma_bounds, share_bounds=SPEED_SHARE_BOUNDS):
    """``(sigma_0, c)`` of the stance-motion model from a pass's ZUPT innovations (module docstring).

    Args:
        sol: the pass's :class:`~phonenav.eskf.Solution`.
        t: (N,) the recording's time, s.
        pairs: the pass's ZUPT windows ``(i_start, i_end)``.
        speed: (N,) the speed bound ``s_k``, m/s.
        r_used: (M,) the ZUPT variance each epoch of the pass used, (m/s)^2.
        sigma_bounds: (low, high) of ``sigma_0``, m/s.
        share_bounds: (low, high) of ``c``.
    """
    nu = np.asarray(sol.zupt_innovations, float)
    S = np.asarray(sol.zupt_std, float) ** 2
    k, w, first = _first_epochs(sol, t, pairs)
    sel = (w > 0) & ~np.isin(np.arange(len(k)), first)  # not the initial stand-still, not a swing's end
    if sel.sum() < 10:
        return float(sigma_bounds[0]), 1.0
    hph = S[sel] - np.asarray(r_used, float)[sel, None]
    y = (nu[sel] ** 2 - hph).ravel()
    x2 = np.repeat(speed[k[sel]] ** 2 / 3.0, 3)
    sc = max(float(np.mean(x2)), 1e-12)
    coef, _ = nnls(np.column_stack([np.ones_like(x2), x2 / sc]), y)
    s0 = float(np.clip(np.sqrt(max(coef[0], 0.0)), *sigma_bounds))
    c = float(np.clip(coef[1] / sc, *share_bounds))
    return s0, c


def swing_sums(imu, sol, pairs, g: float = GRAVITY) -> np.ndarray:
    """(K,) ``A_j = int |R f + g_n|^2 dt`` over the swing before each ZUPT window (0 for the first), m^2/s^3.

    Args:
        imu: the recording (``f`` in body axes, m/s^2).
        sol: a pass's solution (``R_nb``, accelerometer bias).
        pairs: its ZUPT windows ``(i_start, i_end)``.
        g: gravity, m/s^2 (n frame z up: at rest ``R f = +g e_z``).
    """
    R = sol.R
    f = imu.accel - sol.ba
    fd = np.einsum("nij,nj->ni", R, f)
    fd[:, 2] -= g
    dt = np.diff(imu.t, append=imu.t[-1])
    c = np.concatenate([[0.0], np.cumsum(np.sum(fd**2, axis=1) * dt)])
    out = np.zeros(len(pairs))
    for j in range(1, len(pairs)):
        out[j] = c[pairs[j][0]] - c[pairs[j - 1][1]]
    return out


def swing_density(imu, sol, pairs, d1: float, contact_speed: float = 1.0,
                  bounds=SWING_DENSITY_BOUNDS) -> tuple[float, np.ndarray]:
    """The swing noise density ``d`` (1/sqrt(Hz)) most likely given the swings' first innovations,
    and each swing's NIS at ``d`` (module docstring).

    ``d`` maximises ``sum_j log N(nu_j; 0, S_j(d))`` with ``S_j(d) = S_j(d_1) + (d^2 - d_1^2) A_j``
    per axis, over the swings (the foot faster than ``contact_speed`` between two windows; a break
    inside a stance is the rolling foot's own motion, not an integration error).

    Args:
        imu: the recording.
        sol: a pass run with the density ``d1``.
        pairs: its ZUPT windows.
        d1: the density that pass used, 1/sqrt(Hz).
        contact_speed: a foot slower than this between two windows did not leave the ground, m/s.
        bounds: (low, high) of ``d``.
    """
    from scipy.optimize import minimize_scalar

    nu = np.asarray(sol.zupt_innovations, float)
    S = np.asarray(sol.zupt_std, float) ** 2
    _, _, first = _first_epochs(sol, imu.t, pairs)
    A = swing_sums(imu, sol, pairs)
    speed = np.linalg.norm(sol.v, axis=1)
    left = np.array([j > 0 and speed[pairs[j - 1][1]:pairs[j][0]].max(initial=0.0) > contact_speed
                     for j in range(len(pairs))])
    j = np.flatnonzero((first >= 0) & left)
    if j.size < 3:
        return float(np.clip(d1, *bounds)), np.zeros(0)
    e = first[j]
    a = A[j, None]
    base = np.maximum(S[e] - d1**2 * a, 0.05 * S[e])
    n2 = nu[e] ** 2

    def nll(log_d):
        v = base + np.exp(2.0 * log_d) * a
        return float(np.sum(np.log(v) + n2 / v))

    r = minimize_scalar(nll, bounds=(np.log(bounds[0]), np.log(bounds[1])), method="bounded",
                        options={"xatol": 1e-3})
    d = float(np.exp(r.x))
    return d, np.sum(n2 / (base + d * d * a), axis=1)


def gyro_heading_sensitivity(t, R, w, v) -> tuple[np.ndarray, np.ndarray]:
    """Heading (rad) and horizontal position (m) per unit gyro scale and misalignment.

    Args:
        t: (N,) time, s.
        R: (N, 3, 3) ``R_nb``.
        w: (N, 3) bias-corrected rate, rad/s.
        v: (N, 3) velocity in n, m/s.

    Returns:
        ``(A, B)``: (N, 9) ``d psi / d theta`` and (N, 2, 9) ``d p_xy / d theta``, ``theta`` =
        the scale factors x, y, z, then the misalignments ``M_xy, M_xz, M_yx, M_yz, M_zx, M_zy``
        (``M_ij``: axis ``i`` reads ``M_ij w_j`` of axis ``j``).
    """
    dt = np.diff(t, prepend=t[0])
    idx = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]
    A = np.cumsum(np.stack([R[:, 2, i] * w[:, j] for i, j in idx], axis=1) * dt[:, None], axis=0)
    perp = np.column_stack([-v[:, 1], v[:, 0]]) * dt[:, None]
    B = np.cumsum(perp[:, :, None] * A[:, None, :], axis=0)
    return A, B


def gyro_heading_cov(imu, sol, profile) -> tuple[np.ndarray, np.ndarray]:
    """(N,) heading variance (rad^2) and (N, 2, 2) horizontal position covariance (m^2) that the
    profile's gyro scale and misalignment sigmas leave along the walk (module docstring).

    Args:
        imu: the recording.
        sol: its solution (attitude, gyro bias, velocity).
        profile: the :class:`~phonenav.imu.SensorProfile` (``gyro_scale_sigma``, ``gyro_misalignment_sigma``).
    """
    s = float(getattr(profile, "gyro_scale_sigma", 0.0) or 0.0)
    m = float(getattr(profile, "gyro_misalignment_sigma", 0.0) or 0.0)
    var = np.array([s * s] * 3 + [m * m] * 6)
    A, B = gyro_heading_sensitivity(imu.t, sol.R, imu.gyro - sol.bg, sol.v)
    return A**2 @ var, np.einsum("nik,k,njk->nij", B, var, B)


def moved_point(imu, r_b):
    """The recording of the point ``r_b`` (body frame, m) of a rigid body, from its IMU's:
    ``f_P = f + dw/dt x r + w x (w x r)`` (the gyro is the same anywhere on the body).

    Args:
        imu: the recording of the IMU.
        r_b: (3,) the point's offset from the IMU in body axes, m.
    """
    from .data import ImuData

    w = imu.gyro
    dw = np.gradient(w, imu.t, axis=0)
    r = np.broadcast_to(np.asarray(r_b, float), w.shape)
    f = imu.accel + np.cross(dw, r) + np.cross(w, np.cross(w, r))
    return ImuData(imu.t, f, w, imu.temperature, imu.meta, imu.notices, imu.bridged)


def stance_point_cov(imu, sol, run, sigma_m: float, delta_m: float = 0.01) -> np.ndarray:
    """(N, 3, 3) position covariance (m^2) from not knowing which point of the foot the ZUPTs
    hold still: the point ``r`` (body frame) with the 1-sigma ``sigma_m`` per axis about the IMU.

    A foot turns while it is on the ground; the IMU then moves at ``w x (-r)`` where the ZUPTs say
    it is still. For each body axis the walk is run again with the ZUPTs holding the point
    ``delta_m`` along it still (:func:`moved_point`, the same windows and noise); the IMU's track
    is that point's less ``R r``, and the difference to the nominal track per ``delta_m`` is the
    sensitivity ``J(t)``: ``Cov = sigma^2 J J'``.

    Args:
        imu: the recording.
        sol: the nominal solution.
        run: ``run(imu) -> Solution`` with the nominal windows and noise.
        sigma_m: 1-sigma of each component of ``r``, m.
        delta_m: the perturbation, m.
    """
    p0 = sol.p - sol.p[0]
    J = np.empty((len(imu), 3, 3))
    for i in range(3):
        r = np.zeros(3)
        r[i] = delta_m
        s = run(moved_point(imu, r))
        Rr = s.R @ r
        J[:, :, i] = ((s.p - Rr) - (s.p[0] - Rr[0]) - p0) / delta_m
    return sigma_m**2 * np.einsum("nik,njk->nij", J, J)


__all__ = ["moved_point", "stance_point_cov", "stance_noise", "swing_density", "swing_sums", "gyro_heading_sensitivity", "gyro_heading_cov",
           "SWING_DENSITY_BOUNDS", "SPEED_SHARE_BOUNDS"]
