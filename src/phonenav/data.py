"""`ImuData`, the one currency between the parts, and the recording error type.

A simulated run and a real phone log both become an :class:`ImuData`: time stamps and the
body-frame specific force and angular rate on one common time base, in SI units. Conventions
are those of :mod:`phonenav.frames` (``f = a - g``: a phone lying still, screen up, reads
``+g`` on z). This module is the leaf of the package: it imports nothing of phonenav, and every
module may import it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np


SEVERITIES = ("info", "warning", "unreliable")
"""``info``: worth knowing; ``warning``: may degrade the result; ``unreliable``: the number is not
a measurement (JSON ``"reliable": false``)."""


@dataclass(frozen=True)
class Notice:
    """A warning with a stable ``code`` (e.g. ``"gap-bridged"``) that tests, JSON and the report key on.

    Attributes:
        code: stable kebab-case identifier; never reworded once released.
        message: one human sentence, with units.
        severity: one of :data:`SEVERITIES`.
    """

    code: str
    message: str
    severity: str = "warning"

    def __post_init__(self) -> None:
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity must be one of {SEVERITIES}, got {self.severity!r}")

    def __str__(self) -> str:
        return self.message

    def to_dict(self) -> dict:
        """``{"code", "severity", "message"}`` for JSON."""
        return {"code": self.code, "severity": self.severity, "message": self.message}


def unique_notices(notices: Iterable[Notice | str], code: str = "recording", severity: str = "warning") -> list[Notice]:
    """The notices in order, each message once (the first Notice or plain string that says it).

    Args:
        notices: iterable of :class:`Notice` or plain strings.
        code: the code a plain string is wrapped with.
        severity: the severity a plain string is wrapped with.
    """
    out: list[Notice] = []
    seen: set[str] = set()
    for n in notices:
        n = n if isinstance(n, Notice) else Notice(code, str(n), severity)
        if n.message not in seen:
            seen.add(n.message)
            out.append(n)
    return out


def notice_lines(notices: Iterable[Notice | str], heading: str = "notices:") -> list[str]:
    """Notices as every command prints them: ``heading``, then ``  - [code] message`` per notice
    (``[code, unreliable]`` for that severity, ``[code, info]`` for a note). Nothing when there are none.

    Args:
        notices: :class:`Notice` objects (plain strings are printed with the code ``note``).
        heading: the line above them.
    """
    listed = [n if isinstance(n, Notice) else Notice("note", str(n), "info") for n in notices]
    if not listed:
        return []
    tag = {"warning": "", "unreliable": ", unreliable", "info": ", info"}
    return [heading] + [f"  - [{n.code}{tag.get(n.severity, ', ' + n.severity)}] {n.message}" for n in listed]


def fmt_time(x: float, decimals: int = 6) -> str:
    """A time (or duration) in s for a message: fixed ``decimals``, or 7 significant digits when
    that would be long (a corrupt 1e308 cell prints as 1e+308, not as 309 digits).

    Args:
        x: the time, s.
        decimals: digits after the point for ordinary values.
    """
    x = float(x)
    return f"{x:.{decimals}f}" if abs(x) < 1e9 else f"{x:.7g}"


QUOTE_CHARS = 60
"""Most characters of a file's cell, an answer or an option quoted in a message."""


def shorten(text: object, limit: int = QUOTE_CHARS) -> str:
    """``repr(text)`` for a message, cut to about ``limit`` characters with the full length said.

    Args:
        text: what is quoted (a string, or anything with a ``str``).
        limit: most characters kept of it.
    """
    s = str(text)
    if len(s) <= limit:
        return repr(s)
    return repr(s[:limit]) + f"... ({len(s)} characters)"


class RecordingError(ValueError):
    """Bad input data. ``str(err)`` is a one-line message that names the source and the problem."""

    def __init__(self, source: str | None, problem: str):
        self.source = source or "<data>"
        self.problem = problem
        super().__init__(f"{self.source}: {problem}")


@dataclass
class ImuData:
    """IMU samples on one time base.

    Attributes:
        t: (N,) time, s, float64, strictly increasing.
        accel: (N, 3) specific force in the body frame, m/s^2 (``f = a - g``).
        gyro: (N, 3) angular rate of the body frame w.r.t. n, in the body frame, rad/s.
        temperature: (N,) sensor temperature in deg C, or None.
        meta: free-form metadata: ``source`` (file or 'simulation'), ``device``, ``format``,
            ``rate_hz``, ``rates_hz``, ``units`` (as found in the input), ``units_source`` and
            ``notes`` (a list of strings: what the reader found, worth knowing but no warning).
        notices: what the reader did or doubts, as :class:`Notice` objects with stable codes
            (e.g. ``gap-bridged``, ``samples-missing``, ``timestamps-clumped``, ``duplicate-rows``,
            ``units-guessed``): the one place warnings about the data live; every result
            (measure, track, characterize) carries them on with their codes.
        bridged: ``(t0, t1)`` intervals, s, where a short drop-out was bridged by interpolation:
            the samples inside are not measurements (the filter may add process noise there).
    """

    t: np.ndarray
    accel: np.ndarray
    gyro: np.ndarray
    temperature: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    notices: list = field(default_factory=list)
    bridged: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self.t = np.ascontiguousarray(self.t, dtype=float)
        self.accel = np.ascontiguousarray(self.accel, dtype=float)
        self.gyro = np.ascontiguousarray(self.gyro, dtype=float)
        if self.temperature is not None:
            self.temperature = np.ascontiguousarray(self.temperature, dtype=float)
        self.meta = dict(self.meta)
        self.meta.setdefault("notes", [])
        self.notices = list(self.notices)
        self.bridged = [(float(a), float(b)) for a, b in self.bridged]
        self.validate()

    @property
    def source(self) -> str:
        """The file the data came from, or 'simulation'."""
        return str(self.meta.get("source", "<data>"))

    def notice(self, code: str, message: str, severity: str = "warning") -> Notice:
        """Record a :class:`Notice` in :attr:`notices`.

        Args:
            code: stable kebab-case code.
            message: one sentence with units.
            severity: one of :data:`SEVERITIES`.
        """
        n = Notice(code, message, severity)
        self.notices.append(n)
        return n

    def has_notice(self, code: str) -> bool:
        """Whether a notice with ``code`` was recorded.

        Args:
            code: the notice code.
        """
        return any(n.code == code for n in self.notices)

    def validate(self) -> None:
        """Raise :class:`RecordingError` on wrong shapes, non-finite values or bad time stamps."""
        src = self.source
        if self.t.ndim != 1:
            raise RecordingError(src, f"time must be a 1-D array, got shape {self.t.shape}")
        n = self.t.shape[0]
        if n < 2:
            raise RecordingError(src, f"need at least 2 samples, got {n}")
        for name, arr in (("accelerometer", self.accel), ("gyroscope", self.gyro)):
            if arr.shape != (n, 3):
                raise RecordingError(src, f"{name} must have shape ({n}, 3), got {arr.shape}")
        if self.temperature is not None and self.temperature.shape != (n,):
            raise RecordingError(src, f"temperature must have shape ({n},), got {self.temperature.shape}")
        for name, arr in (("time", self.t), ("accelerometer", self.accel), ("gyroscope", self.gyro)):
            bad = ~np.isfinite(arr)
            if bad.any():
                row = int(np.argwhere(bad)[0][0])
                raise RecordingError(src, f"{name} has {int(bad.sum())} non-finite value(s), first at sample {row}")
        if self.temperature is not None and not np.isfinite(self.temperature).all():
            raise RecordingError(src, "temperature has non-finite values")
        dt = np.diff(self.t)
        if (dt < 0).any():
            k = int(np.argmax(dt < 0))
            raise RecordingError(src, f"time goes backwards at sample {k + 1} (t = {fmt_time(self.t[k])} s -> "
                                      f"{fmt_time(self.t[k + 1])} s)")
        if (dt == 0).any():
            k = int(np.argmax(dt == 0))
            raise RecordingError(src, f"duplicate time stamp at sample {k + 1} (t = {fmt_time(self.t[k])} s)")

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def duration(self) -> float:
        """Time span, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def rate_hz(self) -> float:
        """Median sample rate, Hz."""
        return float(1.0 / np.median(np.diff(self.t)))

    def slice(self, i0: int, i1: int) -> "ImuData":
        """Samples ``i0:i1`` as a new ImuData (metadata and notices copied, bridged spans clipped).

        Args:
            i0: first sample.
            i1: one past the last sample.
        """
        temp = None if self.temperature is None else self.temperature[i0:i1]
        t = self.t[i0:i1]
        bridged = [(a, b) for a, b in self.bridged if t.size and b > t[0] and a < t[-1]]
        return ImuData(t, self.accel[i0:i1], self.gyro[i0:i1], temp, dict(self.meta), list(self.notices), bridged)


def align_streams(
    t_accel: np.ndarray,
    accel: np.ndarray,
    t_gyro: np.ndarray,
    gyro: np.ndarray,
    rate_hz: float | None = None,
    temperature: tuple[np.ndarray, np.ndarray] | None = None,
    meta: dict | None = None,
) -> ImuData:
    """Resample separately clocked accelerometer and gyro streams onto one uniform time base.

    The common base spans the overlap of the two streams at ``rate_hz`` (default: the faster
    stream's median rate), and each channel is linearly interpolated onto it. Each input stream
    must be strictly increasing.

    Args:
        t_accel: (Na,) accelerometer time stamps, s.
        accel: (Na, 3) specific force, m/s^2.
        t_gyro: (Ng,) gyro time stamps, s.
        gyro: (Ng, 3) angular rate, rad/s.
        rate_hz: rate of the common time base, Hz (default: the faster stream's median rate).
        temperature: optional ``(t, values)`` pair, s and degC.
        meta: metadata for the result (``rate_hz`` is set).
    """
    meta = dict(meta or {})
    src = str(meta.get("source", "<data>"))
    t_accel = np.asarray(t_accel, float)
    t_gyro = np.asarray(t_gyro, float)
    for name, tt in (("accelerometer", t_accel), ("gyroscope", t_gyro)):
        if tt.size < 2:
            raise RecordingError(src, f"{name} stream has fewer than 2 samples")
        if (np.diff(tt) <= 0).any():
            raise RecordingError(src, f"{name} time stamps are not strictly increasing")
    t0 = max(t_accel[0], t_gyro[0])
    t1 = min(t_accel[-1], t_gyro[-1])
    if t1 <= t0:
        raise RecordingError(src, "accelerometer and gyroscope streams do not overlap in time")
    if rate_hz is None:
        rate_hz = max(1.0 / np.median(np.diff(t_accel)), 1.0 / np.median(np.diff(t_gyro)))
    n = int(np.floor((t1 - t0) * rate_hz + 1e-9)) + 1
    t = t0 + np.arange(n) / rate_hz
    a = np.column_stack([np.interp(t, t_accel, np.asarray(accel, float)[:, k]) for k in range(3)])
    w = np.column_stack([np.interp(t, t_gyro, np.asarray(gyro, float)[:, k]) for k in range(3)])
    temp = None
    if temperature is not None:
        temp = np.interp(t, np.asarray(temperature[0], float), np.asarray(temperature[1], float))
    meta["rate_hz"] = float(rate_hz)
    return ImuData(t, a, w, temp, meta)
