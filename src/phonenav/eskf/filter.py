"""``run_filter``: the error-state filter and RTS smoother over a recording, one call."""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from ..data import ImuData
from .bundles import EpochStore, Inputs, KernelModel, Measurements, Nominal, Schedule, Smoothed, Trajectory
from .config import MODES, FilterConfig
from .solution import FilterDiagnostics, FilterTiming, Solution
from .forward import forward
from .initial import initial_state
from .linalg import packed_diagonal, unpack
from .noise import noise_model
from .events import attitudes_at, bridge_sigmas, bridged_epochs, impact_epochs, impact_list, impact_noise
from .sanity import diverged, finite_rows
from .schedule import aiding_rows, epochs, rest_flags, rest_pairs
from .smoother import apply_errors, backward, corner_position_cov
from .state import BRIDGED, HEADING_HOLD, IBA, IBG, IE, IP, IV, NPACKED, NSEG, NX, ZARU, ZUPT, Mode

#: ZUPT variance floor, as a fraction of the end-sample variance q_a^2/(4 fs) (numerical only).
ZUPT_FLOOR = 0.01


def _kernel_model(noise, cfg: FilterConfig) -> KernelModel:
    qc = np.zeros(NX)
    qc[IV:IV + 3] = noise.accel_white**2
    qc[IE:IE + 3] = noise.gyro_white**2
    qc[IBA:IBA + 3] = noise.accel_bias_drive**2
    qc[IBG:IBG + 3] = noise.gyro_bias_drive**2
    return KernelModel(
        g_n=np.array([0.0, 0.0, -float(cfg.g)]), qc=qc,
        accel_bias_decay=noise.accel_bias_decay, gyro_bias_decay=noise.gyro_bias_decay,
        attitude_body=cfg.attitude == "b", order=3 if cfg.discretization == "van_loan" else 1,
        unmodelled2=noise.unmodelled2, sampling_error=bool(cfg.sampling_error),
        interval_means=bool(cfg.interval_means), dv_frame=float(cfg.dv_frame))


def _epoch_store(E: int) -> EpochStore:
    return EpochStore(
        P_post=np.empty((E, NPACKED)), P_prior=np.empty((E, NPACKED)), seg=np.zeros((E, NSEG)),
        dx=np.zeros((E, NX)), dx_prior=np.zeros((E, NX)), fed_back=np.zeros((E, NX)),
        bias=np.zeros((E, 6)), innovation=np.zeros((E, 3)), innovation_var=np.ones((E, 3)))


def _from_windows(rests, zupt_sigma, zupt_velocity):
    """``(rests, zupt_sigma, zupt_velocity)`` with ZUPT windows (records with ``zupt``, ``sigma``,
    ``velocity``) unpacked into their intervals and per-rest lists; anything else as given."""
    if rests is None or len(rests) == 0 or not all(hasattr(w, "zupt") and hasattr(w, "velocity") for w in rests):
        return rests, zupt_sigma, zupt_velocity
    return ([w.zupt for w in rests], [w.sigma for w in rests] if zupt_sigma is None else zupt_sigma,
            [w.velocity for w in rests] if zupt_velocity is None else zupt_velocity)


def _rest_sigmas(rests, zupt_sigma, default: float) -> list:
    """Per rest (in the order given) its ZUPT velocity sigma, m/s (``default`` where None)."""
    rests = list(rests) if rests is not None else []
    if zupt_sigma is None:
        return [default] * len(rests)
    zs = list(zupt_sigma)
    if len(zs) != len(rests):
        raise ValueError(f"zupt_sigma: need one value per rest ({len(rests)}), got {len(zs)}")
    out = []
    for r, s in zip(rests, zs):
        if s is not None and np.ndim(s) == 1:  # one sigma per sample of the rest
            a, b = (int(r.i_start), int(r.i_end)) if hasattr(r, "i_start") else (int(r[0]), int(r[1]))
            s = np.asarray(s, float)
            if s.shape != (b - a,) or not np.all(np.isfinite(s) & (s >= 0)):
                raise ValueError(f"zupt_sigma: a rest of {b - a} samples needs {b - a} finite sigmas >= 0 m/s, "
                                 f"got shape {s.shape}")
            out.append((a, s))
            continue
        s = default if s is None else float(s)
        if not (math.isfinite(s) and s >= 0):
            raise ValueError(f"zupt_sigma: each value must be a finite velocity >= 0 m/s, got {s!r}")
        out.append(s)
    return out


def _rest_references(rests, zupt_velocity) -> list:
    """Per rest (in the order given) ``None`` or ``(i_start, (m, 3) body-frame velocity, sigma of
    the rest's mean velocity)`` (see ``run_filter``'s ``zupt_velocity``)."""
    rests = list(rests) if rests is not None else []
    if zupt_velocity is None:
        return [None] * len(rests)
    refs = list(zupt_velocity)
    if len(refs) != len(rests):
        raise ValueError(f"zupt_velocity: need one entry per rest ({len(rests)}), got {len(refs)}")
    out = []
    for r, ref in zip(rests, refs):
        if ref is None:
            out.append(None)
            continue
        u, s = np.asarray(ref[0], float), float(ref[1])
        a, b = (int(r.i_start), int(r.i_end)) if hasattr(r, "i_start") else (int(r[0]), int(r[1]))
        if u.shape != (b - a, 3) or not np.all(np.isfinite(u)):
            raise ValueError(f"zupt_velocity: a rest of {b - a} samples needs a finite ({b - a}, 3) velocity, "
                             f"got shape {u.shape}")
        if not (math.isfinite(s) and s >= 0):
            raise ValueError(f"zupt_velocity: the mean-velocity sigma must be finite and >= 0 m/s, got {s!r}")
        out.append((a, u, s))
    return out


def _first_motion(rp, refs, cfg: FilterConfig):
    """The first rest's ``(u, per-sample sigma)`` for leveling, or None: its velocity reference
    and the per-update sigma its ZUPTs get (``s sqrt(N)``, see ``run_filter``)."""
    if not len(rp) or refs[0] is None:
        return None
    a, b = rp[0]
    a0, u, s_mean = refs[0]
    n_updates = max(1, -(-(b - a) // int(cfg.rest_step)))
    return u[a - a0:b - a0], s_mean * math.sqrt(n_updates)


def _schedule(imu: ImuData, rp, rest_sig, cfg: FilterConfig, aid_k, impacts, bridged, zupt_floor_var, refs=None,
              init=None, R0=None):
    """The epochs (:func:`~phonenav.eskf.schedule.epochs`) with the impact and bridged epochs
    inserted, the per-epoch ZUPT variance and measured velocity, the bridged deviations and the
    impact noise (an impact along a body-frame direction turned into n with the nominal attitude
    there, :func:`~phonenav.eskf.events.attitudes_at` from ``init`` and ``R0``)."""
    t = imu.t
    n = t.size
    imp = impact_list(impacts, cfg.impact_velocity_sigma)
    if any(body for _, _, body in imp):
        bg = np.zeros(3) if init is None else np.asarray(init.bg, float)
        Rs = attitudes_at(imu.gyro, t, bg, np.eye(3) if R0 is None else R0,
                          [min(int(np.searchsorted(t, ti)), n - 1) for ti, _, _ in imp])
        imp = [(ti, R @ S @ R.T if body else S, False) for (ti, S, body), R in zip(imp, Rs)]
    imp = [(ti, S) for ti, S, _ in imp]
    ib, ia = (impact_epochs(t, imp, cfg.impact_duration_s) if imp
              else (np.zeros(0, np.int64), np.zeros(0, np.int64)))
    gs, ge = bridged_epochs(t, bridged)
    extra = np.concatenate([aid_k, ib, ia, gs, ge]).astype(np.int64)
    idx, flag, mids, rest_of = epochs(n, rp, cfg.cov_step, cfg.rest_step,
                                      rest_flags(cfg.zupt, cfg.zaru, cfg.heading_hold),
                                      cfg.rest_update == "start", extra)
    E = idx.size
    for a, b in zip(ib, ia):  # no rest updates while the impact may be in the samples
        lo, hi = np.searchsorted(idx, a, side="right"), np.searchsorted(idx, b, side="left")
        flag[lo:hi] &= ~np.int64(ZUPT | ZARU | HEADING_HOLD)
    # sigma = sqrt(s^2 + floor), squared: the variance exactly as the single-sigma filter had it
    default_var = math.sqrt(cfg.rest_velocity_sigma**2 + zupt_floor_var) ** 2
    zupt_var = np.full(E, default_var)
    inside = rest_of >= 0
    scalar = np.array([not isinstance(x, tuple) for x in rest_sig], bool)
    sig = np.array([0.0 if isinstance(x, tuple) else float(x) for x in rest_sig], float)
    sel = inside.copy()
    sel[inside] = scalar[rest_of[inside]]
    zupt_var[sel] = np.sqrt(sig[rest_of[sel]] ** 2 + zupt_floor_var) ** 2
    for r in np.flatnonzero(~scalar):  # per-sample sigmas: (i_start, (m,) sigma)
        a0, s_r = rest_sig[r]
        e = np.flatnonzero(rest_of == r)
        zupt_var[e] = s_r[idx[e] - a0] ** 2 + zupt_floor_var
    zupt_velocity = np.zeros((E, 3))
    for r, ref in enumerate(refs or ()):
        if ref is None:
            continue
        a0, u, s_mean = ref
        sel = np.flatnonzero((rest_of == r) & ((flag & ZUPT) > 0))
        if sel.size == 0:
            continue
        zupt_velocity[sel] = u[idx[sel] - a0]
        # the residual (the hand's slow drift) is one value over the rest, not white from epoch to
        # epoch: N updates of variance N s^2 give the rest's mean velocity exactly s^2
        zupt_var[sel] = s_mean**2 * sel.size + zupt_floor_var
    bridge_var = np.zeros((E, 2))
    mask = np.zeros(n, bool)
    for a, b in zip(gs, ge):
        mask[a + 1:b] = True
    for a, b in zip(gs, ge):
        e = np.searchsorted(idx, b)
        sa, sw = cfg.bridge_accel_sigma, cfg.bridge_gyro_sigma
        if sa is None or sw is None:
            ma, mw = bridge_sigmas(t, imu.accel, imu.gyro, a, b, cfg.bridge_context_s, mask)
            sa = max(ma, cfg.bridge_accel_floor) if sa is None else sa
            sw = max(mw, cfg.bridge_gyro_floor) if sw is None else sw
        flag[e] |= BRIDGED
        bridge_var[e] = (bridge_var[e, 0] + sa * sa, bridge_var[e, 1] + sw * sw)
    noise_index = np.full(E, -1, np.int64)
    added = []
    for (ti, sig), k in zip(imp, ia):
        e = int(np.searchsorted(idx, k))
        Q = impact_noise(float(t[k]), ti, sig, cfg.impact_duration_s)
        if noise_index[e] >= 0:
            added[noise_index[e]] += Q
        else:
            noise_index[e] = len(added)
            added.append(Q)
    added = np.array(added, float).reshape(-1, NX, NX)
    return Schedule(idx, flag, zupt_var, zupt_velocity, bridge_var, noise_index, added), mids


def run_filter(imu: ImuData, rests, profile, config: FilterConfig | None = None, smooth: bool = True,
               progress=None, aiding=None, store_covariances: bool = False, *, zupt_sigma=None,
               impacts=None, bridged=None, zupt_velocity=None) -> Solution:
    """Error-state filter (+ RTS smoother) over ``imu`` with ZUPT/ZARU in ``rests``.

    Args:
        imu: the recording (accel m/s^2, gyro rad/s, one time base).
        rests: sequence of :class:`phonenav.rests.Rest` or ``(i_start, i_end)`` (end exclusive), or
            of :class:`phonenav.rests.ZuptWindow` (``RestResult.windows``): each its ZUPT interval,
            with its ``sigma`` and ``velocity`` as ``zupt_sigma`` / ``zupt_velocity`` unless given.
        profile: :class:`phonenav.imu.SensorProfile` (noise densities, biases, ...).
        config: :class:`FilterConfig`.
        smooth: run the RTS smoother (else the output is the forward filter).
        progress: optional callable ``progress(stage: str, fraction: float)``.
        aiding: list of ``(sample_index, H (m,15), y (m,), R (m,m))``: ``y = H s + w`` with
            ``s = [p, v, 0, b_a, b_g]``; the filter uses ``y - H s~ = H dx + w``.
        store_covariances: keep the forward filter's (E,15,15) covariance at every epoch in
            ``diagnostics.epoch_P_filter`` (memory: 1.8 kB per epoch).
        zupt_sigma: per rest, aligned with ``rests``, the 1-sigma of the phone's true velocity
            during that rest, m/s (hand tremor; ``RestResult.zupt_sigma``), or a (m,) array of
            one sigma per sample of the rest (a foot's stance-motion model); None entries (or
            None) use ``config.rest_velocity_sigma``. The ZUPT variance there is
            ``sigma^2 + floor``. The tremor velocity is treated as white from one update to
            the next (``rest_step`` samples; true for tremor at 5-10 Hz and updates >= 0.1 s
            apart, conservative-ish for closer ones).
        zupt_velocity: per rest, aligned with ``rests``, None or ``(u, s)``: ``u`` (m, 3) the
            phone's velocity on the rest's ``m`` samples, body frame, m/s (a hand's tremor,
            ``RestResult.zupt_velocity``), and ``s`` the 1-sigma of the rest's mean true velocity
            about it, m/s (the hand's slow drift). The ZUPTs there measure ``v = R_nb u``; the
            residual is one slow value over the rest, so each of its ``N`` updates gets the
            variance ``N s^2`` (together: ``s^2``, not ``s^2 / N``); ``zupt_sigma`` is not used
            for such a rest.
        impacts: impact times, s, on ``imu.t``'s base: floats, ``(t, velocity_sigma)`` pairs
            or objects with ``t`` (and optionally ``velocity_sigma``, m/s), e.g.
            ``RestResult.impacts``. Each adds a velocity step of unknown size
            (``config.impact_velocity_sigma`` unless its own), position continuous
            (:mod:`phonenav.eskf.events`).
        bridged: ``(t0, t1)`` intervals, s, the reader interpolated across (the samples inside
            are not measurements); None: ``imu.bridged``; ``()`` to ignore them. Each widens
            the covariance at ``t1`` by an unknown constant input deviation over the interval
            (:mod:`phonenav.eskf.events`).

    Raises:
        FilterDivergedError: the state became non-finite (names the implausible profile values).
    """
    cfg = config or FilterConfig()
    cfg.validate()
    n = len(imu)
    rests, zupt_sigma, zupt_velocity = _from_windows(rests, zupt_sigma, zupt_velocity)
    rest_sig = _rest_sigmas(rests, zupt_sigma, cfg.rest_velocity_sigma)
    refs = _rest_references(rests, zupt_velocity)
    rp, both = rest_pairs(rests, n, list(zip(rest_sig, refs)))
    rest_sig, refs = [x for x, _ in both], [y for _, y in both]
    if progress:
        progress("setup", 0.0)
    su = _setup(imu, rp, rest_sig, refs, profile, cfg, aiding)
    schedule, mids = _schedule(imu, rp, rest_sig, cfg, su.meas.aid_k, impacts,
                               imu.bridged if bridged is None else bridged, su.zupt_floor_var, refs, su.init, su.R0)
    if progress:
        progress("filter", 0.0)
    store, nominal, fw = _forward_pass(imu, profile, cfg, su, schedule, mids, store_covariances)
    if progress:
        progress("smoother", 0.0)
    tic = time.perf_counter()
    cpu = time.process_time()
    sm = _smooth(imu.t, profile, su.model, store, schedule.index, fw, smooth)
    del store  # the packed covariances are the bulk of the memory
    sol = _solution(imu, cfg, su, schedule, mids, nominal, fw, sm, smooth, rp, rest_sig, (tic, cpu))
    if progress:
        progress("done", 1.0)
    return sol


class _Setup(NamedTuple):
    """What :func:`run_filter` sets up before the forward pass."""

    noise: object
    model: KernelModel
    meas: Measurements
    init: object
    R0: np.ndarray
    zupt_floor_var: float
    sig_zupt: float


class _Forward(NamedTuple):
    """The forward pass's outputs besides its epoch store and nominal trajectory."""

    ep_sd: np.ndarray
    p: np.ndarray
    v: np.ndarray
    corner_ep: np.ndarray
    corner_P: np.ndarray
    extra: dict
    seconds: float
    cpu_seconds: float


class _Smoothing(NamedTuple):
    """The errors :func:`~phonenav.eskf.smoother.apply_errors` applies to the nominal (smoothed,
    or the forward filter's), the corners' state covariance and chain, and the epoch store's
    small arrays."""

    err0: np.ndarray
    err1: np.ndarray
    sd: np.ndarray
    corner_P: np.ndarray
    chain: object
    ep_sd: object
    bias: np.ndarray
    innovation: np.ndarray
    innovation_var: np.ndarray


def _setup(imu: ImuData, rp, rest_sig, refs, profile, cfg: FilterConfig, aiding) -> _Setup:
    """The noise and kernel model, the measurement noise and aiding rows, the ZUPT floor and the
    initial state (leveled on the first rest)."""
    n = len(imu)
    fs = imu.rate_hz
    noise = noise_model(profile, cfg.bias_model == "gauss_markov", cfg.unmodelled)
    if cfg.unmodelled and cfg.unmodelled_density is not None:
        noise = noise._replace(unmodelled2=float(cfg.unmodelled_density) ** 2)
    qa, qg = noise.accel_white, noise.gyro_white
    model = _kernel_model(noise, cfg)
    # ZUPT: the velocity of a resting phone (rest_velocity_sigma or the rest's own); the
    # accelerometer white noise is all in the process noise ((m - 1/2) q^2 dt per interval,
    # see forward), plus a floor.
    zupt_floor_var = ZUPT_FLOOR * qa * qa / (4.0 * fs)
    sig_zupt = math.sqrt(cfg.rest_velocity_sigma**2 + zupt_floor_var)
    s_first = 0.0
    if len(rp):
        s_first = float(np.median(rest_sig[0][1])) if isinstance(rest_sig[0], tuple) else rest_sig[0]
    first_sig = math.sqrt(s_first ** 2 + zupt_floor_var) if len(rp) else sig_zupt
    # ZARU: one gyro sample at fs (white noise incl. quantisation)
    aid_k, aid_h, aid_z, aid_r = aiding_rows(aiding, n)
    meas = Measurements(zaru_var=np.full(3, qg * qg * fs),
                        heading_rate_var=qg * qg, heading_floor_var=cfg.heading_floor_sigma**2,
                        aid_k=aid_k, aid_h=aid_h, aid_z=aid_z, aid_r=aid_r)
    with np.errstate(over="ignore", invalid="ignore"):  # an absurd profile: reported below
        init, R0 = initial_state(imu.accel, imu.gyro, rp, fs, cfg, noise, first_sig, _first_motion(rp, refs, cfg))
    if not np.all(np.isfinite(init.P)):
        raise diverged(profile, float(imu.t[0]), "initial")
    return _Setup(noise, model, meas, init, R0, zupt_floor_var, sig_zupt)


def _forward_pass(imu: ImuData, profile, cfg: FilterConfig, su: _Setup, schedule: Schedule, mids,
                  store_covariances: bool):
    """The forward filter (:func:`~phonenav.eskf.forward.forward`), its trajectory's position and
    velocity, and its covariance at the corners: ``(store, nominal, _Forward)``."""
    n = len(imu)
    t = imu.t
    mode = Mode(MODES.index(cfg.mode))
    ep_idx = schedule.index
    E = ep_idx.size
    store = _epoch_store(E)
    nominal = Nominal(np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3)))
    tic = time.perf_counter()
    cpu = time.process_time()
    P_final, bad = forward(Inputs(t, imu.accel, imu.gyro), su.model, su.meas, schedule, su.init,
                           mode != Mode.LINEARIZED, mode == Mode.EXTENDED, nominal, store)
    if bad >= 0:
        raise diverged(profile, float(t[ep_idx[bad]]), "filter")
    ep_sd_f = np.ascontiguousarray(np.sqrt(np.maximum(packed_diagonal(store.P_post, NX), 0.0)))
    extra = {"P_final": P_final}
    if store_covariances:
        Pall = np.empty((E, NX, NX))
        for e in range(E):
            unpack(store.P_post[e], Pall[e])
        extra["epoch_P_filter"] = Pall
    p_f = np.empty((n, 3))
    v_f = np.empty((n, 3))
    empty3 = np.zeros((0, 3))
    apply_errors(ep_idx, store.dx, store.dx_prior, ep_sd_f, store.bias, su.model.attitude_body, nominal,
                 Trajectory(np.zeros((0, 4)), v_f, p_f, empty3, empty3, np.zeros((0, NX), np.float32)))  # one signature with the smoothed call
    corner_ep = np.searchsorted(ep_idx, mids).astype(np.int64)
    seconds = time.perf_counter() - tic
    cpu_seconds = time.process_time() - cpu
    K = mids.size
    Pf = np.empty((K, NX, NX))
    for m in range(K):
        unpack(store.P_post[corner_ep[m]], Pf[m])
    return store, nominal, _Forward(ep_sd_f, p_f, v_f, corner_ep, Pf, extra, seconds, cpu_seconds)


def _smooth(t, profile, model: KernelModel, store: EpochStore, ep_idx, fw: _Forward, smooth: bool) -> _Smoothing:
    """The RTS smoother's errors and corner covariances (:func:`~phonenav.eskf.smoother.backward`),
    or the forward filter's when not ``smooth``."""
    if smooth:
        E, K = ep_idx.size, fw.corner_ep.size
        sm = Smoothed(np.zeros((E, NX)), np.zeros((E, NX)), np.zeros((K, NX, NX)), np.zeros((K, NX, NX)))
        backward(store, model, fw.corner_ep, sm)
        ok = finite_rows(sm.dx)
        if not ok.all():
            raise diverged(profile, float(t[ep_idx[np.argmin(ok)]]), "smoother")
        return _Smoothing(sm.dx, sm.dx + store.fed_back, sm.std, sm.corner_P, sm.chain, sm.std,
                          store.bias, store.innovation, store.innovation_var)
    return _Smoothing(store.dx, store.dx_prior, fw.ep_sd, fw.corner_P, None, None,
                      store.bias, store.innovation, store.innovation_var)


def _solution(imu: ImuData, cfg: FilterConfig, su: _Setup, schedule: Schedule, mids, nominal: Nominal,
              fw: _Forward, sm: _Smoothing, smooth: bool, rp, rest_sig, clock) -> Solution:
    """The errors applied to the nominal trajectory (in place), the corners and their joint
    covariance, as a :class:`Solution`."""
    t = imu.t
    n = len(imu)
    ep_idx, ep_flag = schedule.index, schedule.flag
    E = ep_idx.size
    model, meas, noise, init = su.model, su.meas, su.noise, su.init
    K = mids.size
    corners_f = fw.p[mids] if K else np.zeros((0, 3))
    cov_f = np.ascontiguousarray(fw.corner_P[:, IP:IP + 3, IP:IP + 3])
    Pc, chain, ep_sd_s = sm.corner_P, sm.chain, sm.ep_sd
    ep_innov, ep_ivar = sm.innovation, sm.innovation_var
    ba = np.empty((n, 3))
    bg = np.empty((n, 3))
    sd = np.empty((n, NX), np.float32)
    out = Trajectory(nominal.q, nominal.v, nominal.p, ba, bg, sd)  # in place over the nominal
    apply_errors(ep_idx, sm.err0, sm.err1, sm.sd, sm.bias, model.attitude_body, nominal, out)
    q, v, p = out.q, out.v, out.p
    corners = p[mids] if K else np.zeros((0, 3))
    corner_cov = None
    if smooth and K <= cfg.max_joint_corners:
        corner_cov = np.zeros((3 * K, 3 * K))
        if K:
            corner_position_cov(chain, Pc, corner_cov)
    elif not smooth and K <= cfg.max_joint_corners:
        corner_cov = np.zeros((3 * K, 3 * K))
        for m in range(K):
            corner_cov[3 * m:3 * m + 3, 3 * m:3 * m + 3] = cov_f[m]
    zsel = (ep_flag & ZUPT) > 0
    t_smooth = time.perf_counter() - clock[0]
    c_smooth = time.process_time() - clock[1]
    return Solution(
        t=t, p=p, v=v, q=q, ba=ba, bg=bg,
        std_p=sd[:, IP:IP + 3], std_v=sd[:, IV:IV + 3], std_att=sd[:, IE:IE + 3], std_ba=sd[:, IBA:IBA + 3],
        std_bg=sd[:, IBG:IBG + 3],
        p_filter=fw.p, v_filter=fw.v, rests=rp, corner_index=mids, corners=corners,
        corner_cov=corner_cov, corner_state_cov=Pc, corners_filter=corners_f, corner_cov_filter=cov_f,
        zupt_t=t[ep_idx[zsel]], zupt_innovations=ep_innov[zsel], zupt_std=np.sqrt(ep_ivar[zsel]),
        epoch_index=ep_idx, epoch_std_filter=fw.ep_sd, epoch_std_smoothed=ep_sd_s, chain=chain,
        diagnostics=FilterDiagnostics(
            config=cfg, n_epochs=int(E), smoothed=bool(smooth), sigma_zupt=su.sig_zupt,
            zupt_sigma_per_rest=np.sqrt(np.array([float(np.max(x[1], initial=0.0)) if isinstance(x, tuple) else x
                                                  for x in rest_sig]) ** 2 + su.zupt_floor_var),
            n_impacts=int(np.count_nonzero(schedule.noise_index >= 0)),
            n_bridged=int(np.count_nonzero(ep_flag & BRIDGED)), sigma_zaru=math.sqrt(meas.zaru_var[0]),
            q_accel=noise.accel_white, q_gyro=noise.gyro_white, q_bias_accel=noise.accel_bias_drive,
            q_bias_gyro=noise.gyro_bias_drive, k_unmodelled=math.sqrt(noise.unmodelled2), P0=init.P, R0=su.R0,
            attitude_std_frame=cfg.attitude,
            timing=FilterTiming(filter_s=fw.seconds, smoother_s=t_smooth, filter_cpu_s=fw.cpu_seconds,
                                smoother_cpu_s=c_smooth),
            initialised_at_rest=bool(len(rp) and rp[0, 0] <= 1), **fw.extra),
    )
