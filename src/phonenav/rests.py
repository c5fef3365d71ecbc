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
   a few passes re-estimate the references.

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

from dataclasses import dataclass, field, replace

import numba
import numpy as np
from scipy import special, stats

from .data import ImuData

#: Plausibility caps for noise estimated from the data (per sqrt(Hz)): above these the quiet
#: windows are not at rest (a phone that never rests), and the caps are used instead.
MAX_ACCEL_DENSITY = 2e-3 * 9.81  # 2 mg/sqrt(Hz)
MAX_GYRO_DENSITY = np.deg2rad(0.1)  # 0.1 deg/s/sqrt(Hz)


@dataclass(frozen=True)
class RestConfig:
    """Parameters of :func:`detect_rests`. Defaults suit a phone resting ~1-3 s on corners.

    Attributes:
        window_s: length of the window test's centred window, s.
        p_false: per-window false-alarm probability under rest of the window test (its threshold).
        p_seed: stricter probability: a candidate must reach ``T < chi2.isf(p_seed)`` somewhere.
        ref_window_s: window of the reference test's mean ``Fbar2``, s (0 disables the test).
        p_ref: false-alarm probability of the reference test per sample.
        ref_span_s: span of the local reference ``F_ref`` (rest samples around the short window), s.
        ref_passes: re-estimate passes of the reference test.
        p_confirm: a motion between rests must reach ``chi2.isf(p_confirm)`` (window or reference
            test) somewhere, else it is a false alarm and turned back to rest.
        p_velocity: false-alarm probability of the velocity check between rests (0 disables).
        attitude_sigma: gyro-integration attitude error over one move assumed by that check, rad.
        accel_bias_max: largest accelerometer bias that may turn with the phone, m/s^2.
        ref_samples: samples at each end of a rest used as its reference in the velocity check.
        refine_s: change-point search reaches this far into the rest, s (0: no refinement).
        refine_out_s: ... and this far into the motion, s.
        refine_ref_s: span of rest beyond the search giving the change-point fit's reference, s.
        refine_max_shift_s: a refined boundary moving farther than this is not trusted (kept), s.
        refine_passes: refinement passes (each re-centred on the previous result).
        refine_hold_s: the fitted ramp rises for this long, then holds (0: pure ramp), s.
        min_rest_s: shorter rests are dropped, s.
        noise_scale: multiplies both noise sigmas (>1 tolerates micro-motion of real rests).
        quiet_window_s: window of the noise estimate from data, s.
        quiet_quantile: quantile of window variances taken as the rest noise.
    """

    window_s: float = 0.1
    p_false: float = 1e-4
    p_seed: float = 0.5
    ref_window_s: float = 0.25
    p_ref: float = 1e-4
    ref_span_s: float = 2.0
    ref_passes: int = 4
    p_confirm: float = 1e-9
    p_velocity: float = 1e-6
    attitude_sigma: float = 3e-4
    accel_bias_max: float = 0.3
    ref_samples: int = 50
    refine_s: float = 0.15
    refine_out_s: float = 0.15
    refine_ref_s: float = 0.5
    refine_max_shift_s: float = 0.08
    refine_passes: int = 1
    refine_hold_s: float = 0.1
    min_rest_s: float = 0.4
    noise_scale: float = 1.0
    quiet_window_s: float = 0.5
    quiet_quantile: float = 0.1

    @classmethod
    def phone(cls, **kw) -> "RestConfig":
        """Defaults for a hand-held phone resting on the corners of an object."""
        return cls(**kw)

    @classmethod
    def foot(cls, **kw) -> "RestConfig":
        """Short stance phases (0.1-0.5 s) of a foot-mounted IMU while walking."""
        base = dict(window_s=0.03, p_false=1e-3, p_seed=0.5, ref_window_s=0.0, p_velocity=0.0,
                    min_rest_s=0.04, refine_s=0.03, refine_out_s=0.03, refine_ref_s=0.02,
                    refine_max_shift_s=0.03, quiet_window_s=0.1, quiet_quantile=0.1)
        base.update(kw)
        return cls(**base)


@dataclass(frozen=True)
class Rest:
    """One detected rest: samples ``imu.t[i_start:i_end]`` (``i_end`` exclusive).

    ``confidence`` in [0, 1] is ``Phi(z_thr - zbar)``: ``zbar`` is the mean over the rest of the
    Wilson-Hilferty normal scores ``z_k`` of the window statistic ``T_k`` (``z_k ~ N(0, 1)`` under
    rest) and ``z_thr`` the normal score of ``p_false``. A clean rest scores ~1 (``zbar ~ 0`` vs
    ``z_thr = 3.7``), a rest whose windows sit at the detection threshold 0.5.
    """

    t_start: float
    t_end: float
    i_start: int
    i_end: int
    confidence: float

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


@dataclass
class NoiseLevels:
    """Per-sample noise sigmas used by the tests and where they came from."""

    sigma_accel: float  # m/s^2
    sigma_gyro: float  # rad/s
    gyro_bias: np.ndarray  # (3,) rad/s
    source: str  # 'profile' or 'data'
    warnings: list = field(default_factory=list)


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
    """

    t: np.ndarray
    T: np.ndarray
    dof: np.ndarray
    threshold: np.ndarray
    D: np.ndarray
    D_threshold: float
    rest_mask: np.ndarray
    noise: NoiseLevels

    @property
    def normalized(self) -> np.ndarray:
        """``T_k / dof_k``: about 1 at rest, larger when moving."""
        return self.T / self.dof


# ---------------------------------------------------------------------------------------------
# moving-window sums


def _window_bounds(n: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Start (inclusive) and end (exclusive) of the centred ``w``-sample window at each sample."""
    k = np.arange(n)
    lo = np.clip(k - w // 2, 0, n)
    hi = np.clip(k - w // 2 + w, 0, n)
    return lo, hi


def _csum(x: np.ndarray) -> np.ndarray:
    c = np.zeros((x.shape[0] + 1,) + x.shape[1:])
    np.cumsum(x, axis=0, out=c[1:])
    return c


def _moving_sum(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``c[hi] - c[lo]`` for centred windows: slices inside, index arrays only at the two ends."""
    n = lo.shape[0]
    w = int(hi[n // 2] - lo[n // 2])
    h = int(n // 2 - lo[n // 2])
    k0, k1 = h, n - w + h + 1  # samples whose window is whole
    if k1 <= k0 or w <= 0:
        return c[hi] - c[lo]
    out = np.empty((n,) + c.shape[1:])
    out[k0:k1] = c[w:w + k1 - k0] - c[: k1 - k0]
    out[:k0] = c[hi[:k0]] - c[lo[:k0]]
    out[k1:] = c[hi[k1:]] - c[lo[k1:]]
    return out


def _samples(seconds: float, rate: float, minimum: int = 1) -> int:
    return max(minimum, int(round(seconds * rate)))


# ---------------------------------------------------------------------------------------------
# attitude and noise


@numba.njit(cache=True)
def _rotate_to_first(accel, gyro, dt):
    """``F_k = C_k f_k`` with ``C_{k+1} = C_k Exp(w dt)`` (w = mean of samples k, k+1), via quaternions."""
    n = accel.shape[0]
    out = np.empty_like(accel)
    qw, qx, qy, qz = 1.0, 0.0, 0.0, 0.0
    for k in range(n):
        # rotate f_k by q = C_k
        vx, vy, vz = accel[k, 0], accel[k, 1], accel[k, 2]
        tx = 2.0 * (qy * vz - qz * vy)
        ty = 2.0 * (qz * vx - qx * vz)
        tz = 2.0 * (qx * vy - qy * vx)
        out[k, 0] = vx + qw * tx + (qy * tz - qz * ty)
        out[k, 1] = vy + qw * ty + (qz * tx - qx * tz)
        out[k, 2] = vz + qw * tz + (qx * ty - qy * tx)
        if k == n - 1:
            break
        ax = 0.5 * (gyro[k, 0] + gyro[k + 1, 0]) * dt[k]
        ay = 0.5 * (gyro[k, 1] + gyro[k + 1, 1]) * dt[k]
        az = 0.5 * (gyro[k, 2] + gyro[k + 1, 2]) * dt[k]
        ang = np.sqrt(ax * ax + ay * ay + az * az)
        if ang > 1e-12:
            s = np.sin(0.5 * ang) / ang
            dw, dx, dy, dz = np.cos(0.5 * ang), ax * s, ay * s, az * s
        else:
            dw, dx, dy, dz = 1.0, 0.5 * ax, 0.5 * ay, 0.5 * az
        qw, qx, qy, qz = (
            qw * dw - qx * dx - qy * dy - qz * dz,
            qw * dx + qx * dw + qy * dz - qz * dy,
            qw * dy - qx * dz + qy * dw + qz * dx,
            qw * dz + qx * dy - qy * dx + qz * dw,
        )
        nq = np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / nq, qx / nq, qy / nq, qz / nq
    return out


def gyro_compensated_accel(imu: ImuData, gyro_bias: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) specific force turned into the body frame of the first sample, ``F_k = C_k f_k``, m/s^2."""
    b = np.zeros(3) if gyro_bias is None else np.asarray(gyro_bias, float)
    return _rotate_to_first(imu.accel, imu.gyro - b, np.diff(imu.t))


def _window_var(x: np.ndarray, w: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-window (non-overlapping, ``w`` samples) pooled variance over the 3 axes, window means,
    and lag-1 autocorrelation."""
    m = x.shape[0] // w
    xb = x[: m * w].reshape(m, w, 3)
    mean = xb.mean(axis=1)
    d = xb - mean[:, None, :]
    ss = (d**2).sum(axis=(1, 2))
    var = ss / (3 * (w - 1))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = (d[:, 1:] * d[:, :-1]).sum(axis=(1, 2)) / ss
    return var, mean, rho


def _median_or_zero(x: np.ndarray) -> float:
    """Median of the finite values (a lag correlation of noise-free windows is undefined), else 0."""
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else 0.0


def estimate_noise(imu: ImuData, config: RestConfig | None = None, profile=None) -> NoiseLevels:
    """Per-sample noise sigmas (from ``profile`` if given, else from the quietest data windows) and gyro bias.

    From data: ``s^2 = Q_q(var_win) / (chi2.ppf(q, nu)/nu)``, ``nu = 3(w-1)``, over non-overlapping
    windows of ``quiet_window_s``, times ``1 + 2 rho_1`` (lag-1 autocorrelation of the quiet
    windows: resampled streams are low-passed, their window means vary like white noise of that
    level). The gyro bias is the median of the gyro window means over the
    windows quiet in both sensors (both variances below their ``2q`` quantile).
    """
    cfg = config or RestConfig()
    fs = imu.rate_hz
    w = min(_samples(cfg.quiet_window_s, fs, 3), max(len(imu) // 4, 3))
    if len(imu) < 2 * w:
        w = max(2, len(imu) // 2)
    va, _, ra = _window_var(imu.accel, w)
    vg, mg, rg = _window_var(imu.gyro, w)
    nu = 3 * (w - 1)
    q = cfg.quiet_quantile
    corr = stats.chi2.ppf(q, nu) / nu
    warnings: list[str] = []
    quiet = (va <= np.quantile(va, min(1.0, 2 * q))) & (vg <= np.quantile(vg, min(1.0, 2 * q)))
    if not quiet.any():
        quiet = vg <= np.quantile(vg, min(1.0, 2 * q))
    bias = np.median(mg[quiet], axis=0)
    if profile is not None:
        sa2 = profile.accel_noise_density**2 * fs + profile.accel_resolution**2 / 12.0
        sg2 = profile.gyro_noise_density**2 * fs + profile.gyro_resolution**2 / 12.0
        src = "profile"
    else:
        # resampled (interpolated) streams are low-passed: lower per-sample variance, correlated
        # neighbours, same low-frequency density; (1 + 2 rho_1) restores the white-equivalent level
        ka = 1.0 + 2.0 * max(0.0, _median_or_zero(ra[quiet]) + 1.0 / w)
        kg = 1.0 + 2.0 * max(0.0, _median_or_zero(rg[quiet]) + 1.0 / w)
        sa2 = np.quantile(va, q) / corr * ka
        sg2 = np.quantile(vg, q) / corr * kg
        src = "data"
        cap_a, cap_g = MAX_ACCEL_DENSITY**2 * fs, MAX_GYRO_DENSITY**2 * fs
        if sa2 > cap_a or sg2 > cap_g:
            warnings.append(
                "noise estimated from the quietest windows is implausibly high for a resting sensor "
                f"(accel {np.sqrt(sa2 / fs) / 9.81 * 1e6:.0f} ug/sqrt(Hz), gyro "
                f"{np.rad2deg(np.sqrt(sg2 / fs)):.3f} deg/s/sqrt(Hz)): the sensor may never rest"
            )
            sa2, sg2 = min(sa2, cap_a), min(sg2, cap_g)
        tiny = 1e-12
        sa2, sg2 = max(sa2, tiny), max(sg2, tiny)
    s = cfg.noise_scale
    return NoiseLevels(float(np.sqrt(sa2)) * s, float(np.sqrt(sg2)) * s, bias, src, warnings)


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


def _chi2_isf(p: float, dof: np.ndarray) -> np.ndarray:
    """``chi2.isf(p, dof)`` for integer ``dof`` (a table lookup)."""
    d = np.rint(dof).astype(np.int64)
    return stats.chi2.isf(p, np.arange(1, d.max() + 1))[d - 1]


def _segments(mask: np.ndarray) -> np.ndarray:
    """(K, 2) ``[start, end)`` of the runs of True in ``mask``."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.column_stack([np.flatnonzero(d == 1), np.flatnonzero(d == -1)])


def _mask_from(seg: np.ndarray, n: int) -> np.ndarray:
    d = np.zeros(n + 1, int)
    np.add.at(d, seg[:, 0], 1)
    np.add.at(d, seg[:, 1], -1)
    return np.cumsum(d[:-1]) > 0


def _drop_short(mask: np.ndarray, t: np.ndarray, min_s: float) -> np.ndarray:
    seg = _segments(mask)
    if len(seg) == 0:
        return mask
    tt = np.append(t, t[-1] + (t[-1] - t[-2]))
    keep = (tt[seg[:, 1]] - tt[seg[:, 0]]) >= min_s
    return _mask_from(seg[keep], len(mask))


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


def _velocity_check(F, wb, t, mask, sa, cfg, g):
    """Drop rests reached with a velocity or with an unexplained jump of the reference ``F``.

    Between the last accepted rest (mean ``F_1`` over its last ``ref_samples``) and the next
    candidate (``F_2``, first ``ref_samples``): the jump ``dF = F_2 - F_1`` can only come from the
    accelerometer bias turning with the phone, ``|dF| <= accel_bias_max * theta`` with ``theta =
    sum |w_j - b_w| dt_j`` the gyro's turn angle over the gap (bound), so
    ``dF^T dF / (s_a^2 (1/n_1 + 1/n_2) + (accel_bias_max theta)^2) > chi2.isf(p_velocity, 3)``
    means the candidate still accelerates (a plateau of a slow move). The velocity change is
    ``dv = sum_gap (F_j - F_ref(t_j)) dt_j``,
    ``F_ref`` interpolated linearly in time between ``F_1`` and ``F_2``; under rest-to-rest
    ``dv ~ N(0, P)`` with ``P = s_a^2 sum dt^2 + (s_a^2/n_1 + s_a^2/n_2) (T_gap/2)^2 + (g s_th T_gap)^2``
    (``s_th`` = ``attitude_sigma``); a rest with ``dv^T P^-1 dv > chi2.isf(p_velocity, 3)`` was
    a pause of the acceleration at speed (mid-move of a slow move), not a rest.
    """
    seg = _segments(mask)
    if len(seg) < 2:
        return mask
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    cF = _csum(F * dt[:, None])
    ct = _csum(t * dt)
    cdt = _csum(dt)
    cdt2 = _csum(dt**2)
    cth = _csum(np.linalg.norm(wb, axis=1) * dt)
    thr = stats.chi2.isf(cfg.p_velocity, 3)
    keep = np.ones(len(seg), bool)
    last = 0
    for c in range(1, len(seg)):
        a0, a1 = seg[last]
        b0, b1 = seg[c]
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
        if (dv @ dv) / P > thr or (dF @ dF) / Pj > thr:
            keep[c] = False
        else:
            last = c
    return _mask_from(seg[keep], len(mask))


def _segment_reduce(ufunc, x, seg):
    """``ufunc.reduce(x[a:b])`` for each ``[a, b)`` row of ``seg`` (non-empty, ordered, disjoint)."""
    if len(seg) == 0:
        return np.zeros(0)
    xx = np.append(x, x[-1])
    return ufunc.reduceat(xx, seg.reshape(-1))[::2]


def _confirm_gaps(mask, ratio):
    """Turn back to rest the gaps of ``mask`` whose largest ``ratio`` (statistic / confirm level) is < 1."""
    gaps = _segments(~mask)
    if len(gaps) == 0:
        return mask
    weak = _segment_reduce(np.maximum, ratio, gaps) < 1.0
    return mask | _mask_from(gaps[weak], len(mask)) if weak.any() else mask


def rest_statistic(imu: ImuData, config: RestConfig | None = None, profile=None) -> RestStatistic:
    """Per-sample window statistic ``T_k``, reference statistic ``D_k``, thresholds and the rest mask.

    The gyro bias is estimated twice: from the quiet windows, then as the mean gyro over the window
    test's candidates (the quiet-window median is biased towards a quantisation level).
    """
    cfg = config or RestConfig()
    noise = estimate_noise(imu, cfg, profile)
    cand = _candidates(imu, cfg, noise)[-1]
    if cand.sum() >= 2:
        noise = replace(noise, gyro_bias=imu.gyro[cand].mean(axis=0))
    F, wb, T, dof, thr, ratio_T, cand = _candidates(imu, cfg, noise)
    t = imu.t
    fs = imu.rate_hz
    sa = noise.sigma_accel
    D = np.full(len(t), np.nan)
    dthr = float(stats.chi2.isf(cfg.p_ref, 3))
    mask = cand
    n = len(t)
    if cfg.ref_window_s > 0 and cand.any():
        m = _samples(cfg.ref_window_s, fs, 2)
        short = _window_bounds(n, m)
        long = _window_bounds(n, max(_samples(cfg.ref_span_s, fs, 2), 3 * m))
        cand_sums = (_moving_sum(_csum(F * cand[:, None]), *short),
                     _moving_sum(_csum(cand.astype(float)), *short))
        dconf = float(stats.chi2.isf(cfg.p_confirm, 3))
        for _ in range(max(1, cfg.ref_passes)):
            D = _reference_statistic(F, sa, cand_sums, mask, short, long)
            D[~cand] = np.nan
            new = cand & (D <= dthr)
            ratio = np.maximum(ratio_T, np.nan_to_num(D, nan=0.0) / dconf)
            new = _confirm_gaps(new, ratio) & cand
            new = _drop_short(new, t, cfg.min_rest_s)
            if np.array_equal(new, mask):
                break
            mask = new
    if cfg.p_velocity > 0:
        g = float(np.median(np.linalg.norm(imu.accel[::max(1, n // 10000)], axis=1)))
        mask = _velocity_check(F, wb, t, mask, sa, cfg, g)
    for _ in range(cfg.refine_passes if cfg.refine_s > 0 else 0):
        mask = _refine_boundaries(F, wb, t, mask, sa, noise.sigma_gyro, cfg, fs)
    return RestStatistic(t, T, dof, thr, D, dthr, mask, noise)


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
    thr = stats.chi2.isf(cfg.p_ref, 6)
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


def _candidates(imu: ImuData, cfg: RestConfig, noise: NoiseLevels):
    """Window test: ``F``, bias-free gyro, ``T``, dof, threshold, ``T``/confirm level, candidate mask."""
    t = imu.t
    wb = imu.gyro - noise.gyro_bias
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
    return special.ndtr(stats.norm.isf(p_false) - zbar)


def detect_rests(imu: ImuData, config: RestConfig | None = None, profile=None) -> list[Rest]:
    """Rest intervals of ``imu`` (see the module docstring for the tests), in time order.

    ``profile`` (a :class:`~phonenav.imu.SensorProfile`) gives the noise levels; without it they
    are estimated from the quietest windows of the data. ``Rest.t_end`` is the time of the last
    rest sample (``imu.t[i_end - 1]``).
    """
    cfg = config or RestConfig()
    st = rest_statistic(imu, cfg, profile)
    seg = _segments(st.rest_mask)
    if len(seg) == 0:
        return []
    conf = _confidence(st, seg, cfg.p_false)
    return [
        Rest(float(imu.t[a]), float(imu.t[b - 1]), int(a), int(b), float(c))
        for (a, b), c in zip(seg, conf)
    ]


# ---------------------------------------------------------------------------------------------
# reporting


@dataclass
class RestSummary:
    """Counts for messages: number of rests, total rest time, longest motion, start/end at rest."""

    n_rests: int
    rest_time_s: float
    duration_s: float
    starts_at_rest: bool
    ends_at_rest: bool
    longest_motion_s: float
    min_confidence: float

    @property
    def rest_fraction(self) -> float:
        return self.rest_time_s / self.duration_s if self.duration_s > 0 else 0.0


def summarize(imu: ImuData, rests: list[Rest], edge_s: float = 0.5) -> RestSummary:
    """Counts of ``rests`` in ``imu``; a rest within ``edge_s`` of an end counts as starting/ending there."""
    t0, t1 = float(imu.t[0]), float(imu.t[-1])
    bounds = [t0] + [x for r in rests for x in (r.t_start, r.t_end)] + [t1]
    motions = np.diff(bounds)[::2]
    return RestSummary(
        n_rests=len(rests),
        rest_time_s=float(sum(r.duration for r in rests)),
        duration_s=t1 - t0,
        starts_at_rest=bool(rests) and rests[0].t_start - t0 <= edge_s,
        ends_at_rest=bool(rests) and t1 - rests[-1].t_end <= edge_s,
        longest_motion_s=float(motions.max()) if len(motions) else t1 - t0,
        min_confidence=float(min((r.confidence for r in rests), default=0.0)),
    )


def rest_problems(imu: ImuData, rests: list[Rest], expected: int | None = None,
                  require_ends: bool = False, noise: NoiseLevels | None = None) -> list[str]:
    """Human-readable problems with the rests found (empty list: none). The CLI raises on them.

    ``expected``: number of rests the protocol needs (e.g. 5 for a rectangle, 6 for a box).
    ``noise``: the :class:`NoiseLevels` used (``rest_statistic(...).noise``): its warnings are added.
    """
    s = summarize(imu, rests)
    out = list(noise.warnings) if noise is not None else []
    if s.n_rests == 0:
        out.insert(0, f"the phone never rests ({s.duration_s:.1f} s of data, 0 rests found)")
        return out
    if expected is not None and s.n_rests != expected:
        out.append(f"found {s.n_rests} rests, the protocol needs {expected}"
                   f" (rest time {s.rest_time_s:.1f} s of {s.duration_s:.1f} s)")
    if require_ends and not s.starts_at_rest:
        out.append(f"the recording does not start at rest (first rest at {rests[0].t_start - imu.t[0]:.1f} s)")
    if require_ends and not s.ends_at_rest:
        out.append(f"the recording does not end at rest (last rest ends {imu.t[-1] - rests[-1].t_end:.1f} s before the end)")
    return out
