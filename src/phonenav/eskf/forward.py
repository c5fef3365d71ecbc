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

    Each epoch runs the named steps: :func:`_propagate` (mechanisation and interval means),
    :func:`_predict` (covariance time update), the updates :func:`_zupt_update`,
    :func:`_zaru_update`, :func:`_heading_update`, :func:`_aiding_updates`, then
    :func:`_feedback` and :func:`_store_epoch`.
    """
    t = inputs.t
    att_b = model.attitude_body
    ep_idx, ep_flag = schedule.index, schedule.flag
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
    z = np.empty(3)
    f0 = np.empty(3)
    f1 = np.empty(3)
    w0 = np.empty(3)
    w1 = np.empty(3)
    s_nom = np.zeros(NX)
    qs = model.qc.copy()
    samp = np.zeros(12)
    yaw_ref = 0.0
    t_ref = t[0]
    na = 0
    n_aid = meas.aid_k.shape[0]
    i0 = ep_idx[0]
    _store_epoch(store, nominal, 0, i0, dx, P, q, v, p, ba, bg)
    pack(P, store.P_prior[0])
    store.fed_back[0, :] = 0.0
    while na < n_aid and meas.aid_k[na] <= i0:
        na += 1
    for e in range(1, E):
        k0 = ep_idx[e - 1]
        k1 = ep_idx[e]
        a2 = _propagate(inputs, model, k0, k1, q, v, p, ba, bg, nominal, R, seg, samp, f0, f1, w0, w1)
        T = t[k1] - t[k0]
        for j in range(SEG_T):
            seg[j] /= T
        seg[SEG_T] = T
        store.seg[e, :] = seg
        dx = _predict(model, schedule, e, k1 - k0, seg, T, a2 / T, samp, qs, F, Phi, Qd, W, P2, P, dx)
        store.dx_prior[e, :] = dx
        pack(P, store.P_prior[e])
        flag = ep_flag[e]
        updated = False
        if flag & ZUPT:
            _zupt_update(schedule, e, q, v, R, P, dx, h, z, store)
            updated = True
        if flag & ZARU:
            _zaru_update(meas, inputs.gyro, k1, bg, P, dx, h)
            updated = True
        if flag & HEADING_REFERENCE:
            yaw_ref = yaw_of(q)
            t_ref = t[k1]
        elif flag & HEADING_HOLD:
            _heading_update(meas, att_b, q, yaw_ref, t[k1] - t_ref, R, P, dx, h)
            updated = True
        if na < n_aid and meas.aid_k[na] == k1:
            na = _aiding_updates(meas, na, k1, p, v, ba, bg, s_nom, P, dx)
            updated = True
        if updated and feedback:
            _feedback(dx, q, v, p, ba, bg, att_b, exact_attitude_reset)
            store.fed_back[e, :] = dx
            dx[:] = 0.0
        else:
            store.fed_back[e, :] = 0.0
        _store_epoch(store, nominal, e, k1, dx, P, q, v, p, ba, bg)
        if not _finite_state(q, v, p, ba, bg, P):
            return P, e
    return P, -1


@numba.njit(cache=True, inline="always")
def _corrected_inputs(acc, gyr, i, dt, ba, bg, means, dv_frame, f0, f1, w0, w1):
    """The bias-corrected inputs at both ends of sample interval ``i -> i+1``: interpolated
    between the samples, or (``means``) sample ``i+1`` held over the interval it ends, its
    velocity increment rotated into the frame ``dv_frame`` (``f <- (I + c S(w)) f``)."""
    if means:
        for j in range(3):
            w0[j] = gyr[i + 1, j] - bg[j]
            w1[j] = w0[j]
            f1[j] = acc[i + 1, j] - ba[j]
        c = dv_frame * dt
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


@numba.njit(cache=True, inline="always")
def _accumulate_means(seg, R, f0, f1, w0, w1, dt, att_b, g_n):
    """Add one sample interval's share (weight ``dt``) of the interval means ``F`` is built
    from to ``seg``: ``R``, ``-S(R f)`` (attitude error in n) or ``-R S(f)`` (in b) and ``w``.

    Returns ``dt |R f + g_n|^2`` per n axis, for the acceleration-proportional noise.
    """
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
    if not att_b:
        # -S(R f), row-major
        seg[SEG_A + 1] += dt * rf2
        seg[SEG_A + 2] -= dt * rf1
        seg[SEG_A + 3] -= dt * rf2
        seg[SEG_A + 5] += dt * rf0
        seg[SEG_A + 6] += dt * rf1
        seg[SEG_A + 7] -= dt * rf0
    return dt * (rf0 + g_n[0]) ** 2, dt * (rf1 + g_n[1]) ** 2, dt * (rf2 + g_n[2]) ** 2


@numba.njit(cache=True)
def _propagate(inputs, model, k0, k1, q, v, p, ba, bg, nominal, R, seg, samp, f0, f1, w0, w1):
    """Mechanise the nominal state from epoch sample ``k0`` to ``k1`` (RK4,
    :func:`phonenav.strapdown.nav_step`), storing it at every sample, and accumulate the
    interval means into ``seg`` (unnormalised) and the sampling-error variance into ``samp``;
    ``f0, f1, w0, w1`` (3,) are scratch.

    Returns ``sum dt |R f + g_n|^2`` over the interval, (m/s^2)^2 s.
    """
    t, acc, gyr = inputs.t, inputs.accel, inputs.gyro
    g_n = model.g_n
    att_b = model.attitude_body
    sampling = model.sampling_error
    n = t.shape[0]
    seg[:] = 0.0
    samp[:] = 0.0
    ax_ = 0.0
    ay_ = 0.0
    az_ = 0.0
    t1 = t[k1]
    for i in range(k0, k1):
        dt = t[i + 1] - t[i]
        _corrected_inputs(acc, gyr, i, dt, ba, bg, model.interval_means, model.dv_frame, f0, f1, w0, w1)
        quat_to_dcm_into(q, R)
        dax, day, daz = _accumulate_means(seg, R, f0, f1, w0, w1, dt, att_b, g_n)
        ax_ += dax
        ay_ += day
        az_ += daz
        if sampling and i >= 1 and i + 3 < n:
            _sampling_error(acc, gyr, i + 1, dt, R, att_b, model.qc, t1 - t[i + 1], samp)
        nav_step(q, v, p, w0, w1, f0, f1, dt, g_n)
        if i + 1 < k1:
            nominal.q[i + 1, :] = q
            nominal.v[i + 1, :] = v
            nominal.p[i + 1, :] = p
    return ax_ + ay_ + az_


@numba.njit(cache=True)
def _predict(model, schedule, e, m, seg, T, a2, samp, qs, F, Phi, Qd, W, P2, P, dx):
    """The covariance time update to epoch ``e`` over ``m`` samples and ``T`` s:
    ``P <- Phi P Phi' + Qd`` (symmetrised), plus the sampling error ``samp``, a bridged
    interval's sensor step and the schedule's added noise. Returns ``Phi dx``.

    ``a2``: the interval's mean ``|R f + g_n|^2``, (m/s^2)^2, for the acceleration-proportional
    velocity noise.
    """
    att_b = model.attitude_body
    qc = model.qc
    build_F(seg, att_b, model.accel_bias_decay, model.gyro_bias_decay, F)
    # trapezoidal integration of white samples: the two end samples weigh dt/2, so the
    # velocity increment over m samples has variance (m - 1/2) q^2 dt, not m q^2 dt
    trap = 1.0 - 0.5 / m
    for j in range(3):
        qs[IV + j] = qc[IV + j] * trap + model.unmodelled2 * a2
    discrete(F, qs, T, model.order, Phi, Qd)
    np.dot(Phi, P, W)
    np.dot(W, Phi.T, P2)
    for i in range(NX):
        P[i, i] = P2[i, i] + Qd[i, i]
        for j in range(i + 1, NX):
            a = 0.5 * (P2[i, j] + P2[j, i]) + 0.5 * (Qd[i, j] + Qd[j, i])
            P[i, j] = a
            P[j, i] = a
    if model.sampling_error:
        for j in range(3):
            P[IV + j, IV + j] += samp[j]
            P[IP + j, IV + j] += samp[3 + j]
            P[IV + j, IP + j] += samp[3 + j]
            P[IP + j, IP + j] += samp[6 + j]
            P[IE + j, IE + j] += samp[9 + j]
    if schedule.flag[e] & BRIDGED:
        add_sensor_step_cov(F, seg, att_b, T, schedule.bridge_var[e, 0], schedule.bridge_var[e, 1], P)
    ni = schedule.noise_index[e]
    if ni >= 0:
        for i in range(NX):
            for j in range(NX):
                P[i, j] += schedule.added_noise[ni, i, j]
    return np.dot(Phi, dx)


@numba.njit(cache=True)
def _zupt_update(schedule, e, q, v, R, P, dx, h, z, store):
    """ZUPT at epoch ``e``: the nominal velocity against ``R_nb`` times the rest's own body
    velocity, three scalar updates of variance ``zupt_var[e]`` (m/s)^2; stores the innovation
    and its predicted variance."""
    quat_to_dcm_into(q, R)
    ub = schedule.zupt_velocity[e]
    for j in range(3):
        z[j] = R[j, 0] * ub[0] + R[j, 1] * ub[1] + R[j, 2] * ub[2] - v[j]
        store.innovation[e, j] = z[j] - dx[IV + j]
        store.innovation_var[e, j] = P[IV + j, IV + j] + schedule.zupt_var[e]
    for j in range(3):
        h[:] = 0.0
        h[IV + j] = 1.0
        joseph_update(P, dx, h, z[j], schedule.zupt_var[e])


@numba.njit(cache=True)
def _zaru_update(meas, gyr, k1, bg, P, dx, h):
    """ZARU at sample ``k1``: the bias-corrected gyro (rad/s) observes the gyro bias error."""
    for j in range(3):
        h[:] = 0.0
        h[IBG + j] = 1.0
        joseph_update(P, dx, h, gyr[k1, j] - bg[j], meas.zaru_var[j])


@numba.njit(cache=True)
def _heading_update(meas, att_b, q, yaw_ref, elapsed, R, P, dx, h):
    """Heading hold: the yaw against the reference yaw, variance growing with the ``elapsed``
    time since the reference (rad^2/s) over a floor (rad^2)."""
    h[:] = 0.0
    if att_b:
        quat_to_dcm_into(q, R)
        for j in range(3):
            h[IE + j] = R[2, j]
    else:
        h[IE + 2] = 1.0
    d = yaw_ref - yaw_of(q)
    d = (d + math.pi) % (2.0 * math.pi) - math.pi
    joseph_update(P, dx, h, d, meas.heading_rate_var * elapsed + meas.heading_floor_var)


@numba.njit(cache=True)
def _aiding_updates(meas, na, k1, p, v, ba, bg, s_nom, P, dx):
    """The whitened aiding rows at sample ``k1`` from row ``na`` on: ``z - h s_nom`` against
    the nominal state. Returns the index of the first row after them."""
    n_aid = meas.aid_k.shape[0]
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
        na += 1
    return na


@numba.njit(cache=True)
def _feedback(dx, q, v, p, ba, bg, att_b, exact_attitude_reset):
    """Feed the error estimate back into the nominal state (the caller resets ``dx``)."""
    for j in range(3):
        p[j] += dx[IP + j]
        v[j] += dx[IV + j]
        ba[j] += dx[IBA + j]
        bg[j] += dx[IBG + j]
    apply_rotation_error(q, dx[IE:IE + 3], not att_b, exact_attitude_reset)


@numba.njit(cache=True)
def _store_epoch(store, nominal, e, k, dx, P, q, v, p, ba, bg):
    """Store epoch ``e`` (sample ``k``): the error state, posterior covariance (packed), the bias
    estimates and the nominal state."""
    store.dx[e, :] = dx
    pack(P, store.P_post[e])
    store.bias[e, B_ACCEL:B_ACCEL + 3] = ba
    store.bias[e, B_GYRO:B_GYRO + 3] = bg
    nominal.q[k, :] = q
    nominal.v[k, :] = v
    nominal.p[k, :] = p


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
