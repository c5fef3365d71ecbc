"""Live rest counting for guided measuring: which corner the phone is on, and when to move on.

:class:`RestTracker` is fed the growing accelerometer and gyro streams (as they arrive from the
phone) and returns :class:`LiveEvent` s: a rest began on a corner, it lasted long enough (move on),
it ended (the rest is counted, with its duration), the shape's rests are complete. It counts rests
with the detector ``measure`` uses (:func:`phonenav.rests.find_rests`: the profile's noise raised
to the recording's, the window and reference tests, the velocity check, jolts merged into one
corner), but runs it only on a trailing window: from just before the
last counted rest to the newest sample. The cost of an update is therefore bounded by one rest, one
move and the current rest (~1000 samples at 100 Hz, a few ms), whatever the recording's length; the
final measurement re-runs everything on the whole saved recording.

A rest counts (is "settled") once the phone has moved for ``settle_s`` after it, longer than a jolt
(:data:`phonenav.rests.JOLT_MAX_S`), so a tap on the screen does not split a corner in two.
No I/O here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .data import ImuData, align_streams
from .shapes import SHAPES

#: Hold the phone still this long on each corner before moving on, s (the protocol's ~2 s).
TARGET_REST_S = 2.0

#: The window starts this long before the last counted rest, s.
WINDOW_MARGIN_S = 0.5


def corner_labels(shape: str, n: int, total: int | None = None) -> list[str]:
    """Names of the first ``n`` rests of ``shape`` as the user sees them (A, B, C, D, A, A').

    Args:
        shape: a shape of :data:`phonenav.shapes.SHAPES`.
        n: how many labels (a prefix of the protocol while it is being recorded).
        total: the rests the recording will have, for a closed shape without a fixed count (a
            polygon's last rest is back on A); None when unknown.
    """
    spec = SHAPES[shape]
    if spec.exact and n <= spec.n_rests:
        return spec.corner_labels()[:n]
    names = [chr(ord("A") + k % 26) for k in range(n)]
    if spec.closed and total is not None and n >= total > 1:
        names[total - 1] = "A"
    return names


def rests_needed(shape: str, n_rests: int | None = None) -> int | None:
    """Rests to collect before stopping: rectangle 5, box 6; polygon/path ``n_rests`` (None: until Ctrl-C).

    Args:
        shape: the shape measured.
        n_rests: the user's count for a polygon (corners + 1, closing at the first) or a path.
    """
    if SHAPES[shape].exact:
        return SHAPES[shape].n_rests
    return n_rests


@dataclass(frozen=True)
class LiveEvent:
    """One step of the guidance.

    Attributes:
        kind: ``"rest-start"`` (the phone is still on a corner), ``"rest-long-enough"`` (it was
            still ``TARGET_REST_S``: move on), ``"rest-found"`` (the rest ended and is counted),
            ``"complete"`` (all the shape's rests are in).
        index: 0-based rest (corner) number.
        label: its name (A, B, ..., A').
        t: recording time of the event, s from the first sample.
        duration: the rest's length so far (or in all, for ``rest-found``), s.
        message: what to tell the user.
    """

    kind: str
    index: int
    label: str
    t: float
    duration: float
    message: str


class RestTracker:
    """Incremental rest counting over the streams received so far.

    Args:
        shape: the shape measured (names the corners and sets the count).
        profile: sensor profile (:class:`~phonenav.imu.SensorProfile`; default the smartphone preset).
        n_rests: rests to collect (polygon/path); None: the shape's own count, or open-ended.
        rest_config: :class:`~phonenav.rests.RestConfig` (default the phone defaults, as ``measure``).
        target_rest_s: how long to hold still on each corner, s.
    """

    def __init__(self, shape: str, profile=None, n_rests: int | None = None, rest_config=None,
                 target_rest_s: float = TARGET_REST_S):
        from .rests import JOLT_MAX_S

        if profile is None:
            from .sensors import preset

            profile = preset("smartphone")
        self.shape = shape
        self.profile = profile
        self.rest_config = rest_config
        self.needed = rests_needed(shape, n_rests)
        self.target_rest_s = float(target_rest_s)
        self.settle_s = JOLT_MAX_S + 0.1
        self.counted: list[tuple[float, float]] = []  # (start, end) of each counted rest, recording time
        self.current: tuple[float, float] | None = None  # the rest the phone is in now
        self._said_start = False
        self._said_enough = False
        self.t0: float | None = None
        self.complete = False
        self.updates = 0

    def warm_up(self) -> None:
        """Run the detector once on 3 s of a still phone, so the first live update does not pay
        for compiling its numba kernels (~1 s when the cache is cold)."""
        from .rests import find_rests

        t = np.arange(300) * 0.01
        still = ImuData(t, np.tile([0.0, 0.0, 9.81], (300, 1)), np.zeros((300, 3)), meta={"source": "warm-up"})
        find_rests(still, self.rest_config, profile=self.profile, margin_s=0.0)

    def _labels(self, k: int) -> str:
        return corner_labels(self.shape, k + 1, self.needed)[k]

    def next_label(self) -> str:
        """Name of the corner to go to next."""
        return self._labels(len(self.counted) + (1 if self.current else 0))

    def _window(self, ta, a, tg, w) -> ImuData | None:
        start = self.counted[-1][0] - WINDOW_MARGIN_S if self.counted else -np.inf
        start += self.t0
        ia, ig = np.searchsorted(ta, start), np.searchsorted(tg, start)
        if len(ta) - ia < 10 or len(tg) - ig < 10:
            return None
        return align_streams(ta[ia:], a[ia:], tg[ig:], w[ig:], meta={"source": "live"})

    def update(self, t_accel: np.ndarray, accel: np.ndarray, t_gyro: np.ndarray, gyro: np.ndarray) -> list[LiveEvent]:
        """Take the streams received so far (whole, growing arrays) and say what changed.

        Args:
            t_accel: (N,) accelerometer times, s (phyphox experiment time), increasing.
            accel: (N, 3) specific force, m/s^2, phone axes.
            t_gyro: (M,) gyro times, s.
            gyro: (M, 3) angular rate, rad/s.

        Returns:
            The new events, in time order (empty when nothing changed).
        """
        from .rests import find_rests

        if len(t_accel) < 10 or len(t_gyro) < 10 or self.complete:
            return []
        if self.t0 is None:
            self.t0 = float(min(t_accel[0], t_gyro[0]))
        imu = self._window(t_accel, accel, t_gyro, gyro)
        if imu is None or imu.duration < 0.5:
            return []
        self.updates += 1
        t_now = float(imu.t[-1]) - self.t0
        found = find_rests(imu, self.rest_config, profile=self.profile, margin_s=0.0,
                           jolt_max_s=self.settle_s - 0.1)
        rests = found.rests
        spans = [(rests[g[0]].t_start - self.t0, rests[g[-1]].t_end - self.t0) for g in found.groups]
        last_end = self.counted[-1][1] if self.counted else -np.inf
        spans = [s for s in spans if s[0] > last_end + 0.05]
        events: list[LiveEvent] = []
        dt = float(np.median(np.diff(imu.t)))
        for k, (a, b) in enumerate(spans):
            ongoing = k == len(spans) - 1 and t_now - b <= 3 * dt
            if not ongoing and t_now - b < self.settle_s:
                self.current = (a, b)  # ended moments ago: wait until it is not a jolt
                break
            if ongoing:
                self.current = (a, b)
                events += self._ongoing(a, b)
                break
            events += self._settle(a, b)
        else:
            if not spans:
                self.current = None
        return events

    def _ongoing(self, a: float, b: float) -> list[LiveEvent]:
        k = len(self.counted)
        label = self._labels(k)
        out = []
        if not self._said_start:
            self._said_start = True
            out.append(LiveEvent("rest-start", k, label, a, b - a, f"hold still on {label} ..."))
        if b - a >= self.target_rest_s and not self._said_enough:
            self._said_enough = True
            last = self.needed is not None and k + 1 >= self.needed
            then = "that was the last corner" if last else f"move to {self._labels(k + 1)}"
            out.append(LiveEvent("rest-long-enough", k, label, b, b - a, f"{label}: still for {b - a:.1f} s - {then}"))
            if last:
                self.complete = True
                out.append(LiveEvent("complete", k, label, b, b - a, f"all {self.needed} rests found"))
        return out

    def _settle(self, a: float, b: float) -> list[LiveEvent]:
        k = len(self.counted)
        label = self._labels(k)
        out = []
        if not self._said_start:
            out.append(LiveEvent("rest-start", k, label, a, b - a, f"hold still on {label} ..."))
        self.counted.append((a, b))
        self.current = None
        self._said_start = self._said_enough = False
        note = "" if b - a >= 0.75 * self.target_rest_s else \
            f" - short: hold still ~{self.target_rest_s:.0f} s on each corner"
        out.append(LiveEvent("rest-found", k, label, b, b - a, f"rest {label} found ({b - a:.1f} s){note}"))
        if self.needed is not None and len(self.counted) >= self.needed:
            self.complete = True
            out.append(LiveEvent("complete", k, label, b, b - a, f"all {self.needed} rests found"))
        return out


__all__ = ["TARGET_REST_S", "corner_labels", "rests_needed", "LiveEvent", "RestTracker"]
