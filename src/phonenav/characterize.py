"""Sensor characterisation of a phone lying still, and multi-position calibration (seed ch. 8).

Static analysis (one recording, phone at rest):

- bias = mean of each axis, with an honest standard error (batch means and the Allan deviation
  at the longest usable averaging time; the larger is reported, never ``sigma / sqrt(N)`` alone);
- overlapping Allan deviation (allantools, octave-spaced ``tau``) with confidence intervals from
  Greenhall's equivalent degrees of freedom;
- noise terms read from it (IEEE Std 952/1431 conventions, per axis, ``y`` = rate or specific
  force): white noise ``N`` from the ``-1/2`` slope, ``sigma(tau) = N / sqrt(tau)`` (N = value at
  tau = 1 s; ARW / VRW, units ``[y]/sqrt(Hz)``); bias instability ``B = min sigma / 0.664``
  (flat part, ``0.664 = sqrt(2 ln 2 / pi)``); rate random walk ``K`` from the ``+1/2`` slope,
  ``sigma(tau) = K sqrt(tau / 3)`` (units ``[y]/s/sqrt(Hz)``). A first-order Gauss-Markov
  process (1-sigma ``s``, correlation time ``T``) is also fitted to the whole curve, because
  that is the form the filter and :class:`~phonenav.imu.SensorProfile` use;
- the seed's experiment: integrals of the resting signal over many windows, whose spread grows
  as ``N sqrt(t)`` (random-walk law);
- bias against temperature (least squares, per axis, with an autocorrelation-corrected sigma).

Calibration: from rests in >= 6 orientations, ``f_true = T (f_meas - b)`` with ``T`` upper
triangular (scale on the diagonal, misalignment above it) fitted so that ``|f_true| = g``.

Conventions as in :mod:`phonenav.frames` (SI, ``f = a - g``, lying still screen up reads
``[0, 0, +g]``). No file IO, no plotting here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import allantools
import numpy as np
from scipy import optimize

from .frames import GRAVITY
from .imu import SensorProfile
from .data import ImuData, RecordingError
from .units import EARTH_RATE, G0

DEG = 180.0 / math.pi
"""deg per rad (display factor)."""
BI_FACTOR = math.sqrt(2.0 * math.log(2.0) / math.pi)  # 0.664
GM_PEAK = 0.6174  # max of ADEV / sigma for a first-order Gauss-Markov process ...
GM_PEAK_X = 1.893  # ... reached at tau = 1.893 T

AXES = "xyz"


# ----------------------------------------------------------------------------- Allan deviation


@dataclass
class AllanResult:
    """Overlapping Allan deviation of one channel: ``adev`` at ``tau`` (s) with the 68 %
    confidence interval ``[lo, hi]``, the number of overlapping differences ``n`` and the
    equivalent degrees of freedom ``edf``. Units of ``adev`` are those of the signal."""

    tau: np.ndarray
    adev: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n: np.ndarray
    edf: np.ndarray

    def to_dict(self) -> dict:
        return {k: np.asarray(getattr(self, k)).tolist() for k in ("tau", "adev", "lo", "hi", "n", "edf")}


def octave_taus(n: int, rate_hz: float, max_fraction: float = 0.25) -> np.ndarray:
    """Averaging times ``2^k / rate`` (k = 0, 1, ...) up to ``max_fraction`` of the record."""
    m_max = max(1, int(n * max_fraction))
    m = 2 ** np.arange(0, int(np.floor(np.log2(m_max))) + 1)
    return m / float(rate_hz)


def _local_slope(tau: np.ndarray, adev: np.ndarray) -> np.ndarray:
    """d log(adev) / d log(tau), central differences (one-sided at the ends)."""
    if len(tau) < 2:
        return np.zeros_like(tau)
    return np.gradient(np.log(adev), np.log(tau))


def allan_deviation(x: np.ndarray, rate_hz: float, taus: np.ndarray | None = None) -> AllanResult:
    """Overlapping Allan deviation of a rate-type signal ``x`` (N,) sampled at ``rate_hz``.

    ``sigma^2(tau) = 1/2 <(ybar_{k+m} - ybar_k)^2>`` over all overlapping clusters of ``m`` samples
    (allantools ``oadev``, ``data_type='freq'``). The 68 % interval uses Greenhall's edf with the
    power-law exponent ``alpha`` picked from the local slope ``mu`` (``alpha = -2 mu - 1``,
    rounded to white / flicker / random-walk FM).
    """
    x = np.asarray(x, float)
    if taus is None:
        taus = octave_taus(len(x), rate_hz)
    tau, adev, _, n = allantools.oadev(x, rate=float(rate_hz), data_type="freq", taus=np.asarray(taus, float))
    tau, adev, n = np.asarray(tau), np.asarray(adev), np.asarray(n)
    good = np.isfinite(adev) & (adev > 0) & (n > 0)
    tau, adev, n = tau[good], adev[good], n[good]
    slope = _local_slope(tau, adev)
    alpha = np.clip(np.rint(-2.0 * slope - 1.0), -2, 0).astype(int)
    N = len(x)
    edf = np.empty_like(adev)
    lo = np.empty_like(adev)
    hi = np.empty_like(adev)
    for i in range(len(tau)):
        m = int(round(tau[i] * rate_hz))
        try:
            e = float(allantools.edf_greenhall(alpha=int(alpha[i]), d=2, m=m, N=N, overlapping=True))
        except Exception:  # noqa: BLE001 - fall back to the simple formula
            e = float(allantools.edf_simple(N, m, int(alpha[i])))
        e = max(e, 1.0)
        edf[i] = e
        lo[i], hi[i] = allantools.confidence_interval(adev[i], e, ci=0.6826894921370859)
    return AllanResult(tau, adev, lo, hi, n.astype(float), edf)


def gm_adev(tau, sigma: float, T: float) -> np.ndarray:
    """Allan deviation of a first-order Gauss-Markov process (1-sigma ``sigma``, correlation time
    ``T``): ``sigma^2(tau) = (sigma T / tau)^2 (2 tau/T - 3 + 4 e^{-tau/T} - e^{-2 tau/T})``."""
    x = np.asarray(tau, float) / T
    small = x < 1e-3
    br = np.where(small, (2.0 / 3.0) * x**3, 2 * x - 3 + 4 * np.exp(-x) - np.exp(-2 * x))
    return np.sqrt(np.maximum(br, 0.0)) * sigma / np.maximum(x, 1e-300)


def model_adev(tau, white: float = 0.0, gm_sigma: float = 0.0, gm_tau: float = 1.0, rrw: float = 0.0, flicker: float = 0.0) -> np.ndarray:
    """Allan deviation of independent noise terms: ``N^2/tau + GM(tau) + (0.664 B)^2 + K^2 tau/3``."""
    tau = np.asarray(tau, float)
    v = white**2 / tau + (gm_adev(tau, gm_sigma, gm_tau) ** 2 if gm_sigma > 0 else 0.0) + (BI_FACTOR * flicker) ** 2 + rrw**2 * tau / 3.0
    return np.sqrt(v)


@dataclass
class NoiseFit:
    """Noise terms of one channel read from its Allan deviation (SI, units of the signal ``y``).

    ``white``: ``N``, [y]/sqrt(Hz) (ARW / VRW), ``white_sigma`` its 1-sigma;
    ``bias_instability``: ``B = min adev / 0.664``, [y], at ``bi_tau`` s; ``bi_upper_bound`` is
    True when the curve still falls at the longest tau (then B is only an upper bound);
    ``rrw``: ``K``, [y]/s/sqrt(Hz), or None when no +1/2 slope is seen; ``gm_sigma``, ``gm_tau``:
    white + Gauss-Markov fit of the whole curve; ``rrw_model``: K of that fit when a rate random
    walk beyond the Gauss-Markov rise is needed (else None); ``messages``: plain-language notes.
    """

    white: float
    white_sigma: float
    white_taus: tuple
    bias_instability: float
    bi_tau: float
    bi_upper_bound: bool
    rrw: float | None = None
    rrw_taus: tuple | None = None
    gm_sigma: float | None = None
    gm_tau: float | None = None
    rrw_model: float | None = None
    messages: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def allan_fit(tau, adev, edf=None, white_slope_tol: float = 0.15, name: str = "", short_tau: float = 16.0) -> NoiseFit:
    """Read white noise, bias instability and rate random walk off an Allan deviation curve.

    - White: points left of the minimum with local slope within ``-1/2 +- white_slope_tol``;
      ``N = exp(weighted mean of log(adev sqrt(tau)))`` (weights ``edf``), i.e. the -1/2 line read
      at tau = 1 s (extrapolated if 1 s is not in the range). The weights ``edf exp(-(mu + 1/2)^2 /
      (2 0.02^2))`` favour points whose local slope ``mu`` is closest to -1/2: anti-alias filters
      and resampling onto a common clock pull the shortest taus below the line (slope flatter),
      coloured noise lifts the longer ones (slope flatter too).
    - Bias instability: ``B = adev / 0.664`` at the first local minimum (the floor; a Gauss-Markov
      bump and its fall beyond are not the floor); an upper bound if the curve is still falling at
      the last point (record too short to see the floor).
    - Rate random walk: >= 2 points right of the minimum, rising significantly (lower confidence
      limit above the minimum) with local slope within ``+1/2 +- 0.2``; ``K = adev sqrt(3/tau)``.
    """
    tau = np.asarray(tau, float)
    adev = np.asarray(adev, float)
    edf = np.ones_like(adev) if edf is None else np.asarray(edf, float)
    pre = f"{name}: " if name else ""
    msgs: list[str] = []
    if len(tau) < 3:
        raise ValueError(f"{pre}need at least 3 averaging times for an Allan fit, got {len(tau)}")
    slope = _local_slope(tau, adev)
    rises = np.flatnonzero(np.diff(adev) >= 0)
    i_min = int(rises[0]) if rises.size else len(tau) - 1  # first local minimum: the floor before any GM bump
    # white noise on the -1/2 slope
    cand = np.flatnonzero((np.abs(slope + 0.5) <= white_slope_tol) & (np.arange(len(tau)) <= max(i_min, 1)))
    if cand.size == 0:
        cand = np.array([int(np.argmin(np.abs(slope[: max(i_min, 1) + 1] + 0.5)))])
        msgs.append(f"{pre}no clean -1/2 slope; white noise read at tau = {tau[cand[0]]:.3g} s")
    lw = np.log(adev[cand] * np.sqrt(tau[cand]))
    wts = edf[cand] * np.exp(-0.5 * ((slope[cand] + 0.5) / 0.02) ** 2) + 1e-300
    white = float(np.exp(np.sum(wts * lw) / np.sum(wts)))
    # relative sigma of a deviation with edf e is ~ 1/sqrt(2 e); combine the points as if independent
    # (they are not, so this is optimistic by at most sqrt(#points))
    white_sigma = float(white / math.sqrt(2.0 * np.max(edf[cand])))
    white_taus = (float(tau[cand].min()), float(tau[cand].max()))
    # bias instability at the minimum
    B = float(adev[i_min] / BI_FACTOR)
    k_end = min(4, len(tau))
    end_slope = float(np.polyfit(np.log(tau[-k_end:]), np.log(adev[-k_end:]), 1)[0])
    upper = bool(i_min >= len(tau) - 2 and end_slope < -0.25)
    if upper:
        msgs.append(
            f"{pre}record too short for bias instability: the Allan deviation still falls at the longest "
            f"tau ({tau[-1]:.3g} s), no flat floor seen; B <= {B:.3g} is only an upper bound"
        )
    # rate random walk on a significant +1/2 rise after the minimum
    rrw = None
    rrw_taus = None
    hi_side = np.arange(i_min + 1, len(tau))
    if hi_side.size:
        lo_ci = adev[hi_side] * (1 - 1 / np.sqrt(2 * edf[hi_side]))
        hi_min = adev[i_min] * (1 + 1 / np.sqrt(2 * edf[i_min]))
        ok = hi_side[(np.abs(slope[hi_side] - 0.5) <= 0.2) & (lo_ci > hi_min)]
        if ok.size >= 2:
            lk = np.log(adev[ok] * np.sqrt(3.0 / tau[ok]))
            rrw = float(np.exp(np.sum(edf[ok] * lk) / np.sum(edf[ok])))
            rrw_taus = (float(tau[ok].min()), float(tau[ok].max()))
    if rrw is None and not upper:
        msgs.append(
            f"{pre}no rate random walk (+1/2 slope) seen up to tau = {tau[-1]:.3g} s: record too short for it, or it is below the floor"
        )
    # white + Gauss-Markov (+ RRW) fit of the whole curve, in log space, weights sqrt(2 edf)
    gm_sigma = gm_tau = rrw_model = None
    # weights: statistical precision 1/sqrt(2 edf) with a 3 % model-error floor; short taus out
    w = 1.0 / np.sqrt(1.0 / (2 * edf) + 0.03**2)
    use = tau >= short_tau * tau[0] * (1 - 1e-9)
    if use.sum() < 5:
        use = np.ones_like(use)
    w = np.where(use, w, 0.0)
    lo_T, hi_T = math.log(tau[0]), math.log(20 * tau[-1])

    def fit_model(with_rrw: bool):
        lb, ub = [-np.inf, -np.inf, lo_T], [np.inf, np.inf, hi_T]
        if with_rrw:
            lb.append(-np.inf)
            ub.append(np.inf)

        def res(p):
            k = math.exp(p[3]) if with_rrw else 0.0
            return w * (np.log(model_adev(tau, math.exp(p[0]), math.exp(p[1]), math.exp(p[2]), k)) - np.log(adev))

        best = None
        # several starting correlation times: the fit has local minima (short T vs long T)
        for T0 in np.geomspace(max(tau[i_min], tau[0]), 3 * tau[-1], 4):
            x0 = [math.log(white), math.log(max(adev[min(np.searchsorted(tau, GM_PEAK_X * T0), len(tau) - 1)] / GM_PEAK, 1e-30)),
                  min(max(math.log(T0), lo_T), hi_T - 1e-9)]
            if with_rrw:
                x0.append(math.log(rrw if rrw else adev[-1] * math.sqrt(3 / tau[-1])))
            sol = optimize.least_squares(res, x0, bounds=(lb, ub))
            if best is None or sol.cost < best.cost:
                best = sol
        return best, float(best.fun @ best.fun) / max(int(use.sum()) - len(best.x), 1)

    try:
        sol, chi2 = fit_model(False)
        if rrw is not None and len(tau) > 5:
            sol4, chi4 = fit_model(True)
            K4 = math.exp(sol4.x[3])
            if sol4.success and chi2 > 1.0 and chi4 < 0.5 * chi2 and K4 * math.sqrt(tau[-1] / 3) > 0.3 * adev[-1]:
                sol, chi2, rrw_model = sol4, chi4, K4
        s_, T_ = math.exp(sol.x[1]), math.exp(sol.x[2])
        if sol.success and T_ < 10 * tau[-1] and chi2 < 4.0 and np.max(gm_adev(tau, s_, T_)) > 0.3 * adev[i_min]:
            gm_sigma, gm_tau = float(s_), float(T_)
        else:
            rrw_model = None
    except (ValueError, FloatingPointError):
        rrw_model = None
    if gm_sigma is None:
        gm_sigma, gm_tau = B * BI_FACTOR / GM_PEAK, float(tau[i_min]) / GM_PEAK_X
        msgs.append(f"{pre}Gauss-Markov fit did not converge; used sigma = 0.664 B / 0.617, T = tau_min / 1.89")
    elif rrw is not None and rrw_model is None:
        msgs.append(
            f"{pre}the +1/2 rise is explained by a Gauss-Markov bias (sigma {gm_sigma:.3g}, T {gm_tau:.3g} s), "
            "not a separate rate random walk; the profile uses the Gauss-Markov model"
        )
    return NoiseFit(white, white_sigma, white_taus, B, float(tau[i_min]), upper, rrw, rrw_taus, gm_sigma, gm_tau, rrw_model, msgs)


# ------------------------------------------------------------------------- means and stillness


def standard_error_of_mean(x: np.ndarray, rate_hz: float, n_batches: int = 10) -> tuple[float, dict]:
    """Standard error of the mean of a correlated series (N,).

    Two estimates, the larger is returned: batch means (``std(batch means) / sqrt(n_batches)``)
    and Allan-based (``adev(tau_L) sqrt(tau_L / T)``, the white extrapolation from the longest
    tau with >= 8 independent clusters; exact for white noise, ``adev(T) = SE`` there). The naive
    ``sigma / sqrt(N)`` is returned in the dict for comparison only.
    """
    x = np.asarray(x, float)
    N = len(x)
    T = N / rate_hz
    naive = float(np.std(x, ddof=1) / math.sqrt(N))
    nb = max(2, min(n_batches, N // 2))
    L = N // nb
    bm = x[: nb * L].reshape(nb, L).mean(axis=1)
    se_bm = float(np.std(bm, ddof=1) / math.sqrt(nb))
    m = 2 ** int(max(0, math.floor(math.log2(max(N // 8, 1)))))
    _, ad, _, _ = allantools.oadev(x, rate=rate_hz, data_type="freq", taus=[m / rate_hz])
    se_al = float(ad[0] * math.sqrt((m / rate_hz) / T)) if len(ad) else naive
    return max(se_bm, se_al, naive), {"batch_means": se_bm, "allan": se_al, "naive": naive}


def window_stats(imu: ImuData, window_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Non-overlapping windows: (start index (W,), accel mean (W,3), accel std (W,), gyro mean (W,3),
    gyro std (W,)); the std is that of the vector norm's deviation (root of summed axis variances)."""
    L = max(2, int(round(window_s * imu.rate_hz)))
    W = len(imu) // L
    if W < 1:
        raise RecordingError(imu.source, f"record too short ({imu.duration:.2f} s) for {window_s} s windows")
    a = imu.accel[: W * L].reshape(W, L, 3)
    w = imu.gyro[: W * L].reshape(W, L, 3)
    return (
        np.arange(W) * L,
        a.mean(axis=1),
        np.sqrt(a.var(axis=1).sum(axis=1)),
        w.mean(axis=1),
        np.sqrt(w.var(axis=1).sum(axis=1)),
    )


def check_static(imu: ImuData, g: float = GRAVITY, window_s: float = 1.0, max_tilt_deg: float = 2.0) -> list[str]:
    """Raise :class:`RecordingError` if the phone visibly moved; return warnings for brief bumps.

    A window is disturbed when its accel or gyro std exceeds 5x the 10th percentile of all windows
    (plus a floor of 0.02 m/s^2, 0.005 rad/s). Moving means: more than 1 % of windows disturbed, the
    gravity direction (window means) turning by more than ``max_tilt_deg``, or ``|f|`` far from g.
    """
    src = imu.source
    warnings: list[str] = []
    i0, am, asd, wm, wsd = window_stats(imu, window_s)
    mag = np.linalg.norm(am.mean(axis=0))
    if abs(mag - g) > 0.1 * g:
        raise RecordingError(src, f"mean |specific force| is {mag:.3f} m/s^2, not ~{g:.2f}: not a phone at rest (or wrong units)")
    thr_a = 5 * np.percentile(asd, 10) + 0.02
    thr_w = 5 * np.percentile(wsd, 10) + 0.005
    bad = (asd > thr_a) | (wsd > thr_w)
    u = am / np.linalg.norm(am, axis=1, keepdims=True)
    u0 = np.median(u, axis=0)
    u0 /= np.linalg.norm(u0)
    tilt = np.degrees(np.arccos(np.clip(u @ u0, -1, 1)))
    moved = tilt > max_tilt_deg
    frac = bad.mean()
    if frac > 0.01 or moved.any():
        k = int(np.argmax(bad | moved))
        t_first = imu.t[i0[k]] - imu.t[0]
        why = f"gravity direction turned by up to {tilt.max():.1f} deg" if moved.any() else f"{100 * frac:.0f} % of 1-s windows show motion"
        raise RecordingError(
            src, f"the phone moved ({why}, first at t = {t_first:.1f} s); characterize needs the phone lying still - trim the record or record again"
        )
    if bad.any():
        ts = ", ".join(f"{imu.t[i0[k]] - imu.t[0]:.0f}" for k in np.flatnonzero(bad)[:5])
        warnings.append(f"brief disturbances at t = {ts} s ({int(bad.sum())} window(s)); they inflate the long-tau Allan deviation")
    return warnings


def _disturbed(imu: ImuData, window_s: float, max_tilt_deg: float):
    i0, am, asd, wm, wsd = window_stats(imu, window_s)
    bad = (asd > 5 * np.percentile(asd, 10) + 0.02) | (wsd > 5 * np.percentile(wsd, 10) + 0.005)
    u = am / np.linalg.norm(am, axis=1, keepdims=True)
    u0 = np.median(u, axis=0)
    u0 /= np.linalg.norm(u0)
    tilt = np.degrees(np.arccos(np.clip(u @ u0, -1, 1)))
    return i0, bad | (tilt > max_tilt_deg)


def trim_handling(imu: ImuData, window_s: float = 1.0, max_trim_fraction: float = 0.2, max_tilt_deg: float = 2.0) -> tuple[ImuData, list[str]]:
    """Cut the handling at the start and end of a static record (putting the phone down, picking
    it up): keep the longest run of undisturbed 1-s windows (criteria of :func:`check_static`)
    less 2 s margins, if it holds >= ``1 - max_trim_fraction`` of the record; else return ``imu``
    unchanged (then :func:`check_static` decides)."""
    if imu.duration < 20 * window_s:
        return imu, []
    i0, bad = _disturbed(imu, window_s, max_tilt_deg)
    if not bad.any():
        return imu, []
    good = np.concatenate([[0], (~bad).astype(int), [0]])
    d = np.diff(good)
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if starts.size == 0:
        return imu, []
    k = int(np.argmax(ends - starts))
    a, b = starts[k] + 2, ends[k] - 2
    if b <= a or (b - a) < (1 - max_trim_fraction) * len(bad) - 4 or bad[starts[k]:ends[k]].any():
        return imu, []
    L = int(i0[1] - i0[0]) if len(i0) > 1 else len(imu)
    j0, j1 = int(i0[a]), int(min(len(imu), i0[b - 1] + L))
    out = imu.slice(j0, j1)
    msg = f"trimmed handling: {imu.t[j0] - imu.t[0]:.0f} s at the start and {imu.t[-1] - imu.t[j1 - 1]:.0f} s at the end"
    return out, [msg]


# ------------------------------------------------------------------------------ temperature


@dataclass
class TemperatureFit:
    """Bias against temperature, per axis: ``y = c0 + c1 (T - T_mean)``, from window means.
    ``coeff``/``sigma`` are (3,) for accel [(m/s^2)/K] and gyro [(rad/s)/K]; the sigma is inflated
    for residual autocorrelation (effective ``n = n (1 - rho)/(1 + rho)``); significant = |t| > 3."""

    window_s: float
    t_range_c: tuple
    accel_coeff: np.ndarray
    accel_sigma: np.ndarray
    gyro_coeff: np.ndarray
    gyro_sigma: np.ndarray
    messages: list = field(default_factory=list)

    @property
    def accel_significant(self) -> np.ndarray:
        return np.abs(self.accel_coeff) > 3 * self.accel_sigma

    @property
    def gyro_significant(self) -> np.ndarray:
        return np.abs(self.gyro_coeff) > 3 * self.gyro_sigma

    def to_json_dict(self) -> dict:
        return {
            "window_s": self.window_s,
            "range_c": list(self.t_range_c),
            "accel_coeff_mps2_per_k": self.accel_coeff.tolist(),
            "accel_coeff_sigma_mps2_per_k": self.accel_sigma.tolist(),
            "accel_significant": self.accel_significant.tolist(),
            "gyro_coeff_radps_per_k": self.gyro_coeff.tolist(),
            "gyro_coeff_sigma_radps_per_k": self.gyro_sigma.tolist(),
            "gyro_significant": self.gyro_significant.tolist(),
            "messages": list(self.messages),
        }


def _regress(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """OLS slope of y on x with its sigma corrected for lag-1 autocorrelation of the residuals."""
    xc = x - x.mean()
    sxx = float(xc @ xc)
    b = float(xc @ (y - y.mean()) / sxx)
    r = y - y.mean() - b * xc
    n = len(x)
    s2 = float(r @ r) / max(n - 2, 1)
    rho = float(np.clip((r[1:] @ r[:-1]) / max(r @ r, 1e-300), 0.0, 0.95)) if n > 3 else 0.0
    infl = (1 + rho) / (1 - rho)
    return b, math.sqrt(s2 / sxx * infl)


def temperature_regression(imu: ImuData, window_s: float | None = None) -> TemperatureFit | None:
    """Regress the window-mean bias of each axis on the window-mean temperature (None without a
    temperature channel). Window: ``max(10 s, T/100)``. A temperature that moves with time cannot
    be told apart from a slow drift; a message says so when |corr(T, t)| > 0.9."""
    if imu.temperature is None:
        return None
    if window_s is None:
        window_s = max(10.0, imu.duration / 100.0)
    L = max(2, int(round(window_s * imu.rate_hz)))
    W = len(imu) // L
    msgs: list[str] = []
    if W < 5:
        raise RecordingError(imu.source, f"record too short for a temperature regression ({W} windows of {window_s:.0f} s, need 5)")
    sl = slice(0, W * L)
    temp = imu.temperature[sl].reshape(W, L).mean(axis=1)
    tt = imu.t[sl].reshape(W, L).mean(axis=1)
    a = imu.accel[sl].reshape(W, L, 3).mean(axis=1)
    w = imu.gyro[sl].reshape(W, L, 3).mean(axis=1)
    span = float(temp.max() - temp.min())
    rng = (float(imu.temperature.min()), float(imu.temperature.max()))
    if span < 0.5:
        msgs.append(f"temperature barely changed ({span:.2f} K): coefficients are not determined")
        nan = np.full(3, np.nan)
        return TemperatureFit(window_s, rng, nan, nan, nan.copy(), nan.copy(), msgs)
    if abs(np.corrcoef(temp, tt)[0, 1]) > 0.9:
        msgs.append("temperature changed steadily with time: a temperature effect cannot be told apart from a slow drift")
    ac, asg = np.array([_regress(temp, a[:, k]) for k in range(3)]).T
    gc, gsg = np.array([_regress(temp, w[:, k]) for k in range(3)]).T
    return TemperatureFit(window_s, rng, ac, asg, gc, gsg, msgs)


# --------------------------------------------------------------------------- integrated spread


def integrated_spread(imu: ImuData, window_s: float = 10.0, n_points: int = 50, compensation: dict | None = None) -> dict:
    """The seed's experiment: integrate the resting signal over K non-overlapping windows.

    Velocity ``v_k(t) = int_0^t (f - mean f) dt`` (gravity and bias removed by the record mean)
    and angle ``theta_k(t) = int_0^t (w - mean w) dt``, trapezoidal, each window from zero. The
    spread across windows (std over k) grows as ``N sqrt(t)`` for white noise (random-walk law)
    and faster once bias instability shows. Returns ``t`` (M,), ``vel_spread``, ``ang_spread``
    (M, 3), ``n_windows``. ``compensation``: ``{"accel": (3,), "gyro": (3,)}`` temperature
    coefficients to remove first (as :func:`characterize` did, ``Characterization.temperature_compensation``).
    """
    L = max(2, int(round(window_s * imu.rate_hz)))
    K = len(imu) // L
    if K < 3:
        raise RecordingError(imu.source, f"record too short for integrated spread ({K} windows of {window_s} s, need 3)")
    dt = np.diff(imu.t[: K * L]).reshape(-1)
    out = {"n_windows": K, "window_s": window_s}
    idx = np.unique(np.geomspace(1, L - 1, n_points).astype(int))
    for key, name, y in (("vel_spread", "accel", imu.accel), ("ang_spread", "gyro", imu.gyro)):
        if compensation is not None and imu.temperature is not None and np.any(compensation.get(name, 0)):
            y = y - np.outer(imu.temperature - imu.temperature.mean(), np.asarray(compensation[name], float))
        z = (y[: K * L] - y.mean(axis=0)).reshape(K, L, 3)
        d = np.diff(imu.t[: K * L]).reshape(-1)
        d = np.concatenate([d, [d[-1]]]).reshape(K, L)[:, :-1, None]
        inc = 0.5 * (z[:, 1:] + z[:, :-1]) * d
        cum = np.concatenate([np.zeros((K, 1, 3)), np.cumsum(inc, axis=1)], axis=1)
        out[key] = cum[:, idx].std(axis=0, ddof=1)
    out["t"] = imu.t[idx] - imu.t[0]
    del dt
    return out


def predicted_spread(t, white: float, gm_sigma: float = 0.0, gm_tau: float = 1.0, rrw: float = 0.0) -> np.ndarray:
    """Std of ``int_0^t y dt`` for the noise model: white ``N^2 t`` (random-walk law), Gauss-Markov
    ``2 s^2 T^2 (t/T - 1 + e^{-t/T})`` (-> ``s^2 t^2`` for t << T: a bias held over the window),
    rate random walk ``K^2 t^3 / 3``."""
    t = np.asarray(t, float)
    x = t / gm_tau
    gm = 2 * gm_sigma**2 * gm_tau**2 * np.where(x < 1e-4, x**2 / 2, x - 1 + np.exp(-x))
    return np.sqrt(white**2 * t + gm + rrw**2 * t**3 / 3)


# ---------------------------------------------------------------------------- characterisation


@dataclass
class SensorStats:
    """Per-axis results for one sensor (SI): mean, bias (mean minus nominal gravity for the accel),
    its standard error, std, Allan deviation and fitted noise terms."""

    mean: np.ndarray
    bias: np.ndarray
    bias_se: np.ndarray
    std: np.ndarray
    allan: list
    fits: list

    def arr(self, attr: str) -> list:
        return [getattr(f, attr) for f in self.fits]


@dataclass
class Characterization:
    """Result of :func:`characterize`."""

    duration_s: float
    rate_hz: float
    n_samples: int
    gravity_axis: str
    accel: SensorStats
    gyro: SensorStats
    temperature: TemperatureFit | None
    warnings: list
    notes: list
    temperature_compensation: dict | None = None  # {"accel": (3,), "gyro": (3,)} removed before the Allan analysis

    def _rrw(self, s: SensorStats):
        k = s.arr("rrw")
        return None if any(v is None for v in k) else [float(v) for v in k]

    def to_json_dict(self) -> dict:
        """The ``--json`` output, keys exactly as documented (SI)."""
        a, w = self.accel, self.gyro
        return {
            "duration_s": float(self.duration_s),
            "rate_hz": float(self.rate_hz),
            "accel_bias_mps2": a.bias.tolist(),
            "gyro_bias_radps": w.bias.tolist(),
            "accel_noise_density_mps2_rthz": [float(v) for v in a.arr("white")],
            "gyro_noise_density_radps_rthz": [float(v) for v in w.arr("white")],
            "accel_bias_instability_mps2": [float(v) for v in a.arr("bias_instability")],
            "gyro_bias_instability_radps": [float(v) for v in w.arr("bias_instability")],
            "accel_rate_random_walk": self._rrw(a),
            "gyro_rate_random_walk": self._rrw(w),
            "temperature": None if self.temperature is None else self.temperature.to_json_dict(),
            "warnings": list(self.warnings),
        }

    def datasheet(self) -> dict:
        """The same numbers in datasheet units (per axis lists)."""
        a, w = self.accel, self.gyro
        d = {
            "accel_bias_mg": (a.bias / G0 * 1e3).tolist(),
            "accel_bias_se_mg": (a.bias_se / G0 * 1e3).tolist(),
            "gyro_bias_dph": (w.bias * DEG * 3600).tolist(),
            "gyro_bias_se_dph": (w.bias_se * DEG * 3600).tolist(),
            "accel_noise_density_ug_rthz": [v / G0 * 1e6 for v in a.arr("white")],
            "accel_vrw_mps_rth": [v * 60 for v in a.arr("white")],
            "gyro_noise_density_dps_rthz": [v * DEG for v in w.arr("white")],
            "gyro_arw_deg_rth": [v * DEG * 60 for v in w.arr("white")],
            "accel_bias_instability_ug": [v / G0 * 1e6 for v in a.arr("bias_instability")],
            "gyro_bias_instability_dph": [v * DEG * 3600 for v in w.arr("bias_instability")],
            "accel_rrw_mps2_rth": None if self._rrw(a) is None else [v * 60 for v in self._rrw(a)],
            "gyro_rrw_dph_rth": None if self._rrw(w) is None else [v * DEG * 3600 * 60 for v in self._rrw(w)],
        }
        return d

    def to_detail_dict(self) -> dict:
        """Everything: JSON output plus standard errors, std, Allan curves, fits, datasheet units."""
        out = self.to_json_dict()
        for name, s in (("accel", self.accel), ("gyro", self.gyro)):
            out[f"{name}_detail"] = {
                "mean": s.mean.tolist(),
                "bias_se": s.bias_se.tolist(),
                "std": s.std.tolist(),
                "fits": [f.to_dict() for f in s.fits],
                "allan": [al.to_dict() for al in s.allan],
            }
        out["datasheet_units"] = self.datasheet()
        out["gravity_axis"] = self.gravity_axis
        out["notes"] = list(self.notes)
        return out

    def to_profile(self, base: SensorProfile | None = None, name: str | None = None) -> SensorProfile:
        """A :class:`SensorProfile` with the measured fields (source 'measured') on top of ``base``
        (default: the 'smartphone' preset; other fields keep its values and sources, or 'default').

        Per field the largest axis is taken, so the filter's noise model is not optimistic. The
        Gauss-Markov sigma and correlation time come from the fit of the whole Allan curve. Turn-on
        bias sigmas are not measurable from one run and are left alone.
        """
        if base is None:
            base = _default_base()
        src = {f.name: "default" for f in dataclasses.fields(SensorProfile) if f.name not in ("name", "sources", "notes")}
        src.update(dict(base.sources))
        upd: dict = {}

        def put(key, val, how="measured"):
            upd[key] = float(val)
            src[key] = how

        a, w = self.accel, self.gyro
        put("accel_noise_density", max(a.arr("white")))
        put("gyro_noise_density", max(w.arr("white")))
        for s, pre in ((a, "accel"), (w, "gyro")):
            if not any("Gauss-Markov fit did not converge" in m for f in s.fits for m in f.messages):
                k = int(np.argmax(s.arr("gm_sigma")))
                put(f"{pre}_bias_instability", s.fits[k].gm_sigma, "measured (Gauss-Markov fit to Allan deviation)")
                put(f"{pre}_bias_tau", s.fits[k].gm_tau, "measured (Gauss-Markov fit to Allan deviation)")
            r = [f.rrw_model for f in s.fits if f.rrw_model is not None]
            if r:
                put(f"{pre}_rate_random_walk", max(r), "measured (fit to Allan deviation)")
        put("accel_rate_hz", self.rate_hz)
        put("gyro_rate_hz", self.rate_hz)
        if self.temperature is not None and np.isfinite(self.temperature.accel_coeff).all():
            tf = self.temperature
            if tf.accel_significant.any():
                put("accel_bias_temp_coeff", np.max(np.abs(tf.accel_coeff)), "measured (regression on temperature)")
            if tf.gyro_significant.any():
                put("gyro_bias_temp_coeff", np.max(np.abs(tf.gyro_coeff)), "measured (regression on temperature)")
        notes = list(base.notes) + [f"characterised from a {self.duration_s:.0f} s static record at {self.rate_hz:.0f} Hz"]
        return dataclasses.replace(base, name=name or f"{base.name}-measured", sources=src, notes=notes, **upd)


def _default_base() -> SensorProfile:
    try:
        from .imu import preset  # noqa: PLC0415 - imu.py may not have presets yet

        return preset("smartphone")
    except (ImportError, KeyError, ValueError):
        return SensorProfile(name="smartphone")


def _nominal_gravity(mean_f: np.ndarray, g: float) -> tuple[np.ndarray, str]:
    """``+-g`` on the axis closest to the measured gravity direction (phone assumed lying level on
    that face), and that axis's name, e.g. '+z'."""
    k = int(np.argmax(np.abs(mean_f)))
    s = 1.0 if mean_f[k] >= 0 else -1.0
    nom = np.zeros(3)
    nom[k] = s * g
    return nom, ("+" if s > 0 else "-") + AXES[k]


def characterize(imu: ImuData, g: float = GRAVITY, taus: np.ndarray | None = None, check: bool = True) -> Characterization:
    """Static characterisation of ``imu`` (the phone lying still). See the module docstring.

    With ``check``, handling at the ends is trimmed (:func:`trim_handling`) and the rest must be
    still (:func:`check_static`). Raises :class:`RecordingError` if the phone moved or the record
    is too short for any Allan analysis (< 8 s or fewer than 4 octaves of tau).
    """
    src = imu.source
    warnings: list[str] = []
    notes: list[str] = []
    if check:
        imu, msg = trim_handling(imu)
        warnings += msg
    rate = imu.rate_hz
    N = len(imu)
    dts = np.diff(imu.t)
    if np.std(dts) > 0.05 * np.median(dts):
        warnings.append(f"uneven sampling (interval std {100 * np.std(dts) / np.median(dts):.0f} % of median); Allan deviation assumes a uniform rate")
    if taus is None:
        taus = octave_taus(N, rate)
    if len(taus) < 4 or imu.duration < 8.0:
        raise RecordingError(src, f"record too short for characterisation ({imu.duration:.1f} s); lie the phone still for at least 10 minutes, ideally 1-2 hours")
    if check:
        warnings += check_static(imu, g)
    if imu.duration < 600:
        warnings.append(f"short record ({imu.duration:.0f} s): bias instability needs >= 10 min, rate random walk >= 1 h")
    temp = temperature_regression(imu)
    comp = {"accel": np.zeros(3), "gyro": np.zeros(3)}
    if temp is not None and np.isfinite(temp.accel_coeff).all():
        comp["accel"] = np.where(temp.accel_significant, temp.accel_coeff, 0.0)
        comp["gyro"] = np.where(temp.gyro_significant, temp.gyro_coeff, 0.0)
        if temp.accel_significant.any() or temp.gyro_significant.any():
            notes.append("the significant temperature terms were removed before the Allan analysis (noise terms are temperature-compensated)")
    sensors = {}
    for name, y in (("accel", imu.accel), ("gyro", imu.gyro)):
        mean = y.mean(axis=0)
        if comp[name].any():
            y = y - np.outer(imu.temperature - imu.temperature.mean(), comp[name])
        se = np.array([standard_error_of_mean(y[:, k], rate)[0] for k in range(3)])
        al = [allan_deviation(y[:, k], rate, taus) for k in range(3)]
        fits = [allan_fit(r.tau, r.adev, r.edf, name=f"{name} {AXES[k]}") for k, r in enumerate(al)]
        for f in fits:
            warn = [m for m in f.messages if any(key in m for key in ("too short", "no clean", "explained by"))]
            warnings += warn
            notes += [m for m in f.messages if m not in warn]
        sensors[name] = (mean, se, y.std(axis=0, ddof=1), al, fits)
    am, ase, astd, aal, afit = sensors["accel"]
    nom, gax = _nominal_gravity(am, g)
    notes.append(
        f"accelerometer bias = mean - {g:g} m/s^2 on {gax}, assuming the phone lies level on that face; "
        "a tilt of 1 mrad reads as ~0.01 m/s^2 on the other axes (use `phonenav calibrate` to separate them)"
    )
    accel = SensorStats(am, am - nom, ase, astd, aal, afit)
    wm, wse, wstd, wal, wfit = sensors["gyro"]
    gyro = SensorStats(wm, wm.copy(), wse, wstd, wal, wfit)
    if np.min(wse) < EARTH_RATE:
        notes.append("the gyro bias includes the earth-rate component (up to 7.3e-5 rad/s = 15 deg/h), which is above its standard error here")
    if temp is None:
        notes.append("no temperature channel: temperature dependence not analysed")
    else:
        warnings += temp.messages
    tc = {k: v.copy() for k, v in comp.items()} if any(v.any() for v in comp.values()) else None
    return Characterization(imu.duration, rate, N, gax, accel, gyro, temp, warnings, notes, tc)


# ----------------------------------------------------------------------------- calibration


@dataclass
class StaticSegment:
    """A rest found in a recording: sample range ``[i0, i1)``, mean accel/gyro (3,), and the
    standard error of the accel mean (3,)."""

    i0: int
    i1: int
    accel: np.ndarray
    gyro: np.ndarray
    accel_se: np.ndarray


def find_static_segments(imu: ImuData, window_s: float = 0.5, min_s: float = 2.0) -> list[StaticSegment]:
    """Static segments by a variance test: windows whose accel and gyro std are below 3x the 10th
    percentile over the record (+ floors 0.01 m/s^2, 0.003 rad/s), runs of >= ``min_s``; one window
    trimmed at each end. Self-contained (does not depend on :mod:`phonenav.rests`)."""
    i0, am, asd, wm, wsd = window_stats(imu, window_s)
    ok = (asd < 3 * np.percentile(asd, 10) + 0.01) & (wsd < 3 * np.percentile(wsd, 10) + 0.003)
    segs = []
    k = 0
    W = len(ok)
    need = max(1, int(math.ceil(min_s / window_s)))
    while k < W:
        if not ok[k]:
            k += 1
            continue
        j = k
        while j < W and ok[j]:
            j += 1
        if j - k >= need + 2:
            a0, a1 = i0[k + 1], i0[j - 1]
            a = imu.accel[a0:a1]
            se = np.array([standard_error_of_mean(a[:, k], imu.rate_hz)[0] for k in range(3)])
            segs.append(StaticSegment(int(a0), int(a1), a.mean(axis=0), imu.gyro[a0:a1].mean(axis=0), se))
        k = j
    return segs


def group_poses(segs: list[StaticSegment], max_angle_deg: float = 10.0) -> list[list[StaticSegment]]:
    """Group rests by gravity direction: rests within ``max_angle_deg`` are one pose."""
    poses: list[list[StaticSegment]] = []
    dirs: list[np.ndarray] = []
    for s in segs:
        u = s.accel / np.linalg.norm(s.accel)
        for p, d in zip(poses, dirs):
            if math.degrees(math.acos(np.clip(u @ d, -1, 1))) < max_angle_deg:
                p.append(s)
                break
        else:
            poses.append([s])
            dirs.append(u)
    return poses


@dataclass
class Calibration:
    """Correction ``f = T (f_meas - b_a)``, ``w = w_meas - b_g`` (SI).

    ``accel_T`` is upper triangular: diagonal = 1/(1 + scale error), off-diagonal = misalignment
    (rad, small-angle); ``*_sigma`` are 1-sigma of ``b_a`` (3,), of the T entries (3, 3), of
    ``b_g`` (3,). ``observable`` names what the poses could determine; ``notes`` what not.
    """

    accel_bias: np.ndarray
    accel_T: np.ndarray
    gyro_bias: np.ndarray
    accel_bias_sigma: np.ndarray
    accel_T_sigma: np.ndarray
    gyro_bias_sigma: np.ndarray
    g: float = GRAVITY
    n_poses: int = 0
    residual_rms: float = 0.0
    model: str = "full"
    notes: list = field(default_factory=list)

    def apply(self, imu: ImuData) -> ImuData:
        """Corrected copy of ``imu``."""
        f = (imu.accel - self.accel_bias) @ self.accel_T.T
        w = imu.gyro - self.gyro_bias
        meta = {k: v for k, v in imu.meta.items() if k not in ("streams", "true_errors")}
        meta["notes"] = list(meta.get("notes", [])) + [f"calibrated ({self.model} accelerometer model, {self.n_poses} poses)"]
        return ImuData(imu.t, f, w, imu.temperature, meta)

    def to_dict(self) -> dict:
        d = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            d[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        d["units"] = {"accel_bias": "m/s^2", "accel_T": "1", "gyro_bias": "rad/s", "g": "m/s^2", "residual_rms": "m/s^2"}
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Calibration":
        kw = {}
        for f in dataclasses.fields(cls):
            if f.name in d:
                v = d[f.name]
                kw[f.name] = np.asarray(v, float) if f.name in ("accel_bias", "accel_T", "gyro_bias", "accel_bias_sigma", "accel_T_sigma", "gyro_bias_sigma") else v
        return cls(**kw)

    def to_profile(self, base: SensorProfile | None = None) -> SensorProfile:
        """The calibrated profile: the errors left after :meth:`apply` are the estimation sigmas,
        so the bias/scale/misalignment sigmas become those (source 'measured (calibration)').
        Turn-on repeatability between power cycles is not seen by one session."""
        if base is None:
            base = _default_base()
        src = dict(base.sources)
        upd = {"accel_bias_sigma": float(np.max(self.accel_bias_sigma)), "accel_scale_sigma": float(np.max(np.diag(self.accel_T_sigma))), "gyro_bias_sigma": float(np.max(self.gyro_bias_sigma))}
        if self.model == "full":
            upd["accel_misalignment_sigma"] = float(np.max(self.accel_T_sigma[np.triu_indices(3, 1)]))
        for k in upd:
            src[k] = "measured (calibration)"
        notes = list(base.notes) + [f"multi-position calibration, {self.n_poses} poses, residual {self.residual_rms:.2g} m/s^2"] + list(self.notes)
        return dataclasses.replace(base, name=f"{base.name}-calibrated", sources=src, notes=notes, **upd)


_TRI = np.triu_indices(3, 1)


def _unpack(p: np.ndarray, full: bool) -> tuple[np.ndarray, np.ndarray]:
    T = np.diag(p[3:6])
    if full:
        T[_TRI] = p[6:9]
    return p[:3], T


def calibrate_multiposition(imu: ImuData, g: float = GRAVITY, min_rest_s: float = 2.0, model: str = "auto") -> Calibration:
    """Multi-position calibration from a recording with rests in >= 6 orientations.

    Least squares ``|T (f_k - b)| = g`` over the rest means ``f_k`` (weighted by their standard
    errors; a pose visited twice gives two rests), ``T`` upper triangular (rotation about gravity is unobservable and removed that way).
    ``model``: 'diag' (bias + scale, 6 unknowns, needs >= 6 poses covering +- each axis), 'full'
    (+ 3 misalignments, needs >= 9 poses including tilted ones), 'auto' (full when its Jacobian is
    well conditioned). Gyro: bias = mean over the rests; its scale and misalignment need rotation
    and are not observable here. Raises :class:`RecordingError` with fewer poses than needed.
    """
    src = imu.source
    segs = find_static_segments(imu, min_s=min_rest_s)
    poses = group_poses(segs)
    P = len(poses)
    if P < 6:
        raise RecordingError(src, f"found {P} distinct resting orientation(s) (rests of >= {min_rest_s:g} s), need at least 6: rest the phone on each of its 6 faces")
    # each rest is one observation |T (f_k - b)| = g; the pose count (rests grouped by gravity
    # direction) decides what is observable
    F = np.array([s.accel for s in segs])
    SE = np.array([s.accel_se for s in segs])
    u = F / np.linalg.norm(F, axis=1, keepdims=True)
    sig_r = np.maximum(np.sqrt(np.sum((u * SE) ** 2, axis=1)), 1e-6)

    def fit(full: bool):
        n = 9 if full else 6
        p0 = np.zeros(n)
        p0[3:6] = 1.0

        def res(p):
            b, T = _unpack(p, full)
            return (np.linalg.norm((F - b) @ T.T, axis=1) - g) / sig_r

        sol = optimize.least_squares(res, p0, method="lm" if len(F) >= n else "trf", x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        return sol

    notes = ["gyro scale factor and misalignment are not observable from rests (need known rotations, e.g. a turntable)"]
    sol_d = fit(False)
    J = sol_d.jac
    sv = np.linalg.svd(J, compute_uv=False)
    if sv[-1] < 1e-8 * sv[0] or not sol_d.success:
        _, _, Vt = np.linalg.svd(J)
        bad = np.abs(Vt[-1]).reshape(2, 3).max(axis=0)
        ax = ", ".join(AXES[k] for k in range(3) if bad[k] > 0.3)
        raise RecordingError(src, f"bias and scale of axis {ax} not observable from these {P} poses: point that axis both up and down")
    use_full = False
    if model in ("auto", "full") and P >= 10:
        sol_f = fit(True)
        svf = np.linalg.svd(sol_f.jac, compute_uv=False)
        use_full = sol_f.success and svf[-1] > 1e-3 * svf[0]
        if model == "full" and not use_full:
            raise RecordingError(src, f"misalignment not observable from these {P} poses: add tilted poses (e.g. on edges)")
    elif model == "full":
        raise RecordingError(src, f"the full model (bias, scale, misalignment) needs >= 10 poses, found {P}")
    sol = sol_f if use_full else sol_d
    if not use_full:
        notes.append(f"accelerometer misalignment not observable from these {P} poses (add >= 4 tilted poses, e.g. on edges); kept 0")
    dof = len(F) - len(sol.x)
    chi2 = float(sol.fun @ sol.fun)
    infl = max(1.0, chi2 / dof) if dof > 0 else 1.0
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * infl
    except np.linalg.LinAlgError:
        cov = np.full((len(sol.x), len(sol.x)), np.nan)
    sd = np.sqrt(np.abs(np.diag(cov)))
    b, T = _unpack(sol.x, use_full)
    _, Ts = _unpack(sd, use_full)
    resid = np.linalg.norm((F - b) @ T.T, axis=1) - g
    if dof <= 0:
        notes.append("as many poses as unknowns: no redundancy, the sigmas come from the rests' noise only")
    # gyro bias: weighted mean over all rests; SE from the spread of rest means and their count
    wts = np.array([s.i1 - s.i0 for s in segs], float)
    G = np.array([s.gyro for s in segs])
    gb = np.average(G, axis=0, weights=wts)
    gse = np.sqrt(np.average((G - gb) ** 2, axis=0, weights=wts) / max(len(segs) - 1, 1))
    notes.append("gyro bias includes the earth-rate component (up to 7.3e-5 rad/s)")
    return Calibration(b, T, gb, sd[:3], Ts, gse, g, P, float(np.sqrt(np.mean(resid**2))), "full" if use_full else "diag", notes)
