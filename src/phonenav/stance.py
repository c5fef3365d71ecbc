"""Stance (zero-velocity) detection for a foot-mounted IMU, with a threshold taken from the walk itself.

A foot in stance is not still the way a phone on a table is: it rolls from heel to toe, the
shoe's sole flexes, the leg sways. Its accelerometer and gyro are nevertheless far quieter than in
swing, by one to three orders of magnitude in the energy of the signal. The detectors compared
here (Skog et al. 2010 compare the same family; pyshoe adds learned/adaptive thresholds) are
moving-window statistics over a centred window ``W`` of ``n`` samples:

- ``"shoe"`` (SHOE / GLRT, stance hypothesis detector)::

      T_k = (1/n) sum_{j in W} ( |f_j - g u_k|^2 / s_a^2 + |w_j|^2 / s_w^2 ),  u_k = fbar_k / |fbar_k|

  the likelihood ratio of "still" (specific force = gravity in a fixed direction, rate = 0)
  against "moving", for white noise of sigmas ``s_a`` (m/s^2) and ``s_w`` (rad/s).
- ``"amv"`` (acceleration moving variance): ``T_k = (1/n) sum |f_j - fbar_k|^2``, m^2/s^4.
- ``"are"`` (angular-rate energy): ``T_k = (1/n) sum |w_j|^2``, rad^2/s^2.
- ``"mag"`` (acceleration-magnitude): ``T_k = (1/n) sum (|f_j| - g)^2``, m^2/s^4.

The threshold is not a number tuned per file: the distribution of ``log10 T`` over a walk is
bimodal, a low mode (stance) and a high mode (swing), decades apart; the threshold is the
valley between them, found by Otsu's criterion (the split that maximises the between-class
variance of ``log10 T``) over the samples of the walk (long stand-stills, which form a third,
even lower mode, are left out so that they do not pull the split down), then moved
``threshold_shift`` = -0.5 decades towards the low mode (the valley itself lies in the roll of
heel strike and heel-off, where the foot is not still). Measured (``benchmarks/bench_track.py``,
same filter, level-floor aid on): x-io long walk final displacement 0.30 / 0.14 / 0.105 m for
shifts 0 / -0.5 / -1 (SHOE), 0.23 / 0.08 / 0.10 m (angular-rate energy), 3.0 / 4.6 / 0.33 m
(acceleration moving variance), 1.4 / 1.0 / 0.26 m (magnitude); on 20 simulated 10-stride walks
at 200 Hz (SHOE) every stance found at all three shifts, worst boundary error 12 / 20 / 27 ms
(-1 splits real stances in two on x-io: 55 stances for ~40 strides). SHOE at -0.5 is the
default: it needs both sensors quiet, so it is the least sensitive to the one that is not. Only the *ratio*
``s_a / s_w`` of the SHOE weights matters then (a common scale shifts ``log10 T`` uniformly):
it is fixed, 5.7 m/s^2 per rad/s (0.01 m/s^2 to 0.1 deg/s, as in the SHOE/pyshoe literature),
not measured per file.

False stances are rejected: candidate runs shorter than ``min_stance_s`` are dropped, dips
closer than ``merge_gap_s`` are merged (one stance whose statistic crossed the threshold for a
sample or two), and a candidate in the middle of a swing (its statistic never reaching the
quiet part of the low mode, ``T > 10**(mode_low + seed_decades)``) is dropped.

Heel strike: the impact transient raises ``T`` for a few tens of ms at the start of the stance;
the threshold then puts the stance start after it, which is what the filter wants (the impact
is not zero velocity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .data import ImuData
from .frames import GRAVITY

DETECTORS = ("shoe", "amv", "are", "mag")

#: SHOE weights (only their ratio matters with the adaptive threshold): m/s^2 and rad/s.
SHOE_SIGMA_ACCEL = 0.01
SHOE_SIGMA_GYRO = np.radians(0.1)


@dataclass(frozen=True)
class StanceConfig:
    """Parameters of :func:`detect_stances`. The defaults are the foot's; none is tuned per file.

    Attributes:
        detector: one of :data:`DETECTORS`.
        window_s: centred window of the statistic, s.
        threshold: fixed threshold on ``T`` (the detector's units), or None for the adaptive one.
        threshold_shift: decades the adaptive threshold is moved from the Otsu split towards
            the low mode (negative: stricter).
        seed_decades: a stance must reach ``log10 T <= mode_low + seed_decades`` somewhere.
        min_stance_s: shorter stances are dropped, s.
        merge_gap_s: stances separated by less than this are merged, s.
        still_s: runs of stance longer than this are stand-stills, left out of the threshold's
            histogram, s.
        g: gravity for the SHOE and magnitude statistics, m/s^2.
    """

    detector: str = "shoe"
    window_s: float = 0.03
    threshold: float | None = None
    threshold_shift: float = -0.5
    seed_decades: float = 1.0
    min_stance_s: float = 0.05
    merge_gap_s: float = 0.02
    still_s: float = 1.5
    g: float = GRAVITY

    def validate(self) -> None:
        """Raise ``ValueError`` naming a field out of range."""
        if self.detector not in DETECTORS:
            raise ValueError(f"StanceConfig.detector must be one of {DETECTORS}, got {self.detector!r}")
        for name in ("window_s", "min_stance_s", "still_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"StanceConfig.{name} must be > 0 s")
        if self.threshold is not None and not self.threshold > 0:
            raise ValueError("StanceConfig.threshold must be > 0 (or None: adaptive)")


@dataclass
class StanceStatistic:
    """The detector statistic and its threshold, for the report and the checks.

    Attributes:
        t: (N,) time, s.
        T: (N,) statistic (units of the detector; dimensionless for SHOE).
        threshold: the threshold used, same units.
        split: the Otsu split of ``log10 T`` (decades), NaN for a fixed threshold.
        mode_low, mode_high: centres of the two classes of ``log10 T`` (decades).
        mask: (N,) bool, stance samples after rejection.
        detector: name of the detector.
    """

    t: np.ndarray
    T: np.ndarray
    threshold: float
    split: float
    mode_low: float
    mode_high: float
    mask: np.ndarray
    detector: str

    @property
    def separation(self) -> float:
        """Distance between the two modes of ``log10 T``, decades (a walk: > 1.5)."""
        return float(self.mode_high - self.mode_low)


@dataclass(frozen=True)
class Stance:
    """One stance: samples ``imu.t[i_start:i_end]`` (``i_end`` exclusive).

    Attributes:
        t_start, t_end: time of the first and last stance sample, s.
        i_start, i_end: sample range.
        confidence: fraction of decades the stance's median ``log10 T`` lies below the threshold,
            relative to the mode separation, clipped to [0, 1].
    """

    t_start: float
    t_end: float
    i_start: int
    i_end: int
    confidence: float = 1.0

    @property
    def duration(self) -> float:
        """Length, s."""
        return self.t_end - self.t_start


def _window_sums(x: np.ndarray, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Sums over the centred ``w``-sample window at each sample, and the window's length."""
    n = x.shape[0]
    c = np.zeros((n + 1,) + x.shape[1:])
    np.cumsum(x, axis=0, out=c[1:])
    k = np.arange(n)
    lo = np.clip(k - w // 2, 0, n)
    hi = np.clip(k - w // 2 + w, 0, n)
    return c[hi] - c[lo], (hi - lo).astype(float)


def statistic(imu: ImuData, detector: str = "shoe", window_s: float = 0.03, g: float = GRAVITY,
              gyro_bias: np.ndarray | None = None) -> np.ndarray:
    """(N,) moving-window stance statistic ``T_k`` of ``detector`` (module docstring).

    Args:
        imu: the recording (SI units).
        detector: one of :data:`DETECTORS`.
        window_s: centred window length, s (at least 3 samples).
        g: gravity, m/s^2 (SHOE and magnitude statistics).
        gyro_bias: (3,) rad/s subtracted from the gyro first (None: zero).
    """
    if detector not in DETECTORS:
        raise ValueError(f"detector must be one of {DETECTORS}, got {detector!r}")
    w = max(3, int(round(window_s * imu.rate_hz)))
    f = imu.accel
    om = imu.gyro if gyro_bias is None else imu.gyro - np.asarray(gyro_bias, float)
    if detector == "are":
        s, m = _window_sums((om**2).sum(1), w)
        return s / m
    if detector == "mag":
        s, m = _window_sums((np.linalg.norm(f, axis=1) - g) ** 2, w)
        return s / m
    sf, m = _window_sums(f, w)
    s2, _ = _window_sums((f**2).sum(1), w)
    if detector == "amv":
        return np.maximum(s2 / m - (sf**2).sum(1) / m**2, 0.0)
    sw2, _ = _window_sums((om**2).sum(1), w)
    acc = np.maximum(s2 - 2.0 * g * np.linalg.norm(sf, axis=1) + m * g * g, 0.0)
    return (acc / SHOE_SIGMA_ACCEL**2 + sw2 / SHOE_SIGMA_GYRO**2) / m


def _runs(mask: np.ndarray) -> np.ndarray:
    """(K, 2) [start, end) of the runs of True in ``mask``."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.column_stack([np.flatnonzero(d == 1), np.flatnonzero(d == -1)])


def otsu_split(x: np.ndarray, bins: int = 256) -> tuple[float, float, float]:
    """Otsu's split of the values ``x``: the cut maximising the between-class variance (the middle
    of the empty bins between well-separated modes, where that maximum is flat).

    Args:
        x: (M,) values (here ``log10 T``).
        bins: histogram bins.

    Returns:
        ``(split, mean_low, mean_high)``.
    """
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size < 2 or np.ptp(x) == 0:
        v = float(x.mean()) if x.size else 0.0
        return v, v, v
    h, edges = np.histogram(x, bins=bins)
    c = 0.5 * (edges[1:] + edges[:-1])
    p = h / h.sum()
    w0 = np.cumsum(p)
    m0 = np.cumsum(p * c)
    mt = m0[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        between = (mt * w0 - m0) ** 2 / (w0 * (1.0 - w0))
    between[~np.isfinite(between)] = -1.0
    best = np.flatnonzero(between >= between.max() * (1.0 - 1e-9))  # a plateau over empty bins
    k0, k1 = int(best[0]), int(best[-1])
    split = float(0.5 * (edges[k0 + 1] + edges[k1 + 1]))
    lo, hi = x[x <= split], x[x > split]
    return split, float(lo.mean()) if lo.size else split, float(hi.mean()) if hi.size else split


def stance_statistic(imu: ImuData, config: StanceConfig | None = None,
                     gyro_bias: np.ndarray | None = None) -> StanceStatistic:
    """The statistic, its adaptive (or fixed) threshold and the stance mask after rejection.

    Args:
        imu: the recording (SI units).
        config: :class:`StanceConfig` (default: the foot's).
        gyro_bias: (3,) rad/s removed from the gyro before the statistic (None: zero).
    """
    cfg = config or StanceConfig()
    cfg.validate()
    T = statistic(imu, cfg.detector, cfg.window_s, cfg.g, gyro_bias)
    logT = np.log10(np.maximum(T, 1e-300))
    fs = imu.rate_hz
    # first split over everything, then again without the stand-stills (the third, lowest mode)
    split, lo, hi = otsu_split(logT)
    still = np.zeros(len(T), bool)
    for a, b in _runs(logT <= split):
        if (b - a) / fs >= cfg.still_s:
            still[a:b] = True
    walking = ~still
    if walking.sum() > 0.1 * len(T) and walking.sum() > 20:
        split, lo, hi = otsu_split(logT[walking])
    if cfg.threshold is None:
        thr_log = split + cfg.threshold_shift
    else:
        thr_log = float(np.log10(cfg.threshold))
        split = float("nan")
    mask = logT <= thr_log
    # merge dips shorter than merge_gap_s, then drop short runs and runs that never get quiet
    gap = int(round(cfg.merge_gap_s * fs))
    runs = _runs(mask)
    for (a0, b0), (a1, _) in zip(runs[:-1], runs[1:]):
        if a1 - b0 <= gap:
            mask[b0:a1] = True
    seed = lo + cfg.seed_decades if cfg.threshold is None else thr_log
    for a, b in _runs(mask):
        if (b - a) / fs < cfg.min_stance_s or logT[a:b].min() > seed:
            mask[a:b] = False
    return StanceStatistic(imu.t, T, float(10**thr_log), split, lo, hi, mask, cfg.detector)


def detect_stances(imu: ImuData, config: StanceConfig | None = None,
                   gyro_bias: np.ndarray | None = None) -> tuple[list[Stance], StanceStatistic]:
    """Stance intervals of a foot-mounted IMU, in time order, and the statistic behind them.

    Args:
        imu: the recording (SI units).
        config: :class:`StanceConfig` (default: the foot's, adaptive threshold).
        gyro_bias: (3,) rad/s removed from the gyro first (e.g. from the initial stand-still).
    """
    st = stance_statistic(imu, config, gyro_bias)
    logT = np.log10(np.maximum(st.T, 1e-300))
    thr = np.log10(st.threshold)
    sep = max(st.separation, 1e-9)
    out = []
    for a, b in _runs(st.mask):
        conf = float(np.clip((thr - np.median(logT[a:b])) / sep, 0.0, 1.0))
        out.append(Stance(float(imu.t[a]), float(imu.t[b - 1]), int(a), int(b), conf))
    return out, st


__all__ = ["DETECTORS", "StanceConfig", "StanceStatistic", "Stance", "statistic", "otsu_split",
           "stance_statistic", "detect_stances"]
