"""What real phones do to the two sensor streams, as options of the simulator (SI units).

:class:`StreamArtefacts` collects the stream-level artefacts :func:`phonenav.imu.simulate` applies
after the error model of :mod:`phonenav.imu.model` (the motion-level ones - hand-held rests,
impacts, slow moves - are options of :mod:`phonenav.motion`):

- ``gyro_delay`` (s): the gyro's time stamps are late relative to the accelerometer's (separate
  sensor pipelines): a gyro sample taken at ``tau`` is stamped ``tau + gyro_delay``.
- ``accel_rate_hz`` / ``gyro_rate_hz`` (Hz): per-stream output rates replacing the profile's.
- ``accel_lowpass_hz`` / ``gyro_lowpass_hz`` (Hz) and ``accel_lowpass_order`` /
  ``gyro_lowpass_order`` (1-8, default 2): the phone's own digital low-pass, a Butterworth of order
  n (n = 2: ``H(s) = wc^2 / (s^2 + sqrt(2) wc s + wc^2)``), ``wc = 2 pi f``, discretised at the
  stream's rate by the bilinear transform without pre-warping, so that its group delay at DC is
  the analog one. The analog poles are ``wc exp(i pi (2k + n - 1) / (2n))``, k = 1..n, on the
  unit circle; a pole ``-sigma + i omega`` (``sigma^2 + omega^2 = wc^2``) delays DC by
  ``sigma / wc^2``, and the sines of the pole angles sum to ``1 / sin(pi / (2n))``, so
  ``tau = 1 / (wc sin(pi / (2n)))`` (:func:`lowpass_group_delay`: ``1/wc``, ``sqrt(2)/wc``,
  ``2/wc``, ``2.61/wc`` for n = 1..4; 11.3 ms for 2nd order at 20 Hz). It acts on everything the
  sensor outputs (signal, bias, noise), started in its steady state.
- ``accel_frontend``: how the accelerometer turns the continuous specific force into samples:
  ``point`` (the value at the sample instant), ``mean`` (an integrating front end: the mean over
  the sample interval ``[t - dt/2, t + dt/2]`` centred on the stamp, dt the nominal interval,
  of the force clipped at the sensor's range) or ``impact-mean`` (point samples, except the
  interval mean where an interval touches an impact; the default). A sensor that stamps the end
  of its interval instead of its middle adds ``dt/2`` to the time offset.
- ``clump`` (samples) and ``clump_spacing`` (s): time stamps delivered in batches of ``clump``
  samples, as apps that log the arrival time do: every sample of a batch is stamped at the
  batch's arrival (the instant of its last sample) plus ``k * clump_spacing``, k = 0..clump-1;
  the values stay those of the true sample instants (:func:`clump_stamps`).
- ``dropout`` (samples) and ``dropout_count``: ``dropout_count`` windows of ``dropout`` samples
  of the faster stream each (``dropout / rate`` s) are lost from both streams, at instants
  drawn uniformly between 1 s after the start and 1 s before the end (:func:`dropout_windows`).

Everything defaults to off; ``StreamArtefacts()`` reproduces the plain error model exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

#: Margin kept free of drop-outs at both ends of a recording, s.
DROPOUT_MARGIN_S = 1.0
#: Highest Butterworth order of a simulated low-pass.
MAX_LOWPASS_ORDER = 8
#: Accelerometer front ends (module docstring).
FRONTENDS = ("impact-mean", "point", "mean")


@dataclass(frozen=True)
class StreamArtefacts:
    """Stream-level artefacts of a phone (see the module docstring for each one's physics).

    Attributes:
        gyro_delay: gyro time stamps late relative to the accelerometer's, s (negative: early).
        accel_rate_hz: accelerometer output rate, Hz (None: the profile's).
        gyro_rate_hz: gyro output rate, Hz (None: the profile's).
        accel_lowpass_hz: cut-off of the accelerometer's Butterworth low-pass, Hz (0: none).
        gyro_lowpass_hz: the same for the gyro, Hz (0: none).
        accel_lowpass_order: order of the accelerometer's low-pass, 1-8.
        gyro_lowpass_order: order of the gyro's low-pass, 1-8.
        accel_frontend: "point", "mean" or "impact-mean" (see the module docstring).
        clump: samples per batch of clumped time stamps (0 or 1: none).
        clump_spacing: stamp spacing inside a batch, s.
        dropout: samples lost per drop-out, counted at the faster stream's rate (0: none).
        dropout_count: number of drop-outs per recording.
    """

    gyro_delay: float = 0.0
    accel_rate_hz: float | None = None
    gyro_rate_hz: float | None = None
    accel_lowpass_hz: float = 0.0
    gyro_lowpass_hz: float = 0.0
    accel_lowpass_order: int = 2
    gyro_lowpass_order: int = 2
    accel_frontend: str = "impact-mean"
    clump: int = 0
    clump_spacing: float = 1e-4
    dropout: int = 0
    dropout_count: int = 3

    def __post_init__(self):
        for name in ("gyro_delay", "accel_lowpass_hz", "gyro_lowpass_hz", "clump_spacing"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        if abs(self.gyro_delay) > 1.0:
            raise ValueError(f"gyro_delay must be within +-1 s, got {self.gyro_delay!r} s")
        for name in ("accel_rate_hz", "gyro_rate_hz"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and 1.0 <= v <= 10000.0):
                raise ValueError(f"{name} must be in [1, 10000] Hz, got {v!r}")
        for name in ("accel_lowpass_hz", "gyro_lowpass_hz"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0 Hz, got {getattr(self, name)!r}")
        for name in ("accel_lowpass_order", "gyro_lowpass_order"):
            if int(getattr(self, name)) != getattr(self, name) or not 1 <= getattr(self, name) <= MAX_LOWPASS_ORDER:
                raise ValueError(f"{name} must be a whole number 1-{MAX_LOWPASS_ORDER}, got {getattr(self, name)!r}")
        if self.accel_frontend not in FRONTENDS:
            raise ValueError(f"accel_frontend must be one of {', '.join(FRONTENDS)}, got {self.accel_frontend!r}")
        if self.clump < 0 or self.dropout < 0 or self.dropout_count < 0:
            raise ValueError("clump, dropout and dropout_count must be >= 0")
        if not self.clump_spacing > 0:
            raise ValueError(f"clump_spacing must be > 0 s, got {self.clump_spacing!r}")

    @property
    def touches_stamps(self) -> bool:
        """True when the delivered time stamps are not the sample instants (clumps) or samples are lost."""
        return self.clump > 1 or (self.dropout > 0 and self.dropout_count > 0)


def butterworth(cutoff_hz: float, rate_hz: float, order: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Digital Butterworth low-pass ``(b, a)`` of ``order``: the analog prototype at ``cutoff_hz``
    bilinear-transformed at ``rate_hz`` without pre-warping (keeps the analog DC group delay).

    Args:
        cutoff_hz: analog cut-off frequency ``f`` (Hz), ``wc = 2 pi f``.
        rate_hz: sample rate of the stream, Hz.
        order: 1 to :data:`MAX_LOWPASS_ORDER`.
    """
    order = int(order)
    if order == 2:
        return butterworth2(cutoff_hz, rate_hz)
    if not 1 <= order <= MAX_LOWPASS_ORDER:
        raise ValueError(f"low-pass order {order} must be 1-{MAX_LOWPASS_ORDER}")
    wc = 2.0 * math.pi * float(cutoff_hz)
    b, a = signal.butter(order, wc, btype="low", analog=True)
    return signal.bilinear(b, a, fs=float(rate_hz))


def butterworth2(cutoff_hz: float, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Digital 2nd-order Butterworth low-pass ``(b, a)``: the analog prototype at ``cutoff_hz``
    bilinear-transformed at ``rate_hz`` without pre-warping (keeps the analog DC group delay).

    Args:
        cutoff_hz: analog cut-off frequency ``f`` (Hz), ``wc = 2 pi f``.
        rate_hz: sample rate of the stream, Hz.
    """
    wc = 2.0 * math.pi * float(cutoff_hz)
    return signal.bilinear([wc * wc], [1.0, math.sqrt(2.0) * wc, wc * wc], fs=float(rate_hz))


def lowpass_group_delay(cutoff_hz: float, order: int = 2) -> float:
    """Group delay at DC of :func:`butterworth` of ``order``, s: ``1 / (2 pi f sin(pi / (2 n)))``
    (``sqrt(2) / (2 pi f)`` for n = 2).

    Args:
        cutoff_hz: cut-off frequency ``f``, Hz.
        order: the filter's order n.
    """
    wc = 2.0 * math.pi * float(cutoff_hz)
    if int(order) == 2:
        return math.sqrt(2.0) / wc
    return 1.0 / (wc * math.sin(math.pi / (2.0 * int(order))))


def lowpass(x: np.ndarray, cutoff_hz: float, rate_hz: float, order: int = 2) -> np.ndarray:
    """Filter the (N, 3) stream ``x`` with :func:`butterworth`, started in the steady state of ``x[0]``.

    Args:
        x: (N, 3) samples at ``rate_hz``.
        cutoff_hz: cut-off, Hz (< rate_hz / 2).
        rate_hz: sample rate, Hz.
        order: the filter's order.
    """
    if not 0 < cutoff_hz < rate_hz / 2:
        raise ValueError(f"low-pass cut-off {cutoff_hz:g} Hz must be in (0, {rate_hz / 2:g}) Hz at {rate_hz:g} Hz")
    b, a = butterworth(cutoff_hz, rate_hz, order)
    zi = signal.lfilter_zi(b, a)
    x = np.asarray(x, float)
    return signal.lfilter(b, a, x, axis=0, zi=zi[:, None] * x[0][None, :])[0]


def clump_stamps(t: np.ndarray, clump: int, spacing: float) -> np.ndarray:
    """Time stamps of samples taken at ``t`` but delivered in batches of ``clump``.

    Sample ``i`` of batch ``b`` (samples ``b clump .. b clump + clump - 1``) is stamped
    ``t[last of batch b] + (i - b clump) spacing``. A last, shorter batch is treated alike.

    Args:
        t: (N,) true sample instants, s, increasing.
        clump: samples per batch (>= 2).
        spacing: stamp spacing inside a batch, s (must be below the sample interval).
    """
    t = np.asarray(t, float)
    n = t.size
    idx = np.arange(n)
    first = (idx // clump) * clump
    last = np.minimum(first + clump - 1, n - 1)
    stamps = t[last] + (idx - first) * spacing
    if n > 1 and (np.diff(stamps) <= 0).any():
        raise ValueError(f"clump spacing {spacing:g} s is too large for batches of {clump} at this rate: "
                         "stamps would not increase")
    return stamps


def dropout_windows(duration: float, count: int, length_s: float, rng: np.random.Generator) -> np.ndarray:
    """(count, 2) ``[start, end)`` windows, s, of lost samples, drawn uniformly in the recording.

    Args:
        duration: recording length, s (starts at 0).
        count: number of drop-outs.
        length_s: length of each, s.
        rng: random generator.
    """
    lo, hi = DROPOUT_MARGIN_S, float(duration) - DROPOUT_MARGIN_S - length_s
    if count <= 0 or length_s <= 0:
        return np.zeros((0, 2))
    if hi <= lo:
        raise ValueError(f"a {duration:.2f} s recording is too short for drop-outs of {length_s:.3f} s")
    starts = np.sort(rng.uniform(lo, hi, size=count))
    return np.column_stack([starts, starts + length_s])


def keep_outside(t: np.ndarray, windows: np.ndarray) -> np.ndarray:
    """(N,) bool: samples at ``t`` outside every ``[start, end)`` window.

    Args:
        t: (N,) sample times, s.
        windows: (K, 2) windows, s.
    """
    keep = np.ones(np.shape(t), bool)
    for a, b in np.asarray(windows, float).reshape(-1, 2):
        keep &= ~((t >= a) & (t < b))
    return keep
