"""Rests of a phone held by hand: tremor (0.3-1 mm at 5-10 Hz) on top of stillness.

A hand holding a phone on a corner moves it by ~1 mm at 5-10 Hz: accelerations of
``A (2 pi f)^2`` ~ 0.3-4 m/s^2, hundreds of times the sensor noise, so the window test of
:mod:`.detector` sees motion everywhere. The hand's travel, though, is nil: below ~2 Hz the
phone is as still as on a table (a hand move between corners lives at 0.3-1 Hz). So the same
detector runs a second time on the gyro-compensated specific force and the gyro smoothed by a
Gaussian of ``s = tremor_smooth_s`` (response ``exp(-2 pi^2 s^2 f^2)``: for ``s`` = 0.12 s, 1 mm
at 5 Hz, 0.99 m/s^2, is left at 8e-4 m/s^2, below the noise in that band; no ringing, so a
move's end leaks only ~3 s into the rest) and decimated to ``RestConfig.tremor_step_s``; its noise is the
sensor's density over the smoothed band (:func:`effective_rate`). A rest found there that the
full-rate detector missed, and whose high-passed accelerometer variance exceeds the noise's
``RestConfig.tremor_variance_ratio`` times, is a hand-held rest.

In each rest the tremor is measured from the rest's own samples only (a smoother that reached
into the moves next to it would put their acceleration into the tremor just where the move's
start velocity is decided): ``v = V - L[V]`` with ``V_j = int (F - Fbar) dt`` over the rest and
``L`` a Gaussian-weighted local-linear fit of kernel sigma ``tremor_smooth_s`` on its samples
(:func:`local_linear_lowpass`: unbiased for a straight line up to the rest's ends, where a plain
Gaussian would bend towards the inside). ``L`` removes the band below ``f_c`` (the hand's slow
wander, which the accelerometer cannot tell from its bias or tilt, and the sensor noise's random
walk); what is left is the tremor's velocity. Integrated once more and high-passed the same way
it is the tremor displacement ``x`` (m): where the phone was, at any instant, about its mean
position over the rest (the corner taken at one instant is moved back by it,
:meth:`Tremor.corner_offset`). Near an end the local fit sees one side only and lets part of the
tremor through, so all of it is computed over the whole rest and used on its ZUPT interval, which
keeps ``RestConfig.margin_s`` from each move (over 16 hand-held boxes the reference's error in a rest's
mean velocity fell from 0.21 to 0.03 mm/s rms, its slope's from 0.56 to 0.10 mm/s^2: a tilt of
6e-5 rad less).

The velocity ``u = dx/dt`` of that displacement, turned into the body frame of each sample, is
what the phone's velocity *is* during the rest (:meth:`Tremor.velocity_reference`): a ZUPT that
measures ``v = R_nb u`` instead of ``v = 0`` keeps the information a still rest gives on tilt and
accelerometer bias. What it misses is the hand's slow wander (``RestConfig.hand_drift_m``, per
axis at each end of the rest), one value per rest: the rest's mean velocity is known to
``sqrt(2) drift / D`` over an interval of ``D`` s. The rms of ``v`` is the rest's tremor velocity
(``RestResult.zupt_sigma``, m/s; none for a rest without tremor).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import ndimage

from ..data import ImuData
from .config import Rest, RestConfig
from .detector import _rotate_to_first, gyro_compensated_accel, rest_statistic, rests_of
from .noise import NoiseLevels, noise_from_data, noise_from_profile, scaled

def _lowpass(x: np.ndarray, fs: float, smooth_s: float) -> np.ndarray:
    """Gaussian smoothing along time; the ends padded with the mean of their last 4 sigmas (a
    reflected tremor would not average out there)."""
    L = max(1, int(np.ceil(4.0 * smooth_s * fs)))
    L = min(L, len(x))
    xp = np.pad(x, ((L, L), (0, 0)), mode="mean", stat_length=L)
    return ndimage.gaussian_filter1d(xp, smooth_s * fs, axis=0, mode="nearest", truncate=4.0)[L:-L]


def local_linear_lowpass(y: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian-weighted local-linear fit of ``y`` (n, k) on its own samples, evaluated at each:
    ``(a, b)``, the fit and its slope per sample.

    At sample ``i`` it minimises ``sum_j w_ij (y_j - a - b (j - i))^2`` with ``w_ij = exp(-(j -
    i)^2 / (2 sigma^2))`` over the samples of ``y`` only. A straight line is returned unchanged
    (no bias towards the inside at the ends); the response inside is the Gaussian's,
    ``exp(-2 pi^2 sigma^2 f^2)`` (``f`` in cycles per sample).

    Args:
        y: (n, k) samples on a uniform grid.
        sigma: kernel sigma, samples.
    """
    y = np.asarray(y, float)
    n = len(y)
    if n < 3 or sigma <= 0:
        return y.copy(), np.zeros_like(y)
    k = np.arange(n, dtype=float)[:, None] - 0.5 * (n - 1)

    def g(z):
        return ndimage.gaussian_filter1d(z, sigma, axis=0, mode="constant", cval=0.0, truncate=4.0)

    s0, s1, s2 = g(np.ones((n, 1))), g(k), g(k * k)
    m1 = s1 - k * s0  # moments about the evaluation point
    m2 = s2 - 2.0 * k * s1 + k * k * s0
    t0 = g(y)
    t1 = g(k * y) - k * t0
    det = s0 * m2 - m1 * m1
    return (m2 * t0 - m1 * t1) / det, (s0 * t1 - m1 * t0) / det


def effective_rate(smooth_s: float, rate_hz: float) -> float:
    """Rate ``fs_eff`` (Hz) at which white noise of density ``N`` has the per-sample variance
    ``N^2 fs_eff`` of the smoothed stream sampled at ``rate_hz``, correlation included.

    Gaussian smoothing by ``s`` s: equivalent noise bandwidth ``B = 1/(4 sqrt(pi) s)``, variance
    ``2 B N^2``; neighbours ``1/rate_hz`` apart correlate by ``rho = exp(-1/(4 s^2 rate^2))``, which
    the window tests see as ``1 + 2 rho`` times the variance.

    Args:
        smooth_s: Gaussian kernel sigma, s.
        rate_hz: rate of the decimated stream, Hz.
    """
    band = 1.0 / (4.0 * np.sqrt(np.pi) * smooth_s)
    rho = np.exp(-1.0 / (4.0 * smooth_s**2 * rate_hz**2))
    return float(2.0 * band * (1.0 + 2.0 * rho))


def tremor_config(config: RestConfig, rate_hz: float) -> RestConfig:
    """The detector's parameters for the decimated, low-passed stream (windows of whole samples).

    Args:
        config: the full-rate parameters (probabilities, velocity check, noise scale kept).
        rate_hz: rate of the decimated stream, Hz.
    """
    step = 1.0 / rate_hz
    return replace(config, window_s=2 * step, ref_window_s=2 * step, p_seed=config.tremor_p_seed, ref_span_s=max(config.ref_span_s, 8 * step),
                   min_rest_s=max(config.min_rest_s, 2.5 * step), refine_s=0.0, quiet_window_s=4 * step,
                   ref_samples=max(2, int(round(2.0 * rate_hz))), tremor_smooth_s=0.0, onset_reach_s=0.0)


class Tremor:
    """The low-passed view of one recording and the tremor measured in its rests.

    Args:
        imu: the recording.
        gyro_bias: (3,) gyro bias, rad/s, removed before the specific force is compensated.
        smooth_s: sigma of the Gaussian smoothing, s.
        config: the tremor thresholds and band (:class:`~.config.RestConfig`; defaults if None).
    """

    def __init__(self, imu: ImuData, gyro_bias: np.ndarray, smooth_s: float, config: RestConfig | None = None):
        self.imu = imu
        self.config = config or RestConfig()
        self.fs = imu.rate_hz
        self.smooth_s = float(smooth_s)
        self.gyro_bias = np.zeros(3) if gyro_bias is None else np.asarray(gyro_bias, float)
        self._C = None
        self.F = gyro_compensated_accel(imu, gyro_bias)
        self.F_lp = _lowpass(self.F, self.fs, self.smooth_s)
        self.w_lp = _lowpass(imu.gyro, self.fs, self.smooth_s)
        self.step = max(1, int(round(self.fs * self.config.tremor_step_s)))
        self.idx = np.arange(self.step // 2, len(imu), self.step)
        self.low = None
        if len(self.idx) >= 8:
            self.low = ImuData(imu.t[self.idx], self.F_lp[self.idx], self.w_lp[self.idx], None,
                               {"source": imu.source})

    def band_noise(self, config: RestConfig) -> NoiseLevels | None:
        """White-equivalent noise of the low-passed stream, as full-rate sigmas (``N sqrt(fs)``).

        A white sensor has the same density in every band; a trembling hand adds only above
        ``f_c``. None when the stream is too short.

        Args:
            config: full-rate detector parameters.
        """
        if self.low is None:
            return None
        cfg = tremor_config(config, self.low.rate_hz)
        low = noise_from_data(self.low, cfg)
        k = np.sqrt(self.fs / effective_rate(self.smooth_s, self.low.rate_hz))
        return replace(low, sigma_accel=low.sigma_accel * k, sigma_gyro=low.sigma_gyro * k)

    def rests(self, config: RestConfig, profile=None, impacts=()) -> list[Rest]:
        """Rests of the low-passed, decimated stream, on the full-rate samples.

        Args:
            config: full-rate detector parameters (see :func:`tremor_config`).
            profile: sensor profile for the noise levels, or None to estimate them from the stream.
            impacts: times (s) of impacts (the velocity check does not test across them).
        """
        n = len(self.imu)
        idx, low = self.idx, self.low
        if low is None:
            return []
        F2 = low.accel
        cfg = tremor_config(config, low.rate_hz)
        if profile is not None:
            noise = noise_from_profile(profile, effective_rate(self.smooth_s, low.rate_hz),
                                       np.median(low.gyro, axis=0))
        else:
            noise = noise_from_data(low, cfg)
        # the gyro's bias wanders between rests by more than the low band's noise (the window test
        # compares the rate with one bias for the whole recording), and a hand holding the phone
        # on a corner wanders too: hand_drift_m over hand_drift_s is an acceleration of
        # hand_drift_m (2 pi / hand_drift_s)^2 in the low band, part of the rest
        drift = config.hand_drift_m * (2.0 * np.pi / config.hand_drift_s) ** 2
        noise = replace(noise, sigma_gyro=float(np.hypot(noise.sigma_gyro, config.gyro_bias_wander)),
                        sigma_accel=float(np.hypot(noise.sigma_accel, drift)))
        hit = np.searchsorted(low.t, np.asarray(impacts, float))
        st = rest_statistic(low, cfg, noise=scaled(noise, config.noise_scale), compensated=F2, impacts=hit)
        t = self.imu.t
        out = []
        for r in rests_of(low, st, cfg):
            a = 0 if r.i_start == 0 else int(np.searchsorted(t, r.t_start + config.tremor_edge_s))
            b = n if r.i_end == len(idx) else int(np.searchsorted(t, r.t_end - config.tremor_edge_s, side="right"))
            if b - a >= 2:
                out.append(Rest(float(t[a]), float(t[b - 1]), a, b, r.confidence))
        return out

    def combine(self, found, blocked, config: RestConfig, profile, impacts, noise: NoiseLevels):
        """The rests of the recording: the full-rate detector's (``found``) and the low-passed
        stream's (:meth:`rests`) as one set, and where the hand trembled, boundaries at the onsets.

        A low-passed rest the full-rate detector missed altogether, and that trembles
        (:meth:`trembles`), is a hand-held rest. One that holds full-rate rests (a tremor near the
        window test's threshold splits a rest into pieces, or cuts its ends) is one rest spanning
        them all when, over that span, the hand trembles in most of it (:meth:`trembles_mostly`)
        and no impact falls between the pieces; else (a still phone tapped once: a jolt) the
        pieces stay. The boundaries of every rest built here are walked outward to the onsets of
        the moves next to them, whitened for the tremor (:mod:`.onset`).

        Args:
            found: the full-rate detector's rests (:class:`Rest`), in time order.
            blocked: ``(i_start, i_end)`` spans no new rest may touch (periods the velocity check
                dropped).
            config: full-rate detector parameters.
            profile: sensor profile for the noise levels, or None.
            impacts: :class:`~phonenav.rests.Impact` (or anything with ``t`` and ``i``).
            noise: the full-rate noise levels.

        Returns:
            ``(rests, built)``: all rests in time order, and per rest whether it was built here.
        """
        t = self.imu.t
        sa = noise.sigma_accel
        hits = np.sort(np.asarray([x.i for x in impacts], dtype=np.int64))
        low = self.rests(config, profile, [x.t for x in impacts])
        used: set = set()
        new = []
        for L in low:
            inside = [j for j, r in enumerate(found) if r.i_start < L.i_end and r.i_end > L.i_start]
            if not inside:
                if (not any(L.i_start < b and L.i_end > a for a, b in blocked)
                        and L.i_end - L.i_start >= 8 and self.variance_ratio(L, sa) > self.config.tremor_present_ratio
                        and self.band_contrast(L) > self.config.tremor_band_contrast):
                    new.append(L)
                continue
            a = min(L.i_start, found[inside[0]].i_start)
            b = max(L.i_end, found[inside[-1]].i_end)
            union = Rest(float(t[a]), float(t[b - 1]), a, b, L.confidence)
            gaps = [(found[j].i_end, found[j + 1].i_start) for j in inside[:-1]]
            struck = any(np.searchsorted(hits, g0) < np.searchsorted(hits, g1) for g0, g1 in gaps)
            if not struck and self.trembles_mostly(union, sa):
                new.append(union)
                used.update(inside)
        out = [(r, False) for j, r in enumerate(found) if j not in used] + [(r, True) for r in new]
        out.sort(key=lambda x: x[0].i_start)
        rests = [r for r, _ in out]
        built = [b for _, b in out]
        if any(built):
            rests = self._walked(rests, built, config, noise)
        return rests, built

    def _walked(self, rests, built, config: RestConfig, noise: NoiseLevels):
        """``rests`` with the boundaries of the ``built`` ones walked to the moves' onsets."""
        from .onset import refine_segments

        if config.onset_reach_s <= 0:
            return rests
        t = self.imu.t
        E = np.hstack([self.F / noise.sigma_accel, (self.imu.gyro - self.gyro_bias) / noise.sigma_gyro])
        seg = np.array([[r.i_start, r.i_end] for r in rests], dtype=np.int64)
        orders = [config.onset_ar_order if b else 0 for b in built]
        out = refine_segments(E, t, seg, self.fs, config, orders=orders, walks=built)
        res = []
        for r, (a, b), bt in zip(rests, out, built):
            if bt and b - a >= 2:
                r = Rest(float(t[a]), float(t[b - 1]), int(a), int(b), r.confidence)
            res.append(r)
        return res

    def trembles_mostly(self, rest, sigma_accel: float, window_s: float = 0.25) -> bool:
        """Whether the hand trembles in most of ``rest``: the median over its windows of
        ``window_s`` of the high-passed accelerometer variance over the white noise's share
        exceeds ``RestConfig.tremor_variance_ratio`` (one knock on a still phone does not).

        Args:
            rest: a rest on the full-rate samples.
            sigma_accel: the accelerometer's white-noise per-sample sigma, m/s^2.
            window_s: window length, s.
        """
        n = rest.i_end - rest.i_start
        w = max(4, int(round(window_s * self.fs)))
        if n < 2 * w:
            return self.trembles(rest, sigma_accel)
        seg = self.F[rest.i_start:rest.i_end]
        hp = seg - local_linear_lowpass(seg, self.smooth_s * self.fs)[0]
        m = n // w
        v = hp[:m * w].reshape(m, w, 3).var(axis=1).mean(axis=1)
        share = max(1.0 - 1.0 / (2.0 * np.sqrt(np.pi) * self.smooth_s * self.fs), 0.05)
        return bool(np.median(v) / (sigma_accel**2 * share) > self.config.tremor_variance_ratio)

    def band_contrast(self, rest) -> float:
        """Power per hertz of the high-passed specific force in the tremor band (``RestConfig.tremor_band_hz``)
        over that above it, up to 0.8 times the Nyquist frequency: ~1 for white noise, whatever
        its level; a hand's tremor lives in the band. ``inf`` when there is no band above (a
        rate under ~40 Hz) or the rest is too short to tell.

        Args:
            rest: a rest on the full-rate samples.
        """
        lo, hi = self.config.tremor_band_hz
        top = 0.8 * 0.5 * self.fs
        n = rest.i_end - rest.i_start
        if top <= hi * 1.25 or n < 32:
            return float("inf")
        seg = self.F[rest.i_start:rest.i_end]
        hp = seg - local_linear_lowpass(seg, self.smooth_s * self.fs)[0]
        P = (np.abs(np.fft.rfft(hp * np.hanning(n)[:, None], axis=0)) ** 2).sum(axis=1)
        f = np.fft.rfftfreq(n, 1.0 / self.fs)
        band, above = P[(f >= lo) & (f <= hi)], P[(f > hi) & (f <= top)]
        if band.size < 2 or above.size < 2:
            return float("inf")
        return float(band.mean() / max(above.mean(), 1e-300))

    def variance_ratio(self, rest, sigma_accel: float) -> float:
        """High-passed accelerometer variance over ``rest`` / the white noise's share above ``f_c``.

        Args:
            rest: a rest on the full-rate samples.
            sigma_accel: the accelerometer's white-noise per-sample sigma, m/s^2.
        """
        if rest.i_end - rest.i_start < 2:
            return 0.0
        seg = self.F[rest.i_start:rest.i_end]
        hp = seg - local_linear_lowpass(seg, self.smooth_s * self.fs)[0]
        share = max(1.0 - 1.0 / (2.0 * np.sqrt(np.pi) * self.smooth_s * self.fs), 0.05)
        return float(hp.var(axis=0).mean() / (sigma_accel**2 * share))

    def trembles(self, rest, sigma_accel: float) -> bool:
        """Whether ``rest`` shows a hand's tremor: at least 8 samples and a :meth:`variance_ratio`
        above ``RestConfig.tremor_variance_ratio``.

        Args:
            rest: a rest on the full-rate samples.
            sigma_accel: the accelerometer's white-noise per-sample sigma, m/s^2.
        """
        return rest.i_end - rest.i_start >= 8 and self.variance_ratio(rest, sigma_accel) > self.config.tremor_variance_ratio

    def motion(self, zupt, span=None):
        """The tremor on ``zupt``'s samples: ``(v, u, x)``, each (n, 3) in the first sample's
        frame: velocity ``v`` (m/s), the velocity ``u = dx/dt`` of the displacement ``x`` (m).

        Computed over ``span`` (the whole rest, which holds ``zupt``; default ``zupt``) and cut to
        ``zupt``: a local fit is blind in its outer kernel sigma, so the rest's margins outside
        the ZUPT interval (the moves' slow ends, left out of the ZUPTs) keep that blind part off
        the interval. ``V = int (F - Fbar) dt`` (trapezoidal: ``V_j`` is the velocity at ``t_j``),
        ``v = V - L[V]``, ``X = int v dt``, ``x = X - L[X]``, ``u = v - L'[X]`` (``L'`` the local
        fit's slope), so that ``int u dt = x`` between any two samples: a ZUPT measuring ``u``
        moves the phone as the tremor did, and no further.

        Args:
            zupt: the ZUPT interval (a rest on the full-rate samples).
            span: the rest holding it, or None.
        """
        a, b = (zupt.i_start, zupt.i_end) if span is None else (min(span.i_start, zupt.i_start),
                                                                 max(span.i_end, zupt.i_end))
        t = self.imu.t[a:b]
        dt = np.diff(t)
        step = float(np.median(dt)) if len(dt) else 1.0
        sig = self.smooth_s * self.fs
        f = self.F[a:b] - self.F[a:b].mean(axis=0)
        v = np.zeros_like(f)
        v[1:] = np.cumsum(0.5 * (f[1:] + f[:-1]) * dt[:, None], axis=0)
        v -= local_linear_lowpass(v, sig)[0]
        x = np.zeros_like(v)
        x[1:] = np.cumsum(0.5 * (v[1:] + v[:-1]) * dt[:, None], axis=0)
        lp, slope = local_linear_lowpass(x, sig)
        x -= lp
        u = v - slope / step
        cut = slice(zupt.i_start - a, zupt.i_end - a)
        return v[cut], u[cut], x[cut]

    def velocity_sigma(self, zupt, span=None) -> float:
        """Tremor velocity rms per axis over ``zupt``, m/s: ``sqrt(mean |v_j|^2 / 3)``, ``v`` of
        :meth:`motion` (for a still phone, the sensor noise's share above ``f_c``).

        Args:
            zupt: a rest's ZUPT interval on the full-rate samples.
            span: the rest holding ``zupt`` (see :meth:`motion`), or None.
        """
        v, _, _ = self.motion(zupt, span)
        return float(np.sqrt((v**2).sum(axis=1).mean() / 3.0))

    def velocity_reference(self, zupt, hand_drift_m: float, span=None):
        """``(u, s)``: the tremor velocity ``u`` (m, 3) on ``zupt``'s samples in the body frame of
        each sample (m/s) and the 1-sigma ``s`` (m/s) of the rest's mean true velocity about it.

        ``u_k = C_k^T u'_k`` with ``u'`` the velocity of the tremor displacement (:meth:`motion`)
        in the first sample's frame and ``C_k`` the gyro-integrated attitude that frame uses;
        ``s = sqrt(2) drift / D``: over the interval of ``D`` s the phone's net displacement is the
        tremor's (in ``u``) plus the hand's slow wander, ``drift`` per axis at each end.

        Args:
            zupt: a rest's ZUPT interval on the full-rate samples.
            hand_drift_m: the hand's slow wander over a rest, 1-sigma per axis, m (0 for a phone
                lying still).
            span: the rest holding ``zupt`` (see :meth:`motion`), or None.
        """
        _, u, _ = self.motion(zupt, span)
        a, b = zupt.i_start, zupt.i_end
        u = np.einsum("kji,kj->ki", self._attitudes()[a:b], u)
        duration = float(self.imu.t[b - 1] - self.imu.t[a])
        return u, float(np.sqrt(2.0) * float(hand_drift_m) / max(duration, 1e-9))

    def _attitudes(self) -> np.ndarray:
        """(N, 3, 3) ``C_k`` (body of sample k to the first sample's body frame), computed once."""
        if self._C is None:
            eye = np.broadcast_to(np.eye(3)[:, None, :], (3, len(self.imu), 3))
            b_ = self.gyro_bias
            cols = [_rotate_to_first(np.ascontiguousarray(eye[j]), self.imu.gyro - b_, np.diff(self.imu.t))
                    for j in range(3)]
            self._C = np.stack(cols, axis=2)  # (N, 3, 3): column j = C_k e_j
        return self._C

    def corner_offset(self, zupt, k: int, span=None):
        """(3,) the tremor's displacement ``C_k^T x_k`` at sample ``k`` of ``zupt`` (body frame of
        sample ``k``, m): where the phone was then about its mean position over the rest (the
        corner it held); None when ``k`` is outside ``zupt``.

        Args:
            zupt: a rest's ZUPT interval on the full-rate samples.
            k: a sample index inside ``zupt``.
            span: the rest holding ``zupt`` (see :meth:`motion`), or None.
        """
        if not zupt.i_start <= k < zupt.i_end:
            return None
        _, _, x = self.motion(zupt, span)
        return self._attitudes()[k].T @ x[k - zupt.i_start]

    def displacement_sigma(self, zupt, span=None) -> float:
        """Tremor displacement rms per axis over ``zupt``, m: the phone held its corner to within
        this (``x`` of :meth:`motion`).

        Args:
            zupt: a rest's ZUPT interval on the full-rate samples.
            span: the rest holding ``zupt`` (see :meth:`motion`), or None.
        """
        _, _, x = self.motion(zupt, span)
        return float(np.sqrt((x**2).sum(axis=1).mean() / 3.0))
