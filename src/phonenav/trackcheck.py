"""Checks of a tracked walk: innovation monitoring of the ZUPTs and plausibility gates.

Innovation monitoring (:func:`monitor_innovations`), over each ZUPT window ``j`` of a filter pass:

- *the swing before it*: the window's first innovation ``nu_1`` is the velocity error the swing
  built; ``nu_1' S_1^-1 nu_1`` (3 degrees of freedom) above the chi-square quantile ``1 - p``
  means the swing's error model was too small there: flagged (``swing-inconsistent``);
- *the stance*: ``NIS_j = sum nu' S^-1 nu`` over its other epochs, per degree of freedom, against
  the chi-square quantile ``1 - p`` per degree of freedom of ``3 n_eff`` (``n_eff`` the window's
  independent samples: its span over the correlation time of a still foot's motion,
  :data:`STANCE_CORRELATION_S`; the updates are closer than that); above it the window's ZUPT
  sigmas are multiplied by ``sqrt(NIS_j / dof_j)`` and the pass is run again (``zupt-inconsistent``);
- *a foot that moves while "still"*: each update removes ``(1 - r/S) nu`` of velocity; their running
  sum over the window is the velocity the foot gained there (for a still foot it wanders by the
  estimate's own sigma, ``3 sqrt(2 S)`` at most, and does not grow). Where it exceeds both that and
  the stated bound (``StanceConfig.zupt_speed``), the window's sigmas are inflated by the ratio
  to the band (``zupt-drift``). (Cutting such windows was tried: on real walks it removed ZUPTs
  the closure needs.)

Plausibility gates (:func:`plausibility`): a speed (3-D) above ``max_speed`` sustained over
``speed_window_s``; an unaided height range above ``max_height_m`` on a walk whose strides do not
climb; swings that end with velocity errors of metres per second; rates beyond a MEMS gyro's
range; stances whose measured gravity direction disagrees with the navigated attitude. Each gives
a Notice of severity ``"unreliable"`` (the JSON's ``reliable: false``) naming what it found.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .data import Notice
from .quantiles import chi2_ppf

#: Swing-end velocity error (m/s) no walking foot makes, and the share of swings that may show it.
SWING_ERROR_MPS = 3.0
SWING_ERROR_SHARE = 0.25
#: A foot's rate above this (rad/s, ~2000 deg/s: the end of a MEMS gyro's range) is another unit.
MAX_RATE = 35.0
#: Angle between the measured gravity direction in a stance and the navigated one, deg.
MAX_TILT_DEG = 10.0
#: Correlation time of a still foot's residual motion (the sole's give, tremor at 3-10 Hz), s.
STANCE_CORRELATION_S = 0.1
#: Longest cut-off window still worth a ZUPT, samples.
MIN_WINDOW = 2


@dataclass
class Monitor:
    """Innovation monitoring of one pass (module docstring).

    Attributes:
        pairs: the ZUPT windows ``(i_start, i_end)`` to use.
        inflation: (K,) factor on each window's ZUPT sigmas (1 where consistent).
        changed: whether ``pairs`` or ``inflation`` differ from the pass's.
        window_nis: (K0,) the stance NIS per dof of each window of the pass (NaN: one epoch).
        swing_nis: (K0,) the first epoch's NIS (3 dof) of each window.
        swing_error: (K0, 3) the first innovation of each window, m/s.
        window_t: (K0,) start time of each window, s.
        drift: (K0,) largest velocity removed in sum inside each window, m/s.
        notices: what was found.
        n_cut: windows where the foot moved (inflated).
    """

    pairs: list
    inflation: np.ndarray
    changed: bool
    window_nis: np.ndarray
    swing_nis: np.ndarray
    swing_error: np.ndarray
    window_t: np.ndarray
    drift: np.ndarray
    notices: list = field(default_factory=list)
    n_cut: int = 0

    def to_json_dict(self) -> dict:
        """Counts and worst cases for the JSON."""
        ok = np.isfinite(self.window_nis)
        return {"zupt_windows": int(len(self.window_nis)),
                "stances_inflated": int(np.sum(self.inflation > 1.0)),
                "max_inflation": float(self.inflation.max(initial=1.0)),
                "stance_nis_per_dof_median": float(np.median(self.window_nis[ok])) if ok.any() else None,
                "swing_nis_median": float(np.median(self.swing_nis)) if len(self.swing_nis) else None,
                "windows_drifting": int(self.n_cut),
                "max_drift_mps": float(self.drift.max(initial=0.0))}


def monitor_innovations(imu, sol, pairs, speed, cfg, share: float = 1.0) -> Monitor:
    """NIS per stance and swing, and the velocity removed within each ZUPT window (module docstring).

    Args:
        imu: the recording.
        sol: the pass's :class:`~phonenav.eskf.Solution`.
        pairs: its ZUPT windows ``(i_start, i_end)``.
        speed: (N,) the speed bound ``s_k`` of every sample, m/s.
        cfg: :class:`~phonenav.track.TrackConfig`.
        share: ``c`` of the stance-motion model (the ZUPT variance ``sigma_0^2 + c s_k^2 / 3``).
    """
    nu = np.asarray(sol.zupt_innovations, float)
    S = np.asarray(sol.zupt_std, float) ** 2
    k = np.searchsorted(imu.t, np.asarray(sol.zupt_t, float))
    sig0 = float(sol.meta.get("sigma_zupt", 0.0))
    q_stance = 1.0 - cfg.nis_p
    bound = cfg.stance.zupt_speed
    K = len(pairs)
    wnis = np.full(K, np.nan)
    snis = np.zeros(K)
    serr = np.zeros((K, 3))
    drift = np.zeros(K)
    wt = np.array([imu.t[a] for a, _ in pairs], float)
    inflation = np.ones(K)
    nis_bad = np.zeros(K, bool)
    new_pairs = []
    cuts = []
    for j, (a, b) in enumerate(pairs):
        e = np.flatnonzero((k >= a) & (k < b))
        if e.size == 0:
            new_pairs.append((a, b))
            continue
        z = nu[e] ** 2 / S[e]
        snis[j] = z[0].sum()
        serr[j] = nu[e[0]]
        if j == 0 or e.size < 2:
            new_pairs.append((a, b))
            continue
        r = sig0**2 + share * speed[k[e]] ** 2 / 3.0
        gain = np.clip(1.0 - r[:, None] / S[e], 0.0, 1.0)
        removed = np.cumsum(gain[1:] * nu[e[1:]], axis=0)  # velocity taken out since the first epoch
        band = 3.0 * np.sqrt(2.0 * np.sum(S[e[1:]], axis=1))  # a still foot's estimate wanders by its own sigma
        mag = np.linalg.norm(removed, axis=1)
        over = np.flatnonzero((mag > bound) & (mag > band))
        drift[j] = float(mag.max(initial=0.0))
        dof = 3 * (e.size - 1)
        wnis[j] = z[1:].sum() / dof
        # a still foot's motion is not white from one update to the next: its velocity holds for
        # about STANCE_CORRELATION_S, so the window has that many independent samples per axis
        span = float(imu.t[k[e[-1]]] - imu.t[k[e[1]]])
        n_eff = float(np.clip(span / STANCE_CORRELATION_S + 1.0, 1.0, e.size - 1))
        if wnis[j] > chi2_ppf(q_stance, 3 * n_eff) / (3 * n_eff):
            inflation[j] = float(np.sqrt(wnis[j]))
            nis_bad[j] = True
        if over.size:
            i = over[0]
            cuts.append((float(imu.t[k[e[1 + i]]]), drift[j]))
            inflation[j] = max(inflation[j], float(mag[i] / band[i]))
        new_pairs.append((a, b))
    keep = {p: inflation[i] for i, p in enumerate(pairs)}
    infl = np.array([keep.get(p, 1.0) for p in new_pairs], float)
    notices = []
    n_inf = int(np.sum(nis_bad))
    if n_inf:
        w = int(np.nanargmax(np.where(nis_bad, wnis, -1.0)))
        notices.append(Notice("zupt-inconsistent",
                              f"{n_inf} of {K} stances had ZUPT innovations inconsistent with their sigma (NIS above "
                              f"its chi-square quantile of {100 * q_stance:.1f} %; worst at {wt[w] - imu.t[0]:.2f} s: "
                              f"chi2 = {wnis[w]:.1f} per degree of freedom): their sigma was inflated by "
                              f"sqrt(NIS/dof), up to {inflation[nis_bad].max():.1f} times", "warning"))
    bad_swing = snis[1:] > chi2_ppf(q_stance, 3)
    if bad_swing.any():
        w = 1 + int(np.argmax(snis[1:]))
        notices.append(Notice("swing-inconsistent",
                              f"{int(bad_swing.sum())} of {K - 1} swings ended with a velocity error outside "
                              f"the {100 * q_stance:.1f} % band (worst before {wt[w] - imu.t[0]:.2f} s: "
                              f"{np.linalg.norm(serr[w]):.2f} m/s, chi2 = {snis[w]:.1f} on 3 degrees of freedom): "
                              "the position sigma there is too small", "warning"))
    if cuts:
        notices.append(Notice("zupt-drift",
                              f"the foot moved during {len(cuts)} still-looking window(s): the ZUPTs removed up to "
                              f"{max(c[1] for c in cuts):.3f} m/s in sum, above the {bound:g} m/s bound and their own "
                              f"band (first at {cuts[0][0] - imu.t[0]:.2f} s); their sigma was inflated by that "
                              "ratio", "warning"))
    changed = bool(cuts) or n_inf > 0
    return Monitor(new_pairs, infl, changed, wnis, snis, serr, wt, drift, notices, len(cuts))


def plausibility(imu, sol, sol_unaided, stances, zupts, cfg, swing_error=None) -> list[Notice]:
    """The gates of a walk (module docstring); notices of severity ``"unreliable"``.

    Args:
        imu: the recording.
        sol: the final :class:`~phonenav.eskf.Solution`.
        sol_unaided: the solution without the level-floor aid.
        stances: the stances (foot on the ground).
        zupts: the ZUPT windows (foot still).
        cfg: :class:`~phonenav.track.TrackConfig`.
        swing_error: (K, 3) the first innovation of every ZUPT window of the first pass, m/s
            (:attr:`Monitor.swing_error`; None: from ``sol``).
    """
    out = []
    t, p = imu.t, sol.p
    W = cfg.speed_window_s
    if t[-1] - t[0] > W:
        j = np.searchsorted(t, t + W)
        ok = j < len(t)
        if ok.any():
            i = np.flatnonzero(ok)
            v = np.linalg.norm(p[j[i]] - p[i], axis=1) / (t[j[i]] - t[i])
            m = int(np.argmax(v))
            if v[m] > cfg.max_speed:
                out.append(Notice("track-speed", f"a speed of {v[m]:.1f} m/s held for {W:g} s (from "
                                                 f"{t[i[m]] - t[0]:.1f} s): faster than a person moves on foot "
                                                 f"(bound {cfg.max_speed:g} m/s)", "unreliable"))
    if len(stances) >= 3:
        z = np.array([sol_unaided.p[(s.i_start + s.i_end - 1) // 2, 2] for s in stances])
        steps = np.abs(np.diff(z))
        if np.ptp(z) > cfg.max_height_m and np.median(steps) < 0.5 * 0.08:
            out.append(Notice("height-drift", f"the unaided height spans {np.ptp(z):.2f} m although the median "
                                              f"stride climbs {np.median(steps) * 100:.1f} cm: a drift, not stairs "
                                              f"(bound {cfg.max_height_m:g} m)", "unreliable"))
    if swing_error is None:
        firsts = np.searchsorted(sol.zupt_t, [t[s.i_start] for s in stances[1:]])
        swing_error = np.asarray(sol.zupt_innovations, float)[firsts[firsts < len(sol.zupt_t)]]
    else:
        swing_error = np.asarray(swing_error, float)[1:]
    if len(swing_error):
        e = np.linalg.norm(swing_error, axis=1)
        big = int(np.sum(e > SWING_ERROR_MPS))
        if big > SWING_ERROR_SHARE * len(e):
            out.append(Notice("swing-velocity", f"{big} of {len(e)} swings ended with a velocity error above "
                                                f"{SWING_ERROR_MPS:g} m/s (median {np.median(e):.2f} m/s): no foot "
                                                "makes that; a gyro in other units (deg/s read as rad/s), a sensor "
                                                "flipped or axes swapped do", "unreliable"))
    rate = np.linalg.norm(imu.gyro, axis=1)
    fast = float(np.mean(rate > MAX_RATE))
    if fast > 0.001:
        out.append(Notice("gyro-rate", f"{100 * fast:.1f} % of the samples turn faster than {MAX_RATE:g} rad/s "
                                       f"(max {rate.max():.0f} rad/s = {np.degrees(rate.max()):.0f} deg/s, beyond a "
                                       "MEMS gyro's range): is the gyro in deg/s?", "unreliable"))
    ang = []
    R = sol.R
    for s in zupts:
        a, b = s.i_start, s.i_end
        f = imu.accel[a:b].mean(0)
        up = R[(a + b - 1) // 2] @ f
        ang.append(np.degrees(np.arccos(np.clip(up[2] / max(np.linalg.norm(up), 1e-12), -1.0, 1.0))))
    if ang and (np.median(ang) > MAX_TILT_DEG / 2 or max(ang) > 3 * MAX_TILT_DEG):
        k = int(np.argmax(ang))
        out.append(Notice("stance-tilt", f"the gravity the accelerometer measures where the foot is still points "
                                         f"{np.median(ang):.1f} deg (median; {ang[k]:.0f} deg at "
                                         f"{t[zupts[k].i_start] - t[0]:.1f} s) away "
                                         "from the navigated vertical: the attitude did not follow the sensor "
                                         "(flipped, axes swapped, or a gyro in other units)", "unreliable"))
    return out


__all__ = ["Monitor", "monitor_innovations", "plausibility"]
