"""Error-state Kalman filter with ZUPT/ZARU and an RTS smoother (seed ch. 6, appendix A).

Nominal state: ``R_nb`` (quaternion ``[x,y,z,w]``), ``v``, ``p`` in n (ENU), accelerometer bias
``b_a`` and gyro bias ``b_g`` (body, SI). Sensor model: ``f~ = f + b_a + n_a``,
``w~ = w + b_g + n_g``; the mechanisation (:func:`phonenav.strapdown.nav_step`) integrates
``f^ = f~ - b_a^``, ``w^ = w~ - b_g^``. Errors are *true minus estimate* (Hallingstad):
``dp = p - p~``, ``dv = v - v~``, ``db = b - b^``, so ``df = f - f^ = -db_a - n_a``,
``dw = -db_g - n_g``. Error state ``dx = [dp, dv, eps, db_a, db_g]`` (15).

Attitude error referred to n (``attitude="n"``, ``R = (I + S(eps)) R~``)::

    d dp/dt = dv
    d dv/dt = -S(R~ f^) eps + R~ df   = -S(R~ f^) eps - R~ db_a - R~ n_a
    d eps/dt = R~ dw                  = -R~ db_g - R~ n_g

referred to the body (``attitude="b"``, ``R = R~ (I + S(eps))``)::

    d dv/dt = -R~ S(f^) eps - R~ db_a - R~ n_a
    d eps/dt = -S(w^) eps - db_g - n_g

Bias errors: ``d db/dt = -db/tau + w_b`` (``bias_model="gauss_markov"``) or ``d db/dt = w_b``
(``"random_walk"``, default: it bounds the GM wander from above over any interval and does not
let the turn-on bias decay). Driving density ``q_b^2 = 2 sigma_inst^2 / tau + RRW^2``; initial
variance ``sigma_turnon^2 + sigma_inst^2 + fixed^2``.

White-noise densities include the quantisation (``LSB^2/12`` per sample = density
``LSB^2/(12 fs)``). Scale-factor and misalignment errors are *not* observable by ZUPTs on level
moves (velocity is pinned at both ends of a move, which a constant scale error does not
disturb): they are not states here; their corner covariance is added exactly, as a common
error of all sides, by :func:`phonenav.geometry.sensor_error_covariance` (``B Sigma_E B'``).
``FilterConfig.unmodelled`` optionally covers them in the filter instead, as
acceleration-proportional white noise (:func:`_unmodelled_density`; cruder).

Continuous covariance ``dP/dt = F P + P F' + G Q G'``; discrete ``Phi = expm(F T)``,
``Qd = int_0^T Phi(s) G Q G' Phi(s)' ds`` (Van Loan; the seed's "k2dS").

Filter modes (Hallingstad's table, feedback matrix ``S*``):

- ``"feedback"`` (TKF, ``S* = I`` at every measurement epoch): the estimated errors are fed back
  into the nominal state (position, velocity, attitude via ``exp``, biases) and reset to 0.
- ``"linearized"`` (LKF, ``S* = 0``): the nominal runs free (bias estimates never fed back) and
  the error estimate ``dx`` accumulates: ``dx^- = Phi dx^+``; output ``= nominal (+) dx``.
- ``"extended"`` (EKF, linearised about the current estimate): in this error-state form the
  nominal *is* the current estimate, so it coincides with ``"feedback"`` in every state and
  covariance. The one implementation difference: ``"extended"`` feeds the attitude back as the
  exact rotation ``exp(S(eps))`` after *every* epoch (also pure time updates, where ``dx = 0``,
  so nothing changes), ``"feedback"`` with the first-order quaternion ``[eps/2, 1]``
  normalised; the two differ by ``O(|eps|^3)``.

Covariance epochs: the mechanisation (:func:`phonenav.strapdown.nav_step`, RK4) runs at every
sample; the covariance is propagated every ``cov_step`` samples (default 20; ``Phi`` from the
interval means of ``R~``, ``S(R~ f^)`` (or ``R~ S(f^)``) and ``w^``) and, inside rests, every
``rest_step`` samples (default 10) where the updates happen, plus each rest's last and middle
sample and every aiding sample. Side errors on seeded boxes do not change between covariance
steps 1 and 20 (``benchmarks/bench_filter.py`` prints the table). Updates are scalar (whitened)
Joseph-form, ``P = (I - K h') P (I - K h')' + r K K'``, in ``O(n^2)`` each (``I - K h'`` is a
rank-one update), then symmetrised.

Measurements (``dz = z - h(nominal) = h' dx + w``):

- ZUPT, ``v = 0``: ``dz = -v~``, ``h = e_v``. ``sigma^2 = rest_velocity_sigma^2 + floor``:
  the true velocity of a resting phone (0 for a phone lying still; set it for a hand-held
  one). The accelerometer white noise is in the process model, exactly as the mechanisation
  integrates it: the trapezoidal rule weighs both end samples of an interval of ``m`` samples
  by ``dt/2``, so the velocity increment has variance ``(m - 1/2) q_a^2 dt`` (used), and the
  end sample shared by two intervals is what a "white ZUPT noise ``q_a^2/(4 fs)``" would
  double count (measured: it made the normalised innovations 0.91 instead of 0.97).
  ``floor = 0.01 q_a^2/(4 fs)`` only keeps ``P_vv`` positive definite.
- ZARU, ``w = 0``: ``dz = w~_k - b_g^ = db_g + n_g``, ``h = e_bg``; one gyro sample,
  ``sigma^2 = q_g^2 fs`` (white noise incl. quantisation at the sample rate).
- heading hold (optional): the yaw at each rest epoch equals the yaw at the rest's first epoch;
  ``dz = psi_ref - psi~``, ``h = e_z`` of ``eps`` (n) or ``R~[2, :]`` (b);
  ``sigma^2 = q_g^2 (t - t_ref) + heading_floor_sigma^2`` (the reference's own error is ignored).
- aiding hook: ``(k, H, y, R)`` with ``y = H [p, v, 0, b_a, b_g] + w``, whitened by ``chol(R)``.

Initialisation at the first rest: roll/pitch from its mean specific force, yaw 0 (the n frame's
heading is the phone's initial heading), ``p = v = 0``. Leveling with an accelerometer bias
tilts the estimate by ``eps_h = (1/g) e_z x (R~ b_a)``: ``P0`` carries exactly this correlation
(``P_eps,ba = J P_ba``, ``J = S(e_z) R~ / g`` on the horizontal rows) plus the mean's noise
``q_a^2 fs / n / g^2``: the unobservable tilt/bias combination is honest from the start.

RTS smoother (error-state form consistent with the feedback): with ``C_k = P_k^+ Phi' (P_{k+1}^-)^{-1}``,
``ds_k = dx_k^+ + C_k (ds_{k+1} + fb_{k+1} - Phi dx_k^+)`` (``fb`` = what was fed back at ``k+1``,
``ds`` relative to the nominal after feedback), ``P^s_k = P_k^+ + C_k (P^s_{k+1} - P_{k+1}^-) C_k'``,
and the cross-covariance of smoothed errors ``Cov(x_j, x_k) = C_j ... C_{k-1} P^s_k`` (j < k):
the backward pass keeps ``P^s`` at the corner epochs (middle sample of each rest) and the chain
products ``C_{c_m} ... C_{c_{m+1}-1}`` between consecutive corners, from which the joint corner
covariance (3K x 3K) is assembled. Between epochs the smoothed error is interpolated linearly.
Storage is per epoch (packed P^+, P^-, 22 segment means; Phi is recomputed in the backward
pass), never per sample: 1e6 samples take ~630 MB peak, filter and smoother ~1e6 samples/s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np
from scipy.linalg import expm

from .frames import GRAVITY, dcm_to_quat, quat_to_dcm, skew
from .data import ImuData
from .strapdown import nav_step

NX = 15
NW = 12
IP, IV, IE, IBA, IBG = 0, 3, 6, 9, 12

MODES = ("feedback", "linearized", "extended")
ATTITUDE_FRAMES = ("n", "b")
DISCRETIZATIONS = ("van_loan", "first_order")
BIAS_MODELS = ("random_walk", "gauss_markov")
#: ZUPT variance floor, as a fraction of the end-sample variance q_a^2/(4 fs) (numerical only).
ZUPT_FLOOR = 0.01


# ------------------------------------------------------------------------------------------------
# Noise model from the sensor profile


def _get(profile, name, default=0.0):
    return getattr(profile, name, default) if profile is not None else default


def _fs(profile, which):
    return float(_get(profile, f"{which}_rate_hz", 100.0) or 100.0)


def white_density(profile, which: str) -> float:
    """White-noise density of ``which`` ("accel" | "gyro") incl. quantisation, SI per sqrt(Hz).

    ``q^2 = density^2 + LSB^2 / (12 fs)``: rounding to the LSB adds a per-sample variance
    ``LSB^2/12``, i.e. a density ``LSB^2/(12 fs)`` for a white sequence at ``fs``.
    """
    d = float(_get(profile, f"{which}_noise_density"))
    lsb = float(_get(profile, f"{which}_resolution"))
    return math.sqrt(d * d + lsb * lsb / (12.0 * _fs(profile, which)))


def bias_driving_density(profile, which: str) -> float:
    """Bias driving density ``sqrt(2 sigma_inst^2 / tau + RRW^2)`` (SI per sqrt(Hz))."""
    s = float(_get(profile, f"{which}_bias_instability"))
    tau = float(_get(profile, f"{which}_bias_tau", 100.0) or 100.0)
    rrw = float(_get(profile, f"{which}_rate_random_walk"))
    return math.sqrt(2.0 * s * s / tau + rrw * rrw)


def bias_initial_sigma(profile, which: str) -> float:
    """Initial bias 1-sigma: turn-on, instability and the (unknown to the filter) fixed part."""
    s0 = float(_get(profile, f"{which}_bias_sigma"))
    si = float(_get(profile, f"{which}_bias_instability"))
    fixed = np.asarray(_get(profile, f"{which}_bias_fixed", (0.0, 0.0, 0.0)), float)
    return math.sqrt(s0 * s0 + si * si + float(np.max(fixed**2)) if fixed.size else 0.0)


def _unmodelled_density(profile, which: str, rate_hz: float) -> float:
    """Relative density for scale + misalignment errors, (1/sqrt(Hz)).

    The error ``(dS + dM) f`` of a dynamic specific force ``f_dyn`` has variance per axis
    ``(sigma_s^2 + 2 sigma_m^2) |f_dyn|^2``. It is modelled as white noise of density
    ``sqrt(sigma_s^2 + 2 sigma_m^2) |f_dyn| sqrt(T_c)`` with ``T_c`` the correlation time of the
    motion (one move, ``T_c = 2 s``): same variance of the velocity error accumulated over a move.
    """
    s = float(_get(profile, f"{which}_scale_sigma"))
    m = float(_get(profile, f"{which}_misalignment_sigma"))
    return math.sqrt(s * s + 2.0 * m * m) * math.sqrt(2.0)


# ------------------------------------------------------------------------------------------------
# Continuous error model and discretisation (public, numpy)


def error_model(R, f_b, w_b, profile, attitude: str = "n", bias_model: str = "random_walk"):
    """Continuous error model at ``R_nb`` ``R``, corrected specific force ``f_b`` and rate ``w_b``.

    Returns ``(F (15,15), G (15,12), Q (12,12))`` for ``d dx/dt = F dx + G w``,
    ``w = [n_a, n_g, w_ba, w_bg]`` with ``E[w w'] = Q delta(t - s)`` (densities squared).
    """
    if attitude not in ATTITUDE_FRAMES:
        raise ValueError(f"attitude must be one of {ATTITUDE_FRAMES}, got {attitude!r}")
    R = np.asarray(R, float)
    f_b = np.asarray(f_b, float)
    w_b = np.asarray(w_b, float)
    F = np.zeros((NX, NX))
    G = np.zeros((NX, NW))
    F[IP:IP + 3, IV:IV + 3] = np.eye(3)
    F[IV:IV + 3, IBA:IBA + 3] = -R
    G[IV:IV + 3, 0:3] = -R
    G[IBA:IBA + 3, 6:9] = np.eye(3)
    G[IBG:IBG + 3, 9:12] = np.eye(3)
    if attitude == "n":
        F[IV:IV + 3, IE:IE + 3] = -skew(R @ f_b)
        F[IE:IE + 3, IBG:IBG + 3] = -R
        G[IE:IE + 3, 3:6] = -R
    else:
        F[IV:IV + 3, IE:IE + 3] = -R @ skew(f_b)
        F[IE:IE + 3, IE:IE + 3] = -skew(w_b)
        F[IE:IE + 3, IBG:IBG + 3] = -np.eye(3)
        G[IE:IE + 3, 3:6] = -np.eye(3)
    if bias_model == "gauss_markov":
        F[IBA:IBA + 3, IBA:IBA + 3] = -np.eye(3) / float(_get(profile, "accel_bias_tau", 100.0))
        F[IBG:IBG + 3, IBG:IBG + 3] = -np.eye(3) / float(_get(profile, "gyro_bias_tau", 100.0))
    q = np.array([white_density(profile, "accel"), white_density(profile, "gyro"),
                  bias_driving_density(profile, "accel"), bias_driving_density(profile, "gyro")])
    Q = np.diag(np.repeat(q**2, 3))
    return F, G, Q


def discretize(F, G, Q, dt: float, method: str = "van_loan"):
    """Discretise ``d dx/dt = F dx + G w``, ``E[w w'] = Q delta``, over ``dt`` -> ``(Phi, Qd)``.

    ``van_loan``: ``expm([[-F, G Q G'], [0, F']] dt) = [[., M12], [0, M22]]``, ``Phi = M22'``,
    ``Qd = Phi M12`` (exact). ``first_order``: ``Phi = I + F dt``, ``Qd = G Q G' dt``.
    """
    F = np.asarray(F, float)
    n = F.shape[0]
    GQG = np.asarray(G, float) @ np.asarray(Q, float) @ np.asarray(G, float).T
    if method == "first_order":
        return np.eye(n) + F * dt, GQG * dt
    if method != "van_loan":
        raise ValueError(f"method must be one of {DISCRETIZATIONS}, got {method!r}")
    A = np.zeros((2 * n, 2 * n))
    A[:n, :n] = -F
    A[:n, n:] = GQG
    A[n:, n:] = F.T
    M = expm(A * dt)
    Phi = M[n:, n:].T
    Qd = Phi @ M[:n, n:]
    return Phi, 0.5 * (Qd + Qd.T)


# ------------------------------------------------------------------------------------------------
# Numba kernels


@numba.njit(cache=True, inline="always")
def _quat_to_R(q, R):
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


@numba.njit(cache=True)
def _rotate_quat(q, e, left, exact):
    """``q <- dq(e) (x) q`` (left, n frame) or ``q (x) dq(e)`` (body); dq exact or first order."""
    th = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    if exact and th > 1e-12:
        s = math.sin(0.5 * th) / th
        ax, ay, az, aw = e[0] * s, e[1] * s, e[2] * s, math.cos(0.5 * th)
    else:
        ax, ay, az, aw = 0.5 * e[0], 0.5 * e[1], 0.5 * e[2], 1.0
    if left:
        px, py, pz, pw = ax, ay, az, aw
        rx, ry, rz, rw = q[0], q[1], q[2], q[3]
    else:
        px, py, pz, pw = q[0], q[1], q[2], q[3]
        rx, ry, rz, rw = ax, ay, az, aw
    x = pw * rx + rw * px + py * rz - pz * ry
    y = pw * ry + rw * py + pz * rx - px * rz
    z = pw * rz + rw * pz + px * ry - py * rx
    w = pw * rw - px * rx - py * ry - pz * rz
    inv = 1.0 / math.sqrt(x * x + y * y + z * z + w * w)
    q[0], q[1], q[2], q[3] = x * inv, y * inv, z * inv, w * inv


@numba.njit(cache=True)
def _build_F(seg, att_b, decay_a, decay_g, F):
    """F from the segment means ``seg = [Rm (9), A (9), wm (3), T]`` (A = v-eps block)."""
    F[:, :] = 0.0
    for i in range(3):
        F[i, 3 + i] = 1.0
        F[9 + i, 9 + i] = -decay_a
        F[12 + i, 12 + i] = -decay_g
        for j in range(3):
            F[3 + i, 6 + j] = seg[9 + 3 * i + j]
            F[3 + i, 9 + j] = -seg[3 * i + j]
    if att_b:
        wx, wy, wz = seg[18], seg[19], seg[20]
        F[6, 7] = wz
        F[6, 8] = -wy
        F[7, 6] = -wz
        F[7, 8] = wx
        F[8, 6] = wy
        F[8, 7] = -wx
        for i in range(3):
            F[6 + i, 12 + i] = -1.0
    else:
        for i in range(3):
            for j in range(3):
                F[6 + i, 12 + j] = -seg[3 * i + j]


@numba.njit(cache=True)
def _discrete(F, qc, T, order, Phi, Qd):
    """Phi = sum_{k<=3} (F T)^k / k!; Qd = Van Loan integral to third order in T (order 3)
    or ``Phi = I + F T``, ``Qd = Qc T`` (order 1). ``qc`` (15,) is the diagonal of G Q G'."""
    n = F.shape[0]
    if order == 1:
        for i in range(n):
            for j in range(n):
                Phi[i, j] = F[i, j] * T
                Qd[i, j] = 0.0
            Phi[i, i] += 1.0
            Qd[i, i] = qc[i] * T
        return
    F2 = np.empty((n, n))
    F3 = np.empty((n, n))
    FQ = np.empty((n, n))
    FQF = np.empty((n, n))
    np.dot(F, F, F2)
    np.dot(F2, F, F3)
    for i in range(n):
        for j in range(n):
            FQ[i, j] = F[i, j] * qc[j]
    np.dot(FQ, F.T, FQF)
    T2 = T * T / 2.0
    T3 = T * T * T / 6.0
    for i in range(n):
        for j in range(n):
            Phi[i, j] = F[i, j] * T + F2[i, j] * T2 + F3[i, j] * T3
            Qd[i, j] = ((FQ[i, j] + FQ[j, i]) * T2
                        + (F2[i, j] * qc[j] + F2[j, i] * qc[i] + 2.0 * FQF[i, j]) * T3)
        Phi[i, i] += 1.0
        Qd[i, i] += qc[i] * T


@numba.njit(cache=True)
def _phi(F, T, order, Phi):
    """``Phi`` as in :func:`_discrete` without ``Qd`` (the smoother needs only ``Phi``)."""
    n = F.shape[0]
    if order == 1:
        for i in range(n):
            for j in range(n):
                Phi[i, j] = F[i, j] * T
            Phi[i, i] += 1.0
        return
    F2 = np.empty((n, n))
    F3 = np.empty((n, n))
    np.dot(F, F, F2)
    np.dot(F2, F, F3)
    T2 = T * T / 2.0
    T3 = T * T * T / 6.0
    for i in range(n):
        for j in range(n):
            Phi[i, j] = F[i, j] * T + F2[i, j] * T2 + F3[i, j] * T3
        Phi[i, i] += 1.0


@numba.njit(cache=True)
def _joseph(P, dx, h, innov, r):
    """Scalar Joseph update ``P <- (I - K h') P (I - K h')' + r K K'``; returns predicted var."""
    n = P.shape[0]
    u = np.dot(P, h)
    s = 0.0
    for i in range(n):
        s += h[i] * u[i]
    s += r
    K = u / s
    dz = innov
    for i in range(n):
        dz -= h[i] * dx[i]
    for i in range(n):
        dx[i] += K[i] * dz
    B = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            B[i, j] = P[i, j] - K[i] * u[j]
    c = np.dot(B, h)
    for i in range(n):
        for j in range(n):
            P[i, j] = B[i, j] - c[i] * K[j] + r * K[i] * K[j]
    for i in range(n):
        for j in range(i + 1, n):
            a = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = a
            P[j, i] = a
    return s, dz


@numba.njit(cache=True)
def _pack(P, out):
    n = P.shape[0]
    k = 0
    for i in range(n):
        for j in range(i, n):
            out[k] = P[i, j]
            k += 1


@numba.njit(cache=True)
def _unpack(v, P):
    n = P.shape[0]
    k = 0
    for i in range(n):
        for j in range(i, n):
            P[i, j] = v[k]
            P[j, i] = v[k]
            k += 1


@numba.njit(cache=True)
def _yaw(q):
    x, y, z, w = q[0], q[1], q[2], q[3]
    return math.atan2(2.0 * (x * y + z * w), 1.0 - 2.0 * (y * y + z * z))


@numba.njit(cache=True)
def _forward(t, acc, gyr, ep_idx, ep_flag, q0, v0, p0, ba0, bg0, P0, g_n, qc, decay_a, decay_g,
             att_b, mode, order, r_zupt, r_zaru, head_q2, head_floor2, k_sf2,
             aid_k, aid_h, aid_z, aid_r, cov_only,
             q_out, v_out, p_out, ep_Ppost, ep_Pprior, ep_seg, ep_dx, ep_dxp, ep_fb, ep_b,
             ep_innov, ep_innov_var):
    """Forward pass. mode: 0 feedback, 1 linearized, 2 extended. ep_flag bits: 1 ZUPT, 2 ZARU,
    4 heading hold, 8 heading reference (first epoch of a rest)."""
    n = NX
    E = ep_idx.shape[0]
    q = q0.copy()
    v = v0.copy()
    p = p0.copy()
    ba = ba0.copy()
    bg = bg0.copy()
    P = P0.copy()
    dx = np.zeros(n)
    R = np.empty((3, 3))
    F = np.empty((n, n))
    Phi = np.empty((n, n))
    Qd = np.empty((n, n))
    W = np.empty((n, n))
    P2 = np.empty((n, n))
    seg = np.zeros(22)
    h = np.zeros(n)
    f0 = np.empty(3)
    f1 = np.empty(3)
    w0 = np.empty(3)
    w1 = np.empty(3)
    s_nom = np.zeros(n)
    qs = qc.copy()
    feedback = mode != 1
    exact = mode == 2
    yaw_ref = 0.0
    t_ref = t[0]
    na = 0
    n_aid = aid_k.shape[0]
    i0 = ep_idx[0]
    if not cov_only:
        q_out[i0, :] = q
        v_out[i0, :] = v
        p_out[i0, :] = p
    _pack(P, ep_Ppost[0])
    _pack(P, ep_Pprior[0])
    ep_dx[0, :] = 0.0
    ep_fb[0, :] = 0.0
    ep_b[0, 0:3] = ba
    ep_b[0, 3:6] = bg
    while na < n_aid and aid_k[na] <= i0:
        na += 1
    for e in range(1, E):
        k0 = ep_idx[e - 1]
        k1 = ep_idx[e]
        seg[:] = 0.0
        ax_ = 0.0
        ay_ = 0.0
        az_ = 0.0
        for i in range(k0, k1):
            dt = t[i + 1] - t[i]
            for j in range(3):
                f0[j] = acc[i, j] - ba[j]
                f1[j] = acc[i + 1, j] - ba[j]
                w0[j] = gyr[i, j] - bg[j]
                w1[j] = gyr[i + 1, j] - bg[j]
            _quat_to_R(q, R)
            # interval means of R, -S(R f) (n) or -R S(f) (b), w; weight dt
            fm0 = 0.5 * (f0[0] + f1[0])
            fm1 = 0.5 * (f0[1] + f1[1])
            fm2 = 0.5 * (f0[2] + f1[2])
            for a in range(3):
                for b in range(3):
                    seg[3 * a + b] += dt * R[a, b]
            if att_b:
                for a in range(3):
                    # -(R S(f))[a, :] = -[R[a,1] f2 - R[a,2] f1, R[a,2] f0 - R[a,0] f2, R[a,0] f1 - R[a,1] f0]
                    seg[9 + 3 * a + 0] -= dt * (R[a, 1] * fm2 - R[a, 2] * fm1)
                    seg[9 + 3 * a + 1] -= dt * (R[a, 2] * fm0 - R[a, 0] * fm2)
                    seg[9 + 3 * a + 2] -= dt * (R[a, 0] * fm1 - R[a, 1] * fm0)
                seg[18] += dt * 0.5 * (w0[0] + w1[0])
                seg[19] += dt * 0.5 * (w0[1] + w1[1])
                seg[20] += dt * 0.5 * (w0[2] + w1[2])
            rf0 = R[0, 0] * fm0 + R[0, 1] * fm1 + R[0, 2] * fm2
            rf1 = R[1, 0] * fm0 + R[1, 1] * fm1 + R[1, 2] * fm2
            rf2 = R[2, 0] * fm0 + R[2, 1] * fm1 + R[2, 2] * fm2
            ax_ += dt * (rf0 + g_n[0]) ** 2
            ay_ += dt * (rf1 + g_n[1]) ** 2
            az_ += dt * (rf2 + g_n[2]) ** 2
            if not att_b:
                # -S(rf)
                seg[9 + 1] += dt * rf2
                seg[9 + 2] -= dt * rf1
                seg[9 + 3] -= dt * rf2
                seg[9 + 5] += dt * rf0
                seg[9 + 6] += dt * rf1
                seg[9 + 7] -= dt * rf0
            nav_step(q, v, p, w0, w1, f0, f1, dt, g_n)
            if not cov_only and i + 1 < k1:
                q_out[i + 1, :] = q
                v_out[i + 1, :] = v
                p_out[i + 1, :] = p
        T = t[k1] - t[k0]
        for j in range(21):
            seg[j] /= T
        seg[21] = T
        ep_seg[e, :] = seg
        _build_F(seg, att_b, decay_a, decay_g, F)
        a2 = (ax_ + ay_ + az_) / T
        # trapezoidal integration of white samples: the two end samples weigh dt/2, so the
        # velocity increment over m samples has variance (m - 1/2) q^2 dt, not m q^2 dt
        trap = 1.0 - 0.5 / (k1 - k0)
        for j in range(3):
            qs[3 + j] = qc[3 + j] * trap + k_sf2 * a2
        _discrete(F, qs, T, order, Phi, Qd)
        np.dot(Phi, P, W)
        np.dot(W, Phi.T, P2)
        for i in range(n):
            P[i, i] = P2[i, i] + Qd[i, i]
            for j in range(i + 1, n):
                a = 0.5 * (P2[i, j] + P2[j, i]) + 0.5 * (Qd[i, j] + Qd[j, i])
                P[i, j] = a
                P[j, i] = a
        dx = np.dot(Phi, dx)
        ep_dxp[e, :] = dx
        _pack(P, ep_Pprior[e])
        flag = ep_flag[e]
        updated = False
        if flag & 1:
            for j in range(3):
                ep_innov[e, j] = -v[j] - dx[3 + j]
                ep_innov_var[e, j] = P[3 + j, 3 + j] + r_zupt[j]
            for j in range(3):
                h[:] = 0.0
                h[3 + j] = 1.0
                _joseph(P, dx, h, -v[j], r_zupt[j])
            updated = True
        if flag & 2:
            for j in range(3):
                h[:] = 0.0
                h[12 + j] = 1.0
                _joseph(P, dx, h, gyr[k1, j] - bg[j], r_zaru[j])
            updated = True
        if flag & 8:
            yaw_ref = _yaw(q)
            t_ref = t[k1]
        elif flag & 4:
            h[:] = 0.0
            if att_b:
                _quat_to_R(q, R)
                for j in range(3):
                    h[6 + j] = R[2, j]
            else:
                h[8] = 1.0
            d = yaw_ref - _yaw(q)
            d = (d + math.pi) % (2.0 * math.pi) - math.pi
            _joseph(P, dx, h, d, head_q2 * (t[k1] - t_ref) + head_floor2)
            updated = True
        while na < n_aid and aid_k[na] == k1:
            for j in range(3):
                s_nom[j] = p[j]
                s_nom[3 + j] = v[j]
                s_nom[6 + j] = 0.0
                s_nom[9 + j] = ba[j]
                s_nom[12 + j] = bg[j]
            pred = 0.0
            for j in range(n):
                pred += aid_h[na, j] * s_nom[j]
            _joseph(P, dx, aid_h[na], aid_z[na] - pred, aid_r[na])
            updated = True
            na += 1
        if updated and feedback:
            for j in range(3):
                p[j] += dx[j]
                v[j] += dx[3 + j]
                ba[j] += dx[9 + j]
                bg[j] += dx[12 + j]
            _rotate_quat(q, dx[6:9], not att_b, exact)
            ep_fb[e, :] = dx
            dx[:] = 0.0
        else:
            ep_fb[e, :] = 0.0
        ep_dx[e, :] = dx
        _pack(P, ep_Ppost[e])
        ep_b[e, 0:3] = ba
        ep_b[e, 3:6] = bg
        if not cov_only:
            q_out[k1, :] = q
            v_out[k1, :] = v
            p_out[k1, :] = p
    return P




@numba.njit(cache=True)
def _chol_solve(A, B):
    """Solve ``A X = B`` for SPD ``A`` (n,n) by Cholesky; B (n,m). Returns X."""
    n = A.shape[0]
    m = B.shape[1]
    L = np.zeros((n, n))
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if s <= 0.0:
            s = 1e-300
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    X = B.copy()
    for c in range(m):
        for i in range(n):
            s = X[i, c]
            for k in range(i):
                s -= L[i, k] * X[k, c]
            X[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):
            s = X[i, c]
            for k in range(i + 1, n):
                s -= L[k, i] * X[k, c]
            X[i, c] = s / L[i, i]
    return X


@numba.njit(cache=True)
def _backward(ep_Ppost, ep_Pprior, ep_seg, ep_dx, ep_fb, att_b, decay_a, decay_g, order, qc,
              corner_ep, ep_ds, ep_sd, Pc, chain):
    """RTS backward pass over the epochs; fills smoothed errors ``ep_ds``, their std ``ep_sd``,
    the smoothed covariance ``Pc`` and the chain products ``chain`` at the corner epochs."""
    n = NX
    E = ep_Ppost.shape[0]
    K = corner_ep.shape[0]
    Ps = np.empty((n, n))
    Pp = np.empty((n, n))
    Pr = np.empty((n, n))
    F = np.empty((n, n))
    Phi = np.empty((n, n))
    W = np.empty((n, n))
    A = np.eye(n)
    _unpack(ep_Ppost[E - 1], Ps)
    ds = ep_dx[E - 1].copy()
    ep_ds[E - 1, :] = ds
    for i in range(n):
        ep_sd[E - 1, i] = math.sqrt(max(Ps[i, i], 0.0))
    m = K - 1
    if m >= 0 and corner_ep[m] == E - 1:
        Pc[m] = Ps
        chain[m] = A
        m -= 1
    for e in range(E - 2, -1, -1):
        _unpack(ep_Ppost[e], Pp)
        _unpack(ep_Pprior[e + 1], Pr)
        _build_F(ep_seg[e + 1], att_b, decay_a, decay_g, F)
        _phi(F, ep_seg[e + 1, 21], order, Phi)
        np.dot(Phi, Pp, W)
        Ct = _chol_solve(Pr, W)
        C = np.ascontiguousarray(Ct.T)
        r = ds + ep_fb[e + 1] - np.dot(Phi, ep_dx[e])
        ds = ep_dx[e] + np.dot(C, r)
        Ps = Pp + np.dot(np.dot(C, Ps - Pr), Ct)
        for i in range(n):
            for j in range(i + 1, n):
                a = 0.5 * (Ps[i, j] + Ps[j, i])
                Ps[i, j] = a
                Ps[j, i] = a
        ep_ds[e, :] = ds
        for i in range(n):
            ep_sd[e, i] = math.sqrt(max(Ps[i, i], 0.0))
        if m >= 0:
            A = np.dot(C, A)
            if corner_ep[m] == e:
                Pc[m] = Ps
                chain[m] = A
                A = np.eye(n)
                m -= 1


@numba.njit(cache=True)
def _apply(ep_idx, ep_err0, ep_err1, ep_sd, ep_b, att_b, q_nom, v_nom, p_nom, q, v, p, ba, bg, sd):
    """Per-sample state = nominal (+) error, error interpolated linearly from ``ep_err0[e]`` (at
    epoch e, rel. the nominal there) to ``ep_err1[e+1]`` (at epoch e+1, rel. the nominal before
    feedback); std interpolated the same way. ``sd`` may be (0, 15) to skip."""
    E = ep_idx.shape[0]
    err = np.empty(15)
    do_sd = sd.shape[0] > 0
    for e in range(E):
        k1 = ep_idx[e]
        k0 = ep_idx[e - 1] if e > 0 else k1
        lo = k0 + 1 if e > 0 else k1
        for i in range(lo, k1 + 1):
            if i == k1:
                for j in range(15):
                    err[j] = ep_err0[e, j]
                bsrc = e
                w = 1.0
            else:
                w = (i - k0) / (k1 - k0)
                for j in range(15):
                    err[j] = (1.0 - w) * ep_err0[e - 1, j] + w * ep_err1[e, j]
                bsrc = e - 1
            for j in range(3):
                p[i, j] = p_nom[i, j] + err[j]
                v[i, j] = v_nom[i, j] + err[3 + j]
                if ba.shape[0] > 0:
                    ba[i, j] = ep_b[bsrc, j] + err[9 + j]
                    bg[i, j] = ep_b[bsrc, 3 + j] + err[12 + j]
            if q.shape[0] > 0:
                q[i, :] = q_nom[i, :]
                _rotate_quat(q[i], err[6:9], not att_b, False)
            if do_sd:
                if i == k1 or e == 0:
                    for j in range(15):
                        sd[i, j] = ep_sd[e, j]
                else:
                    for j in range(15):
                        sd[i, j] = (1.0 - w) * ep_sd[e - 1, j] + w * ep_sd[e, j]


@numba.njit(cache=True)
def _corner_pos_cov(chain, Pc, out):
    """Joint covariance of the corner positions: Cov(p_m, p_l) = [chain_m ... chain_{l-1} Pc_l]_pp."""
    K = Pc.shape[0]
    B = np.empty((3, 15))
    for m in range(K):
        for a in range(3):
            for b in range(3):
                out[3 * m + a, 3 * m + b] = Pc[m, a, b]
        for a in range(3):
            for b in range(15):
                B[a, b] = chain[m, a, b]
        for l in range(m + 1, K):
            X = np.dot(B, Pc[l][:, 0:3].copy())
            for a in range(3):
                for b in range(3):
                    out[3 * m + a, 3 * l + b] = X[a, b]
                    out[3 * l + b, 3 * m + a] = X[a, b]
            if l + 1 < K:
                B = np.dot(B, chain[l])


# ------------------------------------------------------------------------------------------------
# Public API


@dataclass
class FilterConfig:
    """Filter settings.

    Attributes:
        attitude: attitude error referred to ``"n"`` or ``"b"`` (appendix A).
        mode: ``"feedback"`` (TKF), ``"linearized"`` (LKF) or ``"extended"`` (EKF).
        discretization: ``"van_loan"`` (third-order exact series of the Van Loan integral; exact
            ``Phi`` for the n-frame model with random-walk biases) or ``"first_order"``.
        bias_model: ``"random_walk"`` or ``"gauss_markov"``.
        cov_step: covariance propagation every this many samples (plus all rest/aiding epochs).
        rest_step: measurement updates every this many samples inside a rest (decimation).
        rest_update: ``"all"`` epochs of a rest, or only its ``"start"`` (the seed's pseudocode).
        zupt, zaru, heading_hold: measurement switches.
        rest_velocity_sigma: 1-sigma of the true velocity of a "resting" phone, m/s (table or
            hand micro-motion; 0 for a perfectly still phone, e.g. simulated true rests).
        heading_floor_sigma: rad, floor of the heading-hold sigma.
        unmodelled: cover accelerometer scale/misalignment by acceleration-proportional white
            noise in the filter. Off by default: :func:`phonenav.geometry.sensor_error_covariance`
            adds their (unobservable, common to all sides) covariance to the corners exactly;
            both together would count them twice.
        init_gyro_bias_from_rest: start ``b_g^`` at the first rest's mean rate.
        sigma_p0, sigma_yaw0: initial position (m) and yaw (rad) 1-sigma (both 0 by definition
            of the n frame; tiny, to keep P positive definite).
        sigma_v0: initial velocity 1-sigma, m/s (None: the ZUPT sigma).
        sigma_att0: initial attitude 1-sigma per axis, rad, uncorrelated (None: from leveling,
            correlated with the accelerometer bias, yaw ``sigma_yaw0``; with ``R0``: 1 deg tilt).
        R0: initial ``R_nb`` (3,3) instead of leveling at the first rest.
        g: gravity, m/s^2.
        max_joint_corners: the joint corner covariance is computed eagerly up to this many rests.
    """

    attitude: str = "n"
    mode: str = "feedback"
    discretization: str = "van_loan"
    bias_model: str = "random_walk"
    cov_step: int = 20
    rest_step: int = 10
    rest_update: str = "all"
    zupt: bool = True
    zaru: bool = True
    heading_hold: bool = False
    rest_velocity_sigma: float = 0.0
    heading_floor_sigma: float = 1e-5
    unmodelled: bool = False
    init_gyro_bias_from_rest: bool = False
    sigma_p0: float = 1e-6
    sigma_yaw0: float = 1e-6
    sigma_v0: float | None = None
    sigma_att0: float | None = None
    R0: np.ndarray | None = None
    g: float = GRAVITY
    max_joint_corners: int = 1000

    def validate(self):
        for name, allowed in (("attitude", ATTITUDE_FRAMES), ("mode", MODES),
                              ("discretization", DISCRETIZATIONS), ("bias_model", BIAS_MODELS),
                              ("rest_update", ("all", "start"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"FilterConfig.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if int(self.cov_step) < 1 or int(self.rest_step) < 1:
            raise ValueError("FilterConfig.cov_step and rest_step must be >= 1")


@dataclass
class Solution:
    """Filter + smoother output. Arrays are per sample unless said otherwise.

    ``p, v, q, ba, bg`` are smoothed (forward filter when ``smooth=False``); ``std_*`` their
    1-sigma (float32; attitude in the filter's attitude frame, rad); ``p_filter``, ``v_filter`` forward
    only. ``corner_index`` (K,) middle sample of each rest, ``corners`` (K,3) positions there,
    ``corner_cov`` (3K,3K) their joint covariance (None if K > ``max_joint_corners``),
    ``corner_state_cov`` (K,15,15) the full smoothed covariance at those epochs (forward
    filter's when not smoothed), ``corners_filter`` (K,3) and ``corner_cov_filter`` (K,3,3) the
    forward filter's corners and their (marginal) covariances. ZUPT
    innovations at each ZUPT epoch: ``zupt_t`` (M,), ``zupt_innovations`` (M,3), ``zupt_std`` (M,3).
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    q: np.ndarray
    ba: np.ndarray
    bg: np.ndarray
    std_p: np.ndarray
    std_v: np.ndarray
    std_att: np.ndarray
    std_ba: np.ndarray
    std_bg: np.ndarray
    p_filter: np.ndarray
    v_filter: np.ndarray
    rests: np.ndarray
    corner_index: np.ndarray
    corners: np.ndarray
    corner_cov: np.ndarray | None
    corner_state_cov: np.ndarray
    corners_filter: np.ndarray
    corner_cov_filter: np.ndarray  # (K, 3, 3)
    zupt_t: np.ndarray
    zupt_innovations: np.ndarray
    zupt_std: np.ndarray
    epoch_index: np.ndarray
    epoch_std_filter: np.ndarray
    epoch_std_smoothed: np.ndarray | None
    chain: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def R(self) -> np.ndarray:
        """(N,3,3) ``R_nb``."""
        return quat_to_dcm(self.q)

    def rest_cross_cov(self, i: int, j: int) -> np.ndarray:
        """Smoothed 15x15 ``Cov(dx at rest i, dx at rest j)`` (middle samples), ``Cov(x_i, x_j)``."""
        if self.chain is None:
            raise ValueError("cross-covariances need the smoother (smooth=True)")
        if i == j:
            return self.corner_state_cov[i].copy()
        lo, hi = min(i, j), max(i, j)
        A = np.eye(NX)
        for m in range(lo, hi):
            A = A @ self.chain[m]
        C = A @ self.corner_state_cov[hi]
        return C if i < j else C.T


def _rest_pairs(rests, n: int) -> np.ndarray:
    out = []
    for r in rests if rests is not None else []:
        if hasattr(r, "i_start"):
            a, b = int(r.i_start), int(r.i_end)
        else:
            a, b = int(r[0]), int(r[1])
        a, b = max(a, 0), min(b, n)
        if b - a >= 1:
            out.append((a, b))
    out.sort()
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def _level(f_mean: np.ndarray) -> np.ndarray:
    """R_nb with yaw 0 whose z row aligns ``f_mean`` with up: roll = atan2(fy, fz),
    pitch = atan2(-fx, sqrt(fy^2 + fz^2))."""
    from .frames import euler_to_dcm
    fx, fy, fz = f_mean
    return euler_to_dcm(np.array([math.atan2(fy, fz), math.atan2(-fx, math.hypot(fy, fz)), 0.0]))


def _aid_rows(aiding, n: int):
    """Whiten aiding measurements ``(k, H, z, R)`` into scalar rows (k, h, z, r=1)."""
    ks, hs, zs, rs = [], [], [], []
    for item in aiding or []:
        k, H, z, Rm = item
        H = np.atleast_2d(np.asarray(H, float))
        z = np.atleast_1d(np.asarray(z, float))
        Rm = np.atleast_2d(np.asarray(Rm, float))
        if H.shape[1] != NX or z.shape[0] != H.shape[0] or Rm.shape != (H.shape[0], H.shape[0]):
            raise ValueError("aiding: need H (m,15), z (m,), R (m,m)")
        if not 0 < int(k) < n:
            raise ValueError(f"aiding: sample index {k} outside 1..{n - 1}")
        Linv = np.linalg.inv(np.linalg.cholesky(Rm))
        Hw, zw = Linv @ H, Linv @ z
        for a in range(H.shape[0]):
            ks.append(int(k))
            hs.append(Hw[a])
            zs.append(zw[a])
            rs.append(1.0)
    order = np.argsort(ks, kind="stable")
    return (np.array(ks, np.int64)[order], np.array(hs, float).reshape(-1, NX)[order],
            np.array(zs, float)[order], np.array(rs, float)[order])


def _epochs(n: int, rests: np.ndarray, cfg: FilterConfig, aid_k: np.ndarray):
    """Epoch sample indices and flags; corner (middle-of-rest) indices."""
    cs = int(cfg.cov_step)
    parts = [np.arange(0, n, cs), [n - 1], aid_k]
    mids = (rests[:, 0] + rests[:, 1] - 1) // 2 if len(rests) else np.zeros(0, np.int64)
    rs = int(cfg.rest_step)
    for a, b in rests:
        parts.append(np.arange(a, b, rs))
        parts.append([b - 1])
    parts.append(mids)
    base = np.asarray(parts[0], np.int64)
    if len(rests):  # inside a rest the rest grid replaces the covariance grid
        r = np.searchsorted(rests[:, 0], base, side="right") - 1
        inside = (r >= 0) & (base < rests[np.maximum(r, 0), 1])
        parts[0] = base[~inside | (base == 0)]
    idx = np.unique(np.concatenate([np.asarray(x, np.int64) for x in parts]))
    flag = np.zeros(idx.size, np.int64)
    rest_of = np.full(idx.size, -1, np.int64)
    for r, (a, b) in enumerate(rests):
        lo, hi = np.searchsorted(idx, a), np.searchsorted(idx, b)
        rest_of[lo:hi] = r
        sel = np.arange(lo, hi)
        if cfg.rest_update == "start":
            sel = sel[:1]
        f = 0
        if cfg.zupt:
            f |= 1
        if cfg.zaru:
            f |= 2
        if cfg.heading_hold:
            f |= 4
        flag[sel] |= f
        if cfg.heading_hold and hi > lo:
            flag[lo] |= 8
    flag[0] = 0
    return idx, flag, mids.astype(np.int64), rest_of


def run_filter(imu: ImuData, rests, profile, config: FilterConfig | None = None, smooth: bool = True,
               progress=None, aiding=None, store_covariances: bool = False) -> Solution:
    """Error-state filter (+ RTS smoother) over ``imu`` with ZUPT/ZARU in ``rests``.

    Args:
        imu: the recording (accel m/s^2, gyro rad/s, one time base).
        rests: sequence of :class:`phonenav.rests.Rest` or ``(i_start, i_end)`` (end exclusive).
        profile: :class:`phonenav.imu.SensorProfile` (noise densities, biases, ...).
        config: :class:`FilterConfig`.
        smooth: run the RTS smoother (else the output is the forward filter).
        progress: optional callable ``progress(stage: str, fraction: float)``.
        aiding: list of ``(sample_index, H (m,15), y (m,), R (m,m))``: ``y = H s + w`` with
            ``s = [p, v, 0, b_a, b_g]``; the filter uses ``y - H s~ = H dx + w``.
        store_covariances: keep the forward filter's (E,15,15) covariance at every epoch in
            ``meta["epoch_P_filter"]`` (memory: 1.8 kB per epoch).
    """
    cfg = config or FilterConfig()
    cfg.validate()
    n = len(imu)
    t, acc, gyr = imu.t, imu.accel, imu.gyro
    rp = _rest_pairs(rests, n)
    att_b = cfg.attitude == "b"
    mode = MODES.index(cfg.mode)
    order = 3 if cfg.discretization == "van_loan" else 1
    fs = imu.rate_hz
    if progress:
        progress("setup", 0.0)

    # --- noise (module docstring); rest measurement noise
    # floors keep P positive definite for an error-free ("ideal") profile
    qa = max(white_density(profile, "accel"), 1e-7)
    qg = max(white_density(profile, "gyro"), 1e-9)
    qba = max(bias_driving_density(profile, "accel"), 1e-9)
    qbg = max(bias_driving_density(profile, "gyro"), 1e-11)
    qc = np.zeros(NX)
    qc[IV:IV + 3] = qa * qa
    qc[IE:IE + 3] = qg * qg
    qc[IBA:IBA + 3] = qba * qba
    qc[IBG:IBG + 3] = qbg * qbg
    gm = cfg.bias_model == "gauss_markov"
    decay_a = 1.0 / float(_get(profile, "accel_bias_tau", 100.0)) if gm else 0.0
    decay_g = 1.0 / float(_get(profile, "gyro_bias_tau", 100.0)) if gm else 0.0
    k_sf2 = _unmodelled_density(profile, "accel", fs) ** 2 if cfg.unmodelled else 0.0
    # ZUPT: the velocity of a resting phone (rest_velocity_sigma); the accelerometer white noise
    # is all in the process noise ((m - 1/2) q^2 dt per interval, see _forward), plus a floor.
    sig_zupt = math.sqrt(cfg.rest_velocity_sigma**2 + ZUPT_FLOOR * qa * qa / (4.0 * fs))
    r_zupt = np.full(3, sig_zupt**2)
    # ZARU: one gyro sample at fs (white noise incl. quantisation)
    r_zaru = np.full(3, qg * qg * fs)

    # --- initialisation at the first rest
    ba0 = np.zeros(3)
    bg0 = np.zeros(3)
    sa0 = max(bias_initial_sigma(profile, "accel"), 1e-7)
    sg0 = max(bias_initial_sigma(profile, "gyro"), 1e-9)
    g = float(cfg.g)
    if len(rp):
        a, b = rp[0]
        f_mean = acc[a:b].mean(axis=0)
        n0 = b - a
    else:
        f_mean = np.array([0.0, 0.0, g])
        n0 = 1
    R0 = np.asarray(cfg.R0, float) if cfg.R0 is not None else _level(f_mean)
    if cfg.init_gyro_bias_from_rest and len(rp):
        bg0 = gyr[rp[0, 0]:rp[0, 1]].mean(axis=0)
        sg0 = math.sqrt(qg * qg * fs / n0 + qbg * qbg * n0 / fs)
    q0 = dcm_to_quat(R0)
    P0 = np.zeros((NX, NX))
    P0[IP:IP + 3, IP:IP + 3] = np.eye(3) * cfg.sigma_p0**2
    sv0 = sig_zupt if cfg.sigma_v0 is None else cfg.sigma_v0
    P0[IV:IV + 3, IV:IV + 3] = np.eye(3) * max(sv0, 1e-9) ** 2
    P0[IBA:IBA + 3, IBA:IBA + 3] = np.eye(3) * sa0**2
    P0[IBG:IBG + 3, IBG:IBG + 3] = np.eye(3) * sg0**2
    # leveling: eps_h = (1/g) e_z x (R0 (b_a + mean noise)); yaw known by definition (n frame)
    if cfg.R0 is None:
        J = np.zeros((3, 3))
        J[0, 1], J[1, 0] = -1.0 / g, 1.0 / g
        Ja = J @ R0
        noise_var = qa * qa * fs / n0
        Pee = Ja @ P0[IBA:IBA + 3, IBA:IBA + 3] @ Ja.T + noise_var / g**2 * np.diag([1.0, 1.0, 0.0])
        Pea = Ja @ P0[IBA:IBA + 3, IBA:IBA + 3]
    else:
        Pee = np.diag([1.0, 1.0, 0.0]) * np.radians(1.0) ** 2
        Pea = np.zeros((3, 3))
    Pee[2, 2] += cfg.sigma_yaw0**2
    if cfg.sigma_att0 is not None:
        Pee = np.eye(3) * cfg.sigma_att0**2
        Pea = np.zeros((3, 3))
    if att_b:  # eps_b = R0' eps_n
        Pee = R0.T @ Pee @ R0
        Pea = R0.T @ Pea
    P0[IE:IE + 3, IE:IE + 3] = Pee
    P0[IE:IE + 3, IBA:IBA + 3] = Pea
    P0[IBA:IBA + 3, IE:IE + 3] = Pea.T

    aid_k, aid_h, aid_z, aid_r = _aid_rows(aiding, n)
    ep_idx, ep_flag, mids, rest_of = _epochs(n, rp, cfg, aid_k)
    E = ep_idx.size
    np_ = NX * (NX + 1) // 2
    ep_Ppost = np.empty((E, np_))
    ep_Pprior = np.empty((E, np_))
    ep_seg = np.zeros((E, 22))
    ep_dx = np.zeros((E, NX))
    ep_dxp = np.zeros((E, NX))
    ep_fb = np.zeros((E, NX))
    ep_b = np.zeros((E, 6))
    ep_innov = np.zeros((E, 3))
    ep_ivar = np.ones((E, 3))
    q_nom = np.empty((n, 4))
    v_nom = np.empty((n, 3))
    p_nom = np.empty((n, 3))
    g_n = np.array([0.0, 0.0, -g])
    head_q2 = qg * qg
    if progress:
        progress("filter", 0.0)
    tic = time.perf_counter()
    cpu = time.process_time()
    P_final = _forward(t, acc, gyr, ep_idx, ep_flag, q0, np.zeros(3), np.zeros(3), ba0, bg0, P0, g_n, qc,
             decay_a, decay_g, att_b, mode, order, r_zupt, r_zaru, head_q2,
             cfg.heading_floor_sigma**2, k_sf2, aid_k, aid_h, aid_z, aid_r, False,
             q_nom, v_nom, p_nom, ep_Ppost, ep_Pprior, ep_seg, ep_dx, ep_dxp, ep_fb, ep_b,
             ep_innov, ep_ivar)
    ep_sd_f = np.sqrt(np.maximum(_diag_packed(ep_Ppost), 0.0))
    extra = {"P_final": P_final}
    if store_covariances:
        Pall = np.empty((E, NX, NX))
        for e in range(E):
            _unpack(ep_Ppost[e], Pall[e])
        extra["epoch_P_filter"] = Pall
    empty = np.zeros((0, 3))
    p_f = np.empty((n, 3))
    v_f = np.empty((n, 3))
    _apply(ep_idx, ep_dx, ep_dxp, ep_sd_f, ep_b, att_b, q_nom, v_nom, p_nom, np.zeros((0, 4)),
           v_f, p_f, empty, empty, np.zeros((0, NX)))
    corner_ep = np.searchsorted(ep_idx, mids)
    t_filter = time.perf_counter() - tic
    c_filter = time.process_time() - cpu
    tic = time.perf_counter()
    cpu = time.process_time()
    K = mids.size
    Pf = np.empty((K, NX, NX))
    for m in range(K):
        _unpack(ep_Ppost[corner_ep[m]], Pf[m])
    corners_f = p_f[mids] if K else np.zeros((0, 3))
    cov_f = np.ascontiguousarray(Pf[:, :3, :3])
    if progress:
        progress("smoother", 0.0)

    chain = None
    ep_sd_s = None
    if smooth:
        ep_ds = np.zeros((E, NX))
        ep_sd_s = np.zeros((E, NX))
        Pc = np.zeros((K, NX, NX))
        chain = np.zeros((K, NX, NX))
        _backward(ep_Ppost, ep_Pprior, ep_seg, ep_dx, ep_fb, att_b, decay_a, decay_g, order, qc,
                  corner_ep.astype(np.int64), ep_ds, ep_sd_s, Pc, chain)
        err1 = ep_ds + ep_fb
        sd_src, err0 = ep_sd_s, ep_ds
    else:
        Pc = Pf
        err0, err1, sd_src = ep_dx, ep_dxp, ep_sd_f
    del ep_Pprior, ep_Ppost
    q, p, v = q_nom, p_nom, v_nom  # in place: sample i reads the nominal at i, then overwrites it
    ba = np.empty((n, 3))
    bg = np.empty((n, 3))
    sd = np.empty((n, NX), np.float32)
    _apply(ep_idx, err0, err1, sd_src, ep_b, att_b, q_nom, v_nom, p_nom, q, v, p, ba, bg, sd)
    corners = p[mids] if K else np.zeros((0, 3))
    corner_cov = None
    if smooth and K <= cfg.max_joint_corners:
        corner_cov = np.zeros((3 * K, 3 * K))
        if K:
            _corner_pos_cov(chain, Pc, corner_cov)
    elif not smooth and K <= cfg.max_joint_corners:
        corner_cov = np.zeros((3 * K, 3 * K))
        for m in range(K):
            corner_cov[3 * m:3 * m + 3, 3 * m:3 * m + 3] = cov_f[m]
    zsel = (ep_flag & 1) > 0
    t_smooth = time.perf_counter() - tic
    c_smooth = time.process_time() - cpu
    if progress:
        progress("done", 1.0)
    return Solution(
        t=t, p=p, v=v, q=q, ba=ba, bg=bg,
        std_p=sd[:, 0:3], std_v=sd[:, 3:6], std_att=sd[:, 6:9], std_ba=sd[:, 9:12], std_bg=sd[:, 12:15],
        p_filter=p_f, v_filter=v_f, rests=rp, corner_index=mids, corners=corners,
        corner_cov=corner_cov, corner_state_cov=Pc, corners_filter=corners_f, corner_cov_filter=cov_f,
        zupt_t=t[ep_idx[zsel]], zupt_innovations=ep_innov[zsel], zupt_std=np.sqrt(ep_ivar[zsel]),
        epoch_index=ep_idx, epoch_std_filter=ep_sd_f, epoch_std_smoothed=ep_sd_s, chain=chain,
        meta={"config": cfg, "n_epochs": int(E), "smoothed": bool(smooth),
              "sigma_zupt": sig_zupt, "sigma_zaru": math.sqrt(r_zaru[0]),
              "q_accel": qa, "q_gyro": qg, "q_bias_accel": qba, "q_bias_gyro": qbg,
              "k_unmodelled": math.sqrt(k_sf2), "P0": P0, "R0": R0,
              "attitude_std_frame": cfg.attitude,
              "timing": {"filter_s": t_filter, "smoother_s": t_smooth,
                         "filter_cpu_s": c_filter, "smoother_cpu_s": c_smooth},
              **extra,
              "initialised_at_rest": bool(len(rp) and rp[0, 0] <= 1)},
    )


def _diag_packed(Pk: np.ndarray) -> np.ndarray:
    """Diagonal (E, 15) of packed upper-triangular (E, 120) covariances."""
    idx = []
    k = 0
    for i in range(NX):
        idx.append(k)
        k += NX - i
    return Pk[:, idx]
