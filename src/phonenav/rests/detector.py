"""Rest (zero-velocity) detection from accelerometer and gyro together.

An accelerometer alone cannot tell a slow level move from a tilt: a horizontal acceleration
``a`` turns the measured specific force by ``|a|/g`` rad and changes its norm only by
``|a|^2/(2g)``. The gyro tells how the attitude really changed, so the accelerometer is first
turned into one fixed frame with the gyro-integrated attitude,

    F_k = C_k f_k,   C_{k+1} = C_k Exp((w_k - b_w) dt_k),   C_0 = I      (m/s^2, body-0 frame),

and then any change of ``F`` is acceleration (the gravity direction predicted by the gyro is
subtracted). At rest ``F`` is constant (``-g`` plus the accelerometer bias, in body-0 axes) and
the bias-free gyro reads only noise.

Four stages, all in units of the sensor noise (per-sample sigmas ``s_a``, m/s^2, ``s_w``, rad/s):

1. Window test (SHOE-type GLRT, centred window ``W_k`` of ``n_k`` samples, mean ``Fbar_k``)::

       T_k = sum_{j in W_k} |F_j - Fbar_k|^2 / s_a^2  +  sum_{j in W_k} |w_j - b_w|^2 / s_w^2

   Under rest with white Gaussian noise ``T_k ~ chi2(6 n_k - 3)`` (dimensionless). Samples with
   ``T_k <= chi2.isf(p_false, dof)`` are rest candidates; hysteresis: a candidate must reach
   ``chi2.isf(p_seed, dof)`` somewhere, and a motion between two candidates must reach
   ``chi2.isf(p_confirm, dof)`` (or stage 2's confirm level) somewhere, else it is a false alarm
   and turned back to rest (a long static record stays one rest).

2. Reference test (long baseline: it sees slow smooth moves whose acceleration hardly changes
   within one window, which stage 1 misses)::

       D_k = |Fbar_k - F_ref,k|^2 / (s_a^2 (1/m_k + 1/M_k))   ~ chi2(3) under rest,

   ``Fbar_k`` the mean of ``F`` over the candidate samples of a short centred window
   (``ref_window_s``), ``F_ref,k`` the mean over the current rest samples of a long centred
   window (``ref_span_s``) outside the short one. Samples above ``chi2.isf(p_ref, 3)`` leave;
   a few passes re-estimate the references. The first pass takes a median instead of the mean
   (:func:`_robust_reference_statistic`): a move without rotation may still lie inside the
   candidates, and a mean over them would drag whole rests out with it.

3. Velocity and jump check between consecutive rests (a slow move can pause its acceleration at
   speed): the velocity gained since the last rest, ``dv = sum (F_j - F_ref(t_j)) dt_j``, and the
   jump of ``F`` between the rests, which only the accelerometer bias turning with the phone may
   explain, must both be consistent with zero (:func:`_velocity_check`).

4. Boundary refinement: each rest boundary moves to the maximum-likelihood onset of a ramp-and-hold
   of the normalised residuals ``[(F - F_ref)/s_a, (w - b_w)/s_w]`` nearby (moves start with a
   linear rise of acceleration and rate), if that fit is significant and moves it at most
   ``refine_max_shift_s``.

Rests shorter than ``min_rest_s`` are dropped at each stage.

Noise sigmas come from a :class:`~phonenav.imu.SensorProfile` if given (``density*sqrt(fs)``,
plus the quantisation ``LSB^2/12``), else from the data: the ``quiet_quantile`` of window
variances divided by the same quantile of ``chi2(nu)/nu`` (unbiased when at least that fraction of
windows is at rest), corrected for the lag-1 correlation of resampled streams. The gyro bias
``b_w`` is the mean gyro over the stage-1 candidates. Moving sums are cumulative sums; the cost is
O(N) numpy plus one numba loop for ``C_k`` (about 1 s per 10^6 samples).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numba
import numpy as np
from scipy import special

from ..data import ImuData
from ..quantiles import chi2_isf, norm_isf
from ..quat import normalized, quat_mul, rotate_vector, rotvec_to_quat
from ._windows import (_chi2_isf, _csum, _drop_short, _mask_from, _moving_sum, _samples, _segment_reduce,
                       _segments, _window_bounds)
from .config import Rest, RestConfig
from .noise import NoiseLevels, estimate_noise
from .onset import refine_segments


@dataclass
class RestStatistic:
    """Per-sample test statistics (for plotting and checks).

    Attributes:
        t: (N,) time, s.
        T: (N,) window statistic ``T_k`` (dimensionless, chi2(dof) under rest).
        dof: (N,) its degrees of freedom ``6 n_k - 3`` (smaller near the ends).
        threshold: (N,) detection threshold ``chi2.isf(p_false, dof)``.
        D: (N,) reference statistic ``D_k`` (chi2(3) under rest) inside candidates, NaN elsewhere.
        D_threshold: ``chi2.isf(p_ref, 3)``.
        rest_mask: (N,) bool, final rest samples.
        noise: the :class:`NoiseLevels` used.
        rejected: ``(i_start, i_end, reason, dropped)`` of the rest candidates the velocity check
            dropped (``dropped`` True) or found doubtful but kept (False); ``reason`` ``'velocity'``
            or ``'jump'``; sample indices as in :class:`Rest` (before boundary refinement).
    """

    t: np.ndarray
    T: np.ndarray
    dof: np.ndarray
    threshold: np.ndarray
    D: np.ndarray
    D_threshold: float
    rest_mask: np.ndarray
    noise: NoiseLevels
    rejected: tuple = ()

    @property
    def normalized(self) -> np.ndarray:
        """``T_k / dof_k``: about 1 at rest, larger when moving."""
        return self.T / self.dof



# ---------------------------------------------------------------------------------------------
# attitude and noise


@numba.njit(cache=True)
def _rotate_to_first(accel, gyro, dt):
    """``F_k = C_k f_k`` with ``C_{k+1} = C_k Exp(w dt)`` (w = mean of samples k, k+1), via quaternions."""
    n = accel.shape[0]
    out = np.empty_like(accel)
    qx, qy, qz, qw = 0.0, 0.0, 0.0, 1.0
    for k in range(n):
        out[k, 0], out[k, 1], out[k, 2] = rotate_vector(qx, qy, qz, qw, accel[k, 0], accel[k, 1], accel[k, 2])
        if k == n - 1:
            break
        dx, dy, dz, dw = rotvec_to_quat(0.5 * (gyro[k, 0] + gyro[k + 1, 0]) * dt[k],
                                        0.5 * (gyro[k, 1] + gyro[k + 1, 1]) * dt[k],
                                        0.5 * (gyro[k, 2] + gyro[k + 1, 2]) * dt[k], True)
        qx, qy, qz, qw = quat_mul(qx, qy, qz, qw, dx, dy, dz, dw)
        qx, qy, qz, qw = normalized(qx, qy, qz, qw)
    return out


def gyro_compensated_accel(imu: ImuData, gyro_bias: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) specific force turned into the body frame of the first sample, ``F_k = C_k f_k``, m/s^2.

    Args:
        imu: the recording.
        gyro_bias: (3,) gyro bias subtracted before integrating ``C_k``, rad/s (zero if None).
    """
    b = np.zeros(3) if gyro_bias is None else np.asarray(gyro_bias, float)
    return _rotate_to_first(imu.accel, imu.gyro - b, np.diff(imu.t))


# ---------------------------------------------------------------------------------------------
# the tests


def _window_statistic(F, wb, sa, sg, w):
    """``T_k`` and its dof for centred windows of ``w`` samples (see module docstring)."""
    n = F.shape[0]
    lo, hi = _window_bounds(n, w)
    cnt = (hi - lo).astype(float)
    F0 = F[0].copy()
    Fc = F - F0
    s1 = _moving_sum(_csum(Fc), lo, hi)
    s2 = _moving_sum(_csum((Fc**2).sum(axis=1)), lo, hi)
    scatter = np.maximum(s2 - (s1**2).sum(axis=1) / cnt, 0.0)
    g2 = _moving_sum(_csum((wb**2).sum(axis=1)), lo, hi)
    T = scatter / sa**2 + g2 / sg**2
    return T, 6 * cnt - 3



def _reference_statistic(F, sa, cand_sums, mask, short, long):
    """``D_k = |Fbar_k - F_ref,k|^2 / (s_a^2 (1/m_k + 1/M_k))`` (chi2(3) under rest).

    ``Fbar_k``: mean of ``F`` over the ``m_k`` candidate samples of the centred short window
    (``cand_sums`` = their moving sums); ``F_ref,k``: mean over the ``M_k`` rest samples (``mask``)
    of the centred long window outside the short one.
    """
    sC, nC = cand_sums
    cF = _csum(F * mask[:, None])
    cm = _csum(mask.astype(float))
    sL, nL = _moving_sum(cF, *long), _moving_sum(cm, *long)
    sS, nS = _moving_sum(cF, *short), _moving_sum(cm, *short)
    nref = nL - nS
    with np.errstate(invalid="ignore", divide="ignore"):
        d = sC / nC[:, None] - (sL - sS) / nref[:, None]
        D = (d**2).sum(axis=1) / (sa**2 * (1.0 / nC + 1.0 / nref))
    D[nC < 0.5] = 0.0
    D[nref < 0.5] = np.inf  # no rest left around: stays motion
    return D


def _robust_reference_statistic(F, sa, cand_sums, mask, m, span):
    """``D_k`` of :func:`_reference_statistic` with a median reference: the first pass.

    The candidates of a slow level move without rotation (the gyro sees nothing, the window test
    little) run from one rest through the move into the next: a mean over them as ``F_ref`` is
    pulled off by the move's acceleration, so whole rests fail and, once gone from the mask, can
    never be a reference again. Here ``F_ref,k`` is the per-axis median of the means of blocks of
    ``b = m/4`` samples (blocks at least half in ``mask``) within ``span/2`` of sample ``k``'s block,
    leaving out that block and its two neighbours (most of the short window; leaving out all of it
    leaves too few blocks of a rest under ~1.2 s to outvote the move): it stays on the rest value
    while fewer than half the blocks belong to the move, whatever the move's acceleration. Under
    rest ``D_k ~ chi2(3)`` approximately, with the median's variance ``(pi/2) s_a^2 / M_k``
    (``M_k`` the samples of the blocks used; measured on white noise: mean 2.9, tails at 0.1 and
    0.01 as chi2(3)).
    """
    sC, nC = cand_sums
    n = F.shape[0]
    b = max(1, m // 4)
    nb = -(-n // b)
    pad = nb * b - n
    Fm = np.concatenate([F * mask[:, None], np.zeros((pad, 3))]).reshape(nb, b, 3).sum(axis=1)
    cnt = np.concatenate([mask.astype(float), np.zeros(pad)]).reshape(nb, b).sum(axis=1)
    valid = cnt >= 0.5 * b
    means = np.full((nb, 3), np.nan)
    means[valid] = Fm[valid] / cnt[valid, None]
    K = max(2, span // (2 * b))
    offsets = np.concatenate([np.arange(-K, -1), np.arange(2, K + 1)])
    J = np.arange(nb)[:, None] + offsets[None, :]
    Jc = np.clip(J, 0, nb - 1)
    use = (J >= 0) & (J < nb) & valid[Jc]
    nref = (use * cnt[Jc]).sum(axis=1)
    srt = np.sort(np.where(use[..., None], means[Jc], np.nan), axis=1)  # unused blocks (NaN) sort last
    c = use.sum(axis=1)
    rows = np.arange(nb)
    ref = 0.5 * (srt[rows, np.maximum(c - 1, 0) // 2] + srt[rows, np.minimum(c // 2, len(offsets) - 1)])
    blk = np.arange(n) // b
    with np.errstate(invalid="ignore", divide="ignore"):
        d = sC / nC[:, None] - ref[blk]
        D = (d**2).sum(axis=1) / (sa**2 * (1.0 / nC + 0.5 * np.pi / nref[blk]))
    D[nC < 0.5] = 0.0
    D[nref[blk] < 0.5] = np.inf
    return D


def _velocity_check(F, wb, t, mask, sa, cfg, g, impacts=()):
    """Drop rests reached with a velocity or with an unexplained jump of the reference ``F``.

    The test between two rests ``i < j`` (means ``F_1`` over the last ``ref_samples`` of ``i``,
    ``F_2`` over the first of ``j``): the jump ``dF = F_2 - F_1`` can only come from the
    accelerometer bias turning with the phone, ``|dF| <= accel_bias_max * theta`` with ``theta =
    sum |w_j - b_w| dt_j`` the gyro's turn angle over the gap (bound), so
    ``dF^T dF / (s_a^2 (1/n_1 + 1/n_2) + (accel_bias_max theta)^2) > chi2.isf(p_velocity, 3)``
    means one of them still accelerates (a plateau of a slow move). The velocity change is
    ``dv = sum_gap (F_j - F_ref(t_j)) dt_j``,
    ``F_ref`` interpolated linearly in time between ``F_1`` and ``F_2``; under rest-to-rest
    ``dv ~ N(0, P)`` with ``P = s_a^2 sum dt^2 + (s_a^2/n_1 + s_a^2/n_2) (T_gap/2)^2 + (g s_th T_gap)^2``
    (``s_th`` = ``attitude_sigma``); ``dv^T P^-1 dv > chi2.isf(p_velocity, 3)`` means one of them
    was a pause of the acceleration at speed (mid-move of a slow move), not a rest.

    The decision is local, so one rejection never drags the next rests with it: consecutive
    candidates that pass the test are chained (a chain shares one velocity: zero, unless two pauses
    of one move had the same speed). The first chain holds the recording's first rest and stays. A
    later chain is dropped when the rests on either side of it pass the test with each other (it is
    the odd one out: one or more pauses of one move). A single rest that fails with both neighbours
    (or with its only one, at the end) while they fail with each other too is kept but reported:
    the test cannot tell which is wrong (a large accelerometer bias turning with the phone does
    this). Returns ``(mask, flagged)``, ``flagged`` the ``(i_start, i_end, reason, dropped)`` of the
    dropped and the doubtful candidates. A gap holding an impact (sample indices ``impacts``) is
    not tested: the velocity across an impact is unknown.
    """
    seg = _segments(mask)
    if len(seg) < 2:
        return mask, ()
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    cF = _csum(F * dt[:, None])
    ct = _csum(t * dt)
    cdt = _csum(dt)
    cdt2 = _csum(dt**2)
    cth = _csum(np.linalg.norm(wb, axis=1) * dt)
    thr = chi2_isf(cfg.p_velocity, 3)
    hits = np.sort(np.asarray(impacts, dtype=np.int64))

    def fails(i, j):
        a0, a1 = seg[i]
        b0, b1 = seg[j]
        if np.searchsorted(hits, a1 - 1) < np.searchsorted(hits, b0, side="right"):
            return None
        na, nb = min(a1 - a0, cfg.ref_samples), min(b1 - b0, cfg.ref_samples)
        ga = F[a1 - na:a1].mean(axis=0)
        gb = F[b0:b0 + nb].mean(axis=0)
        ta, tb = t[a1 - 1], t[b0]
        Tg = cdt[b0] - cdt[a1]
        # integral of the linear reference over the gap samples
        slope = (gb - ga) / (tb - ta)
        ref_int = ga * Tg + slope * ((ct[b0] - ct[a1]) - ta * Tg)
        dv = (cF[b0] - cF[a1]) - ref_int
        P = sa**2 * (cdt2[b0] - cdt2[a1]) + sa**2 * (1 / na + 1 / nb) * (Tg / 2) ** 2 \
            + (g * cfg.attitude_sigma * Tg) ** 2
        dF = gb - ga
        th = cth[b0] - cth[a1]
        Pj = sa**2 * (1 / na + 1 / nb) + (cfg.accel_bias_max * th) ** 2
        if (dv @ dv) / P > thr:
            return "velocity"
        if (dF @ dF) / Pj > thr:
            return "jump"
        return None

    link = [fails(c - 1, c) for c in range(1, len(seg))]
    chains = [[0]]
    for c in range(1, len(seg)):
        if link[c - 1] is None:
            chains[-1].append(c)
        else:
            chains.append([c])
    keep = np.ones(len(seg), bool)
    rejected = []
    for x in range(1, len(chains)):
        chain = chains[x]
        reason = link[chain[0] - 1]
        if x + 1 < len(chains) and fails(chains[x - 1][-1], chains[x + 1][0]) is None:
            drop = True  # its neighbours agree with each other: it is the odd one out
        elif len(chain) == 1:
            drop = None  # it disagrees with its neighbours, and they with each other
        else:
            continue
        if drop:
            keep[chain] = False
        rejected += [(int(seg[c][0]), int(seg[c][1]), reason, bool(drop)) for c in chain]
    return _mask_from(seg[keep], len(mask)), tuple(rejected)


def _confirm_gaps(mask, ratio):
    """Turn back to rest the gaps of ``mask`` whose largest ``ratio`` (statistic / confirm level) is < 1."""
    gaps = _segments(~mask)
    if len(gaps) == 0:
        return mask
    weak = _segment_reduce(np.maximum, ratio, gaps) < 1.0
    return mask | _mask_from(gaps[weak], len(mask)) if weak.any() else mask


def rest_statistic(imu: ImuData, config: RestConfig | None = None, profile=None,
                   noise: NoiseLevels | None = None, compensated: np.ndarray | None = None,
                   impacts=()) -> RestStatistic:
    """Per-sample window statistic ``T_k``, reference statistic ``D_k``, thresholds and the rest mask.

    The gyro bias is estimated twice: from the quiet windows, then as the mean gyro over the window
    test's candidates (the quiet-window median is biased towards a quantisation level).

    Args:
        imu: the recording.
        config: detector parameters; defaults if None.
        profile: sensor profile giving the noise sigmas, or None to estimate them from the data.
        noise: noise levels already estimated (:func:`~phonenav.rests.noise.estimate_noise`);
            overrides ``profile``.
        compensated: (N, 3) the gyro-compensated specific force ``F`` (m/s^2) to test instead of
            computing it from ``imu`` (e.g. low-passed at full rate, then decimated).
        impacts: sample indices of impacts: the velocity check does not test across them.
    """
    cfg = config or RestConfig()
    if noise is None:
        noise = estimate_noise(imu, cfg, profile)
    cand = _candidates(imu, cfg, noise, compensated)[-1]
    if cand.sum() >= 2:
        noise = replace(noise, gyro_bias=imu.gyro[cand].mean(axis=0))
    F, wb, T, dof, thr, ratio_T, cand = _candidates(imu, cfg, noise, compensated)
    t = imu.t
    fs = imu.rate_hz
    sa = noise.sigma_accel
    D = np.full(len(t), np.nan)
    dthr = float(chi2_isf(cfg.p_ref, 3))
    mask = cand
    n = len(t)
    if cfg.ref_window_s > 0 and cand.any():
        m = _samples(cfg.ref_window_s, fs, 2)
        short = _window_bounds(n, m)
        long = _window_bounds(n, max(_samples(cfg.ref_span_s, fs, 2), 3 * m))
        cand_sums = (_moving_sum(_csum(F * cand[:, None]), *short),
                     _moving_sum(_csum(cand.astype(float)), *short))
        dconf = float(chi2_isf(cfg.p_confirm, 3))
        span = max(_samples(cfg.ref_span_s, fs, 2), 3 * m)
        for p in range(1 + max(1, cfg.ref_passes)):
            if p == 0:  # robust start: the candidates may still hold slow moves
                D = _robust_reference_statistic(F, sa, cand_sums, mask, m, span)
            else:
                D = _reference_statistic(F, sa, cand_sums, mask, short, long)
            D[~cand] = np.nan
            new = cand & (D <= dthr)
            ratio = np.maximum(ratio_T, np.nan_to_num(D, nan=0.0) / dconf)
            new = _confirm_gaps(new, ratio) & cand
            new = _drop_short(new, t, cfg.min_rest_s)
            if np.array_equal(new, mask):
                break
            mask = new
    rejected = ()
    if cfg.p_velocity > 0:
        g = float(np.median(np.linalg.norm(imu.accel[::max(1, n // 10000)], axis=1)))
        mask, rejected = _velocity_check(F, wb, t, mask, sa, cfg, g, impacts)
    if cfg.onset_reach_s > 0:
        seg = _segments(mask)
        if len(seg):
            E = np.hstack([F / sa, wb / noise.sigma_gyro])
            seg = refine_segments(E, t, seg, fs, cfg)
            seg = seg[(seg[:, 1] - seg[:, 0]) >= max(1, _samples(cfg.min_rest_s, fs))]
            mask = _mask_from(seg, n)
    else:
        for _ in range(cfg.refine_passes if cfg.refine_s > 0 else 0):
            mask = _refine_boundaries(F, wb, t, mask, sa, noise.sigma_gyro, cfg, fs)
    return RestStatistic(t, T, dof, thr, D, dthr, mask, noise, rejected)


def _refine_boundaries(F, wb, t, mask, sa, sg, cfg, fs):
    """Move each rest boundary to the ML onset of a ramp (change point) near it.

    Around a rest end ``b`` the normalised residuals ``e_j = [(F_j - F_ref)/s_a, (w_j - b_w)/s_w]``
    (6-vector, ``F_ref`` the mean over the rest before the window) are fitted by ``e_j = r x_j``,
    ``x_j = min((t_j - t_c)_+, refine_hold_s)``: moves start with a linear rise of acceleration and
    rate, and fast ones saturate within the window (a pure ramp would put their onset too early).
    The change point ``c`` maximises the fit's chi2 reduction ``|sum_j x_j e_j|^2 / sum_j x_j^2``.
    Rest starts are done the same way, time reversed. Kept only if the reduction exceeds
    ``chi2.isf(p_ref, 6)``.
    """
    n = len(t)
    seg = _segments(mask)
    Li = _samples(cfg.refine_s, fs, 3)  # into the rest
    Lo = _samples(cfg.refine_out_s, fs, 1)  # into the motion
    R = _samples(cfg.refine_ref_s, fs, 5)
    if len(seg) == 0 or cfg.refine_s <= 0:
        return mask
    E = np.hstack([F / sa, wb / sg])
    cE = _csum(E)
    thr = chi2_isf(cfg.p_ref, 6)
    out = seg.copy()
    for side in (1, 0):  # 1: rest ends (motion after), 0: rest starts (motion before)
        b = seg[:, side]
        ok = (b > 0) & (b < n)
        if side == 1:
            rel = np.arange(-Li, Lo)
            r0, r1 = np.maximum(seg[:, 0], b - Li - R), b - Li
        else:
            rel = np.arange(-Lo, Li)
            r0, r1 = b + Li, np.minimum(seg[:, 1], b + Li + R)
        ok &= (r1 - r0) >= 5
        ok &= (b + rel[0] >= 0) & (b + rel[-1] < n)
        idx = np.flatnonzero(ok)
        if len(idx) == 0:
            continue
        for chunk in np.array_split(idx, max(1, len(idx) // 256)):
            bb = b[chunk]
            ref = (cE[r1[chunk]] - cE[r0[chunk]]) / (r1[chunk] - r0[chunk])[:, None]
            J = bb[:, None] + rel[None, :]  # (B, 2L) sample indices
            e = E[J]
            e[..., :3] -= ref[:, None, :3]  # the gyro residual needs no reference
            tt = t[J]
            # x[b, c, j] = (t_j - t_c)_+ for ends, (t_c - t_j)_+ for starts
            d = tt[:, None, :] - tt[:, :, None]
            x = np.clip(d if side == 1 else -d, 0.0, cfg.refine_hold_s if cfg.refine_hold_s > 0 else np.inf)
            sxx = (x**2).sum(axis=2)
            sxe = np.matmul(x, e)
            with np.errstate(invalid="ignore", divide="ignore"):
                red = np.where(sxx > 0, (sxe**2).sum(axis=2) / sxx, 0.0)
            c = np.argmax(red, axis=1)
            good = red[np.arange(len(c)), c] > thr
            shift = rel[c] + (1 if side == 1 else 0)
            good &= np.abs(shift) <= cfg.refine_max_shift_s * fs
            out[chunk[good], side] = (bb + shift)[good]
    keep = (out[:, 1] - out[:, 0]) >= max(1, _samples(cfg.min_rest_s, fs))
    out = out[keep]
    if len(out) > 1:  # refined neighbours must not overlap
        out[1:, 0] = np.maximum(out[1:, 0], out[:-1, 1])
    return _mask_from(out, n)


def _candidates(imu: ImuData, cfg: RestConfig, noise: NoiseLevels, F=None):
    """Window test: ``F``, bias-free gyro, ``T``, dof, threshold, ``T``/confirm level, candidate mask."""
    t = imu.t
    wb = imu.gyro - noise.gyro_bias
    if F is None:
        F = gyro_compensated_accel(imu, noise.gyro_bias)
    w = _samples(cfg.window_s, imu.rate_hz, 2)
    T, dof = _window_statistic(F, wb, noise.sigma_accel, noise.sigma_gyro, w)
    thr = _chi2_isf(cfg.p_false, dof)
    ratio_T = T / _chi2_isf(cfg.p_confirm, dof)
    cand = T <= thr
    seg = _segments(cand)
    if len(seg):
        seeded = _segment_reduce(np.minimum, T - _chi2_isf(cfg.p_seed, dof), seg) <= 0
        cand = _mask_from(seg[seeded], len(t))
    cand = _confirm_gaps(cand, ratio_T)
    cand = _drop_short(cand, t, cfg.min_rest_s)
    return F, wb, T, dof, thr, ratio_T, cand


def _confidence(st: RestStatistic, seg, p_false):
    """``Phi(z_thr - mean z_k)`` per segment (see :class:`Rest`)."""
    nu = st.dof
    z = ((st.T / nu) ** (1 / 3) - (1 - 2 / (9 * nu))) / np.sqrt(2 / (9 * nu))
    cz = _csum(z)
    zbar = (cz[seg[:, 1]] - cz[seg[:, 0]]) / (seg[:, 1] - seg[:, 0])
    return special.ndtr(norm_isf(p_false) - zbar)


def detect_rests(imu: ImuData, config: RestConfig | None = None, profile=None) -> list[Rest]:
    """Rest intervals of ``imu`` (see the module docstring for the tests), in time order.

    ``Rest.t_end`` is the time of the last rest sample (``imu.t[i_end - 1]``).
    :func:`phonenav.rests.find_rests` adds everything after detection (jolts, refinement, notices).

    Args:
        imu: the recording.
        config: detector parameters; defaults if None.
        profile: a :class:`~phonenav.imu.SensorProfile` giving the noise levels; without it they
            are estimated from the quietest windows of the data.
    """
    cfg = config or RestConfig()
    return rests_of(imu, rest_statistic(imu, cfg, profile), cfg)


def rests_of(imu: ImuData, st: RestStatistic, config: RestConfig) -> list[Rest]:
    """The :class:`Rest` intervals of a statistic's rest mask, with their confidence.

    Args:
        imu: the recording the statistic was computed on.
        st: :func:`rest_statistic` of ``imu``.
        config: the detector parameters used (``p_false`` sets the confidence scale).
    """
    seg = _segments(st.rest_mask)
    if len(seg) == 0:
        return []
    conf = _confidence(st, seg, config.p_false)
    return [
        Rest(float(imu.t[a]), float(imu.t[b - 1]), int(a), int(b), float(c))
        for (a, b), c in zip(seg, conf)
    ]

