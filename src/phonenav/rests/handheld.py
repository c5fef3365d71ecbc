"""Rests of a phone held by hand: tremor (0.3-1 mm at 5-10 Hz) on top of stillness.

A hand holding a phone on a corner moves it by ~1 mm at 5-10 Hz: accelerations of
``A (2 pi f)^2`` ~ 0.3-4 m/s^2, hundreds of times the sensor noise, so the window test of
:mod:`.detector` sees motion everywhere. The hand's travel, though, is nil: below ~2 Hz the
phone is as still as on a table (a hand move between corners lives at 0.3-1 Hz). So the same
detector runs a second time on the gyro-compensated specific force and the gyro smoothed by a
Gaussian of ``s = tremor_smooth_s`` (response ``exp(-2 pi^2 s^2 f^2)``: for ``s`` = 0.12 s, 1 mm
at 5 Hz, 0.99 m/s^2, is left at 8e-4 m/s^2, below the noise in that band; no ringing, so a
move's end leaks only ~3 s into the rest) and decimated to ``TREMOR_STEP_S``; its noise is the
sensor's density over the smoothed band (:func:`effective_rate`). A rest found there that the
full-rate detector missed, and whose high-passed accelerometer variance exceeds the noise's
``TREMOR_VARIANCE_RATIO`` times, is a hand-held rest.

In each rest the tremor velocity is measured: the high-passed ``F - F_lp`` integrated over the
ZUPT interval, detrended; its rms per axis is the ZUPT velocity sigma for that rest (m/s; none for
a rest without tremor: the filter's own default applies). Integrated once more, the rms tremor
displacement (m) says how well the phone held its corner: a position-hold constraint of that
sigma is what a filter needs to measure a hand-held box to ~mm (a white-noise ZUPT of the tremor's
velocity sigma leaves the move's start velocity uncertain by it: ~10 mm sides, measured).

That tremor velocity, turned into the body frame of each sample, is what the phone's velocity
*is* during the rest (:meth:`Tremor.velocity_reference`): a ZUPT that measures ``v = R_nb u``
instead of ``v = 0`` keeps the information a still rest gives on tilt and accelerometer bias. What
it misses is the hand's slow wander (``RestConfig.hand_drift_m``) and the tremor's own net
displacement over the interval (``hold_sigma``), both one value per rest: the rest's mean velocity
is known to ``sqrt(2 (hold^2 + drift^2)) / D`` over an interval of ``D`` s.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import ndimage

from ..data import ImuData
from .config import Rest, RestConfig
from .detector import _rotate_to_first, gyro_compensated_accel, rest_statistic, rests_of
from .noise import NoiseLevels, noise_from_data, noise_from_profile, scaled

#: High-passed accelerometer variance above this many times the sensor's noise: the phone trembles.
TREMOR_VARIANCE_RATIO = 4.0

#: A data noise estimate over this many times its low-passed band's is tremor, not sensor noise.
TREMOR_BAND_RATIO = 3.0

#: Inner edges of a rest found on smoothed data are pulled in by this much (s): the smoothing
#: smears a move's start over ~3 kernel sigmas, the decimation adds half a step.
TREMOR_EDGE_S = 0.0

#: The smoothed stream is decimated to this step (s).
TREMOR_STEP_S = 0.25


def _lowpass(x: np.ndarray, fs: float, smooth_s: float) -> np.ndarray:
    """Gaussian smoothing along time; the ends padded with the mean of their last 4 sigmas (a
    reflected tremor would not average out there)."""
    L = max(1, int(np.ceil(4.0 * smooth_s * fs)))
    L = min(L, len(x))
    xp = np.pad(x, ((L, L), (0, 0)), mode="mean", stat_length=L)
    return ndimage.gaussian_filter1d(xp, smooth_s * fs, axis=0, mode="nearest", truncate=4.0)[L:-L]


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
    return replace(config, window_s=2 * step, ref_window_s=2 * step, ref_span_s=max(config.ref_span_s, 8 * step),
                   min_rest_s=max(config.min_rest_s, 2.5 * step), refine_s=0.0, quiet_window_s=4 * step,
                   ref_samples=max(2, int(round(2.0 * rate_hz))), tremor_smooth_s=0.0)


class Tremor:
    """The low-passed view of one recording and the tremor measured in its rests.

    Args:
        imu: the recording.
        gyro_bias: (3,) gyro bias, rad/s, removed before the specific force is compensated.
        smooth_s: sigma of the Gaussian smoothing, s.
    """

    def __init__(self, imu: ImuData, gyro_bias: np.ndarray, smooth_s: float):
        self.imu = imu
        self.fs = imu.rate_hz
        self.smooth_s = float(smooth_s)
        self.gyro_bias = np.zeros(3) if gyro_bias is None else np.asarray(gyro_bias, float)
        self._C = None
        self.F = gyro_compensated_accel(imu, gyro_bias)
        self.F_lp = _lowpass(self.F, self.fs, self.smooth_s)
        self.w_lp = _lowpass(imu.gyro, self.fs, self.smooth_s)
        self.step = max(1, int(round(self.fs * TREMOR_STEP_S)))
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
        hit = np.searchsorted(low.t, np.asarray(impacts, float))
        st = rest_statistic(low, cfg, noise=scaled(noise, config.noise_scale), compensated=F2, impacts=hit)
        t = self.imu.t
        out = []
        for r in rests_of(low, st, cfg):
            a = 0 if r.i_start == 0 else int(np.searchsorted(t, r.t_start + TREMOR_EDGE_S))
            b = n if r.i_end == len(idx) else int(np.searchsorted(t, r.t_end - TREMOR_EDGE_S, side="right"))
            if b - a >= 2:
                out.append(Rest(float(t[a]), float(t[b - 1]), a, b, r.confidence))
        return out

    def variance_ratio(self, rest, sigma_accel: float) -> float:
        """High-passed accelerometer variance over ``rest`` / the white noise's share above ``f_c``.

        Args:
            rest: a rest on the full-rate samples.
            sigma_accel: the accelerometer's white-noise per-sample sigma, m/s^2.
        """
        hp = self.F[rest.i_start:rest.i_end] - self.F_lp[rest.i_start:rest.i_end]
        if len(hp) < 2:
            return 0.0
        share = max(1.0 - 1.0 / (2.0 * np.sqrt(np.pi) * self.smooth_s * self.fs), 0.05)
        return float(hp.var(axis=0).mean() / (sigma_accel**2 * share))

    def _detrended(self, rest):
        """Tremor velocity ``v`` (detrended integral of ``F - F_lp``) and displacement over ``rest``."""
        a, b = rest.i_start, rest.i_end
        t = self.imu.t[a:b]
        dt = np.diff(t)
        X = np.column_stack([np.ones_like(t), t - t.mean()])
        hp = self.F[a:b] - self.F_lp[a:b]
        v = np.zeros_like(hp)  # trapezoidal: v_j is the velocity at t_j (a rectangle sum lags dt/2)
        v[1:] = np.cumsum(0.5 * (hp[1:] + hp[:-1]) * dt[:, None], axis=0)
        v -= X @ np.linalg.lstsq(X, v, rcond=None)[0]
        x = np.zeros_like(v)
        x[1:] = np.cumsum(0.5 * (v[1:] + v[:-1]) * dt[:, None], axis=0)
        x -= X @ np.linalg.lstsq(X, x, rcond=None)[0]
        return v, x

    def velocity_sigma(self, rest, sigma_accel: float) -> float:
        """Tremor velocity rms per axis over ``rest``, m/s (0 without tremor).

        ``v_j = sum_{0<i<=j} (h_{i-1} + h_i) dt_i / 2`` with ``h = F - F_lp``, detrended (mean and slope removed per axis);
        ``sqrt(mean |v_j|^2 / 3)``.

        Args:
            rest: a rest (its ZUPT interval) on the full-rate samples.
            sigma_accel: the accelerometer's white-noise per-sample sigma, m/s^2.
        """
        if rest.i_end - rest.i_start < 8 or self.variance_ratio(rest, sigma_accel) <= TREMOR_VARIANCE_RATIO:
            return 0.0
        v, _ = self._detrended(rest)
        return float(np.sqrt((v**2).sum(axis=1).mean() / 3.0))

    def velocity_reference(self, rest, sigma_accel: float, hand_drift_m: float):
        """``(u, s)``: the tremor velocity ``u`` (m, 3) on ``rest``'s samples in the body frame of
        each sample (m/s) and the 1-sigma ``s`` (m/s) of the rest's mean true velocity about it;
        None without tremor.

        ``u_k = C_k^T v_k`` with ``v`` the detrended tremor velocity in the first sample's frame
        (:meth:`velocity_sigma`) and ``C_k`` the gyro-integrated attitude that frame uses;
        ``s = sqrt(2 (hold^2 + drift^2)) / D``: the phone's net displacement over the interval of
        ``D`` s is the tremor's (``hold``, :meth:`displacement_sigma`) plus the hand's slow wander.

        Args:
            rest: a rest (its ZUPT interval) on the full-rate samples.
            sigma_accel: the accelerometer's white-noise per-sample sigma, m/s^2.
            hand_drift_m: the hand's slow wander over a rest, 1-sigma per axis, m.
        """
        if rest.i_end - rest.i_start < 8 or self.variance_ratio(rest, sigma_accel) <= TREMOR_VARIANCE_RATIO:
            return None
        v, x = self._detrended(rest)
        a, b = rest.i_start, rest.i_end
        if self._C is None:
            eye = np.broadcast_to(np.eye(3)[:, None, :], (3, len(self.imu), 3))
            b_ = self.gyro_bias
            cols = [_rotate_to_first(np.ascontiguousarray(eye[j]), self.imu.gyro - b_, np.diff(self.imu.t))
                    for j in range(3)]
            self._C = np.stack(cols, axis=2)  # (N, 3, 3): column j = C_k e_j
        u = np.einsum("kji,kj->ki", self._C[a:b], v)
        hold = float(np.sqrt((x**2).sum(axis=1).mean() / 3.0))
        duration = float(self.imu.t[b - 1] - self.imu.t[a])
        s = float(np.sqrt(2.0 * (hold**2 + float(hand_drift_m) ** 2)) / max(duration, 1e-9))
        return u, s

    def displacement_sigma(self, rest, sigma_accel: float) -> float:
        """Tremor displacement rms per axis over ``rest``, m (0 without tremor): the phone's position
        in a hand-held rest is its corner to within this (the integral of the detrended velocity,
        detrended again).

        Args:
            rest: a rest (its ZUPT interval) on the full-rate samples.
            sigma_accel: the accelerometer's white-noise per-sample sigma, m/s^2.
        """
        if rest.i_end - rest.i_start < 8 or self.variance_ratio(rest, sigma_accel) <= TREMOR_VARIANCE_RATIO:
            return 0.0
        _, x = self._detrended(rest)
        return float(np.sqrt((x**2).sum(axis=1).mean() / 3.0))
