"""The forward pass (numba): mechanisation at every sample, covariance and updates per epoch.

Between epochs ``k0 -> k1`` the nominal state is mechanised sample by sample
(:func:`phonenav.strapdown.nav_step`, RK4) with the bias-corrected inputs (linear between two
samples; with ``model.interval_means`` each sample held over the interval it ends: a device's
own strapdown increments, exact for the rotation), and the interval
means ``F`` is built from are accumulated (weight ``dt``), and, with ``model.sampling_error``,
each sample's sampling-error variance (:func:`_sampling_error`, :mod:`phonenav.eskf.events`).
At ``k1``: ``P <- Phi P Phi' + Qd`` (+ the sampling error),
``dx <- Phi dx``, then the epoch's measurements (:class:`phonenav.eskf.state.EpochFlag`) as
scalar Joseph updates, then (feedback modes) the error estimate is fed back into the nominal
and reset to 0.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..quat import apply_rotation_error, quat_to_dcm_into, yaw_of
from ..strapdown import nav_step
from .discrete import add_sensor_step_cov, build_F, discrete
from .linalg import joseph_update, pack
from .state import (B_ACCEL, B_GYRO, BRIDGED, HEADING_HOLD, HEADING_REFERENCE, IBA, IBG, IE, IP, IV,
                    NSEG, NX, SEG_A, SEG_R, SEG_T, SEG_W, ZARU, ZUPT)


@numba.njit(cache=True)
def forward(inputs, model, meas, schedule, init, feedback, exact_attitude_reset, nominal, store):
    """Run the forward filter; fills ``nominal`` (:class:`~phonenav.eskf.bundles.Nominal`) and
    ``store`` (:class:`~phonenav.eskf.bundles.EpochStore`).

    Returns ``(P, bad)``: the final covariance and -1, or the covariance and index of the
    first epoch whose state is not finite (the pass stops there: :mod:`phonenav.eskf.sanity`).

    ``feedback``: feed the error estimate back at every updated epoch (feedback/extended
    modes); else it accumulates (linearized). ``exact_attitude_reset``: feed the attitude back
    as ``exp(S(eps))`` instead of the first-order ``[eps/2, 1]``.
    """
    t, acc, gyr = inputs.t, inputs.accel, inputs.gyro
    g_n = model.g_n
    qc = model.qc
    att_b = model.attitude_body
    ep_idx, ep_flag = schedule.index, schedule.flag
    q_out, v_out, p_out = nominal.q, nominal.v, nominal.p
    E = ep_idx.shape[0]
    q = init.q.copy()
    v = init.v.copy()
    p = init.p.copy()
    ba = init.ba.copy()
    bg = init.bg.copy()
    P = init.P.copy()
    dx = np.zeros(NX)
    R = np.empty((3, 3))
    F = np.empty((NX, NX))
    Phi = np.empty((NX, NX))
    Qd = np.empty((NX, NX))
    W = np.empty((NX, NX))
    P2 = np.empty((NX, NX))
    seg = np.zeros(NSEG)
    h = np.zeros(NX)
    f0 = np.empty(3)
    f1 = np.empty(3)
    w0 = np.empty(3)
    w1 = np.empty(3)
    s_nom = np.zeros(NX)
    qs = qc.copy()
    sampling = model.sampling_error
    means = model.interval_means
    dv_frame = model.dv_frame
    samp = np.zeros(12)
    n = t.shape[0]
    yaw_ref = 0.0
    t_ref = t[0]
    na = 0
    n_aid = meas.aid_k.shape[0]
    i0 = ep_idx[0]
    q_out[i0, :] = q
    v_out[i0, :] = v
    p_out[i0, :] = p
    pack(P, store.P_post[0])
    pack(P, store.P_prior[0])
    store.dx[0, :] = 0.0
    store.fed_back[0, :] = 0.0
    store.bias[0, B_ACCEL:B_ACCEL + 3] = ba
    store.bias[0, B_GYRO:B_GYRO + 3] = bg
    while na < n_aid and meas.aid_k[na] <= i0:
        na += 1
    for e in range(1, E):
        k0 = ep_idx[e - 1]
        k1 = ep_idx[e]
        seg[:] = 0.0
        ax_ = 0.0
        ay_ = 0.0
        az_ = 0.0
        samp[:] = 0.0
        t1 = t[k1]
        for i in range(k0, k1):
            dt = t[i + 1] - t[i]
            if means:
                for j in range(3):
                    w0[j] = gyr[i + 1, j] - bg[j]
                    w1[j] = w0[j]
                    f1[j] = acc[i + 1, j] - ba[j]
                c = dv_frame * dt  # f <- (I + c S(w)) f: the increment's frame
                f0[0] = f1[0] + c * (w0[1] * f1[2] - w0[2] * f1[1])
                f0[1] = f1[1] + c * (w0[2] * f1[0] - w0[0] * f1[2])
                f0[2] = f1[2] + c * (w0[0] * f1[1] - w0[1] * f1[0])
                for j in range(3):
                    f1[j] = f0[j]
            else:
                for j in range(3):
                    f0[j] = acc[i, j] - ba[j]
                    f1[j] = acc[i + 1, j] - ba[j]
                    w0[j] = gyr[i, j] - bg[j]
                    w1[j] = gyr[i + 1, j] - bg[j]
            quat_to_dcm_into(q, R)
            # interval means of R, -S(R f) (n) or -R S(f) (b), w; weight dt
            fm0 = 0.5 * (f0[0] + f1[0])
            fm1 = 0.5 * (f0[1] + f1[1])
            fm2 = 0.5 * (f0[2] + f1[2])
            for a in range(3):
                for b in range(3):
                    seg[SEG_R + 3 * a + b] += dt * R[a, b]
            if att_b:
                for a in range(3):
                    # -(R S(f))[a, :] = -[R[a,1] f2 - R[a,2] f1, R[a,2] f0 - R[a,0] f2, R[a,0] f1 - R[a,1] f0]
                    seg[SEG_A + 3 * a + 0] -= dt * (R[a, 1] * fm2 - R[a, 2] * fm1)
                    seg[SEG_A + 3 * a + 1] -= dt * (R[a, 2] * fm0 - R[a, 0] * fm2)
                    seg[SEG_A + 3 * a + 2] -= dt * (R[a, 0] * fm1 - R[a, 1] * fm0)
                seg[SEG_W] += dt * 0.5 * (w0[0] + w1[0])
                seg[SEG_W + 1] += dt * 0.5 * (w0[1] + w1[1])
                seg[SEG_W + 2] += dt * 0.5 * (w0[2] + w1[2])
            rf0 = R[0, 0] * fm0 + R[0, 1] * fm1 + R[0, 2] * fm2
            rf1 = R[1, 0] * fm0 + R[1, 1] * fm1 + R[1, 2] * fm2
            rf2 = R[2, 0] * fm0 + R[2, 1] * fm1 + R[2, 2] * fm2
            ax_ += dt * (rf0 + g_n[0]) ** 2
            ay_ += dt * (rf1 + g_n[1]) ** 2
            az_ += dt * (rf2 + g_n[2]) ** 2
            if not att_b:
                # -S(R f), row-major
                seg[SEG_A + 1] += dt * rf2
                seg[SEG_A + 2] -= dt * rf1
                seg[SEG_A + 3] -= dt * rf2
                seg[SEG_A + 5] += dt * rf0
                seg[SEG_A + 6] += dt * rf1
                seg[SEG_A + 7] -= dt * rf0
            if sampling and i >= 1 and i + 3 < n:
                _sampling_error(acc, gyr, i + 1, dt, R, att_b, qc, t1 - t[i + 1], samp)
            nav_step(q, v, p, w0, w1, f0, f1, dt, g_n)
            if i + 1 < k1:
                q_out[i + 1, :] = q
                v_out[i + 1, :] = v
                p_out[i + 1, :] = p
        T = t[k1] - t[k0]
        for j in range(SEG_T):
            seg[j] /= T
        seg[SEG_T] = T
        store.seg[e, :] = seg
        build_F(seg, att_b, model.accel_bias_decay, model.gyro_bias_decay, F)
        a2 = (ax_ + ay_ + az_) / T
        # trapezoidal integration of white samples: the two end samples weigh dt/2, so the
        # velocity increment over m samples has variance (m - 1/2) q^2 dt, not m q^2 dt
        trap = 1.0 - 0.5 / (k1 - k0)
        for j in range(3):
            qs[IV + j] = qc[IV + j] * trap + model.unmodelled2 * a2
        discrete(F, qs, T, model.order, Phi, Qd)
        flag = ep_flag[e]
        np.dot(Phi, P, W)
        np.dot(W, Phi.T, P2)
        for i in range(NX):
            P[i, i] = P2[i, i] + Qd[i, i]
            for j in range(i + 1, NX):
                a = 0.5 * (P2[i, j] + P2[j, i]) + 0.5 * (Qd[i, j] + Qd[j, i])
                P[i, j] = a
                P[j, i] = a
        if sampling:
            for j in range(3):
                P[IV + j, IV + j] += samp[j]
                P[IP + j, IV + j] += samp[3 + j]
                P[IV + j, IP + j] += samp[3 + j]
                P[IP + j, IP + j] += samp[6 + j]
                P[IE + j, IE + j] += samp[9 + j]
        if flag & BRIDGED:
            add_sensor_step_cov(F, seg, att_b, T, schedule.bridge_var[e, 0], schedule.bridge_var[e, 1], P)
        ni = schedule.noise_index[e]
        if ni >= 0:
            for i in range(NX):
                for j in range(NX):
                    P[i, j] += schedule.added_noise[ni, i, j]
        dx = np.dot(Phi, dx)
        store.dx_prior[e, :] = dx
        pack(P, store.P_prior[e])
        updated = False
        if flag & ZUPT:
            quat_to_dcm_into(q, R)
            ub = schedule.zupt_velocity[e]
            for j in range(3):
                f0[j] = R[j, 0] * ub[0] + R[j, 1] * ub[1] + R[j, 2] * ub[2] - v[j]
                store.innovation[e, j] = f0[j] - dx[IV + j]
                store.innovation_var[e, j] = P[IV + j, IV + j] + schedule.zupt_var[e]
            for j in range(3):
                h[:] = 0.0
                h[IV + j] = 1.0
                joseph_update(P, dx, h, f0[j], schedule.zupt_var[e])
            updated = True
        if flag & ZARU:
            for j in range(3):
                h[:] = 0.0
                h[IBG + j] = 1.0
                joseph_update(P, dx, h, gyr[k1, j] - bg[j], meas.zaru_var[j])
            updated = True
        if flag & HEADING_REFERENCE:
            yaw_ref = yaw_of(q)
            t_ref = t[k1]
        elif flag & HEADING_HOLD:
            h[:] = 0.0
            if att_b:
                quat_to_dcm_into(q, R)
                for j in range(3):
                    h[IE + j] = R[2, j]
            else:
                h[IE + 2] = 1.0
            d = yaw_ref - yaw_of(q)
            d = (d + math.pi) % (2.0 * math.pi) - math.pi
            joseph_update(P, dx, h, d, meas.heading_rate_var * (t[k1] - t_ref) + meas.heading_floor_var)
            updated = True
        while na < n_aid and meas.aid_k[na] == k1:
            for j in range(3):
                s_nom[IP + j] = p[j]
                s_nom[IV + j] = v[j]
                s_nom[IE + j] = 0.0
                s_nom[IBA + j] = ba[j]
                s_nom[IBG + j] = bg[j]
            pred = 0.0
            for j in range(NX):
                pred += meas.aid_h[na, j] * s_nom[j]
            joseph_update(P, dx, meas.aid_h[na], meas.aid_z[na] - pred, meas.aid_r[na])
            updated = True
            na += 1
        if updated and feedback:
            for j in range(3):
                p[j] += dx[IP + j]
                v[j] += dx[IV + j]
                ba[j] += dx[IBA + j]
                bg[j] += dx[IBG + j]
            apply_rotation_error(q, dx[IE:IE + 3], not att_b, exact_attitude_reset)
            store.fed_back[e, :] = dx
            dx[:] = 0.0
        else:
            store.fed_back[e, :] = 0.0
        store.dx[e, :] = dx
        pack(P, store.P_post[e])
        store.bias[e, B_ACCEL:B_ACCEL + 3] = ba
        store.bias[e, B_GYRO:B_GYRO + 3] = bg
        q_out[k1, :] = q
        v_out[k1, :] = v
        p_out[k1, :] = p
        if not _finite_state(q, v, p, ba, bg, P):
            return P, e
    return P, -1


#: White noise's share of ``m^2`` (:func:`_unresolved`), in units of the per-sample variance
#: ``q^2/dt``: ``E min(d^2, u^2) = 5.93`` (Monte Carlo over 2e7 samples; ``E d^2 = 6``).
NOISE_SHARE = 5.93 / 144.0


@numba.njit(cache=True, inline="always")
def _unresolved(x, j, a):
    """The unresolved curvature ``m`` of column ``a`` at sample ``j``: of the second difference
    ``d_j`` and its part the neighbours do not share, ``u_j = d_j - (d_{j-1} + d_{j+1})/2``, the
    smaller in magnitude."""
    dm = x[j, a] - 2.0 * x[j - 1, a] + x[j - 2, a]
    d0 = x[j + 1, a] - 2.0 * x[j, a] + x[j - 1, a]
    dp = x[j + 2, a] - 2.0 * x[j + 1, a] + x[j, a]
    u = d0 - 0.5 * (dm + dp)
    return d0 if abs(d0) < abs(u) else u


@numba.njit(cache=True, inline="always")
def _sampling_error(acc, gyr, j, dt, R, att_b, qc, lever, out):
    """Add sample ``j``'s sampling-error variance to ``out`` (12,): per n axis ``Var(dv)``,
    ``Cov(dp, dv)``, ``Var(dp)`` of a velocity jump ``lever`` s before the epoch, then ``Var(eps)``.

    ``Var = (dt/12)^2 m_j^2`` per axis (:func:`_unresolved`; n frame: ``R m``), less the white
    noise's own share ``NOISE_SHARE q^2 dt``, floored at 0 (:mod:`phonenav.eskf.events`). Needs
    ``2 <= j < N - 2``.
    """
    c = dt * dt / 144.0
    a0 = _unresolved(acc, j, 0)
    a1 = _unresolved(acc, j, 1)
    a2 = _unresolved(acc, j, 2)
    g0 = _unresolved(gyr, j, 0)
    g1 = _unresolved(gyr, j, 1)
    g2 = _unresolved(gyr, j, 2)
    for k in range(3):
        r = R[k, 0] * a0 + R[k, 1] * a1 + R[k, 2] * a2
        s = c * r * r - qc[IV + k] * dt * NOISE_SHARE
        if s > 0.0:
            out[k] += s
            out[3 + k] += s * lever
            out[6 + k] += s * lever * lever
        if att_b:
            r = g0 if k == 0 else (g1 if k == 1 else g2)
        else:
            r = R[k, 0] * g0 + R[k, 1] * g1 + R[k, 2] * g2
        s = c * r * r - qc[IE + k] * dt * NOISE_SHARE
        if s > 0.0:
            out[9 + k] += s


@numba.njit(cache=True)
def _finite_state(q, v, p, ba, bg, P):
    """Nominal state and covariance diagonal finite, quaternion of unit norm (to 1e-6)."""
    s = 0.0
    for j in range(3):
        s += v[j] + p[j] + ba[j] + bg[j]
    for j in range(NX):
        s += P[j, j]
    nq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    return math.isfinite(s) and abs(nq - 1.0) < 1e-6
