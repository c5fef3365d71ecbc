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
(``RestConfig.jolt_max_s``), so a tap on the screen does not split a corner in two. The tracker's
policy numbers are :class:`LiveConfig`'s.
:class:`Recorder` is one guided session: the phone (a client object the caller makes), the
incremental reader, the tracker, the retry policy; what arrives goes to journals the caller
makes (``journal``) and is saved through the caller's writer. No file I/O here.
"""

from __future__ import annotations

import math
import signal
import time
from dataclasses import dataclass

import numpy as np

from .data import ImuData, align_streams
from .shapes import SHAPES

#: Keep reading this long after the last rest is long enough before stopping the phone, s.
TAIL_S = 0.3

#: Tries before a phone that never answered is reported unreachable.
CONNECT_TRIES = 3

#: The phone may take this long to apply a remote start (Android: its 400 ms loop), s.
START_GRACE_S = 2.0

#: Say "press play" once the phone has not measured for this long, s.
NOT_MEASURING_S = 1.0

#: Longest wait for the phone to stop and hand over its last samples at the end, s.
STOP_WAIT_S = 5.0



@dataclass(frozen=True)
class LiveConfig:
    """Policy of the live rest counting (:class:`RestTracker`).

    Attributes:
        target_rest_s: hold the phone still this long on each corner before moving on, s (the
            protocol's ~2 s).
        window_margin_s: the detector's trailing window starts this long before the last
            counted rest, s.
        settle_margin_s: a rest counts once the phone has moved for the jolt length
            (``RestConfig.jolt_max_s``) plus this, s.
        short_rest_share: a counted rest shorter than this share of ``target_rest_s`` gets a
            "short" hint.
    """

    target_rest_s: float = 2.0
    window_margin_s: float = 0.5
    settle_margin_s: float = 0.1
    short_rest_share: float = 0.75

    def __post_init__(self):
        for name in ("target_rest_s", "window_margin_s", "settle_margin_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"LiveConfig.{name}: a duration >= 0 s, got {v!r}")
        if not 0 <= self.short_rest_share <= 1:
            raise ValueError(f"LiveConfig.short_rest_share: in [0, 1], got {self.short_rest_share!r}")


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
            still ``LiveConfig.target_rest_s``: move on), ``"rest-found"`` (the rest ended and is counted),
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
        target_rest_s: how long to hold still on each corner, s (None: ``config.target_rest_s``).
        config: :class:`LiveConfig` (defaults if None).
    """

    def __init__(self, shape: str, profile=None, n_rests: int | None = None, rest_config=None,
                 target_rest_s: float | None = None, config: LiveConfig | None = None):
        from .rests import RestConfig

        if profile is None:
            from .sensors import preset

            profile = preset("smartphone")
        self.shape = shape
        self.profile = profile
        self.rest_config = rest_config
        self.needed = rests_needed(shape, n_rests)
        self.config = config or LiveConfig()
        self.target_rest_s = float(self.config.target_rest_s if target_rest_s is None else target_rest_s)
        self.settle_s = (rest_config or RestConfig()).jolt_max_s + self.config.settle_margin_s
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
        start = self.counted[-1][0] - self.config.window_margin_s if self.counted else -np.inf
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
                           jolt_max_s=self.settle_s - self.config.settle_margin_s)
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
        note = "" if b - a >= self.config.short_rest_share * self.target_rest_s else \
            f" - short: hold still ~{self.target_rest_s:.0f} s on each corner"
        out.append(LiveEvent("rest-found", k, label, b, b - a, f"rest {label} found ({b - a:.1f} s){note}"))
        if self.needed is not None and len(self.counted) >= self.needed:
            self.complete = True
            out.append(LiveEvent("complete", k, label, b, b - a, f"all {self.needed} rests found"))
        return out


class Recorder:
    """One guided recording: the phone, the incremental reader, the rest tracker, the retry policy,
    the journal.

    Args:
        client: :class:`~phonenav.io.phyphox_remote.PhyphoxClient`.
        shape: the shape measured.
        profile: sensor profile for the rest detector.
        n_rests: rests to collect (polygon/path), or None.
        poll_s: seconds between reads.
        give_up_s: stop after this long without an answer, or without a new sample, s.
        say: where guidance goes (callable ``say(text, t)``; default: nowhere).
        sleep: the sleep function (tests may pass a faster one).
        journal: ``journal(k, meta, start_unix, ios)`` -> the journal of segment ``k`` (1, 2, ...):
            an object with ``append(role, t, xyz)``, ``close()``, ``set_start(unix)`` and
            ``finish(path)`` that writes what arrives at once (the CLI's
            :class:`phonenav.io.writers.PhyphoxJournal`); None: held in memory only.
        terminated: exception type(s) a SIGTERM raises in the caller (the CLI's ``Terminated``):
            caught like Ctrl-C, the session ends ``terminated``.
    """

    def __init__(self, client, shape, profile, n_rests=None, poll_s=0.1, give_up_s=120.0, say=None, sleep=None,
                 journal=None, terminated=()):
        self.client, self.shape, self.profile, self.n_rests = client, shape, profile, n_rests
        self.poll_s, self.give_up_s = poll_s, give_up_s
        self.say = say or (lambda text, t=None: None)
        self.sleep = sleep or time.sleep
        self.journal = journal
        self.terminated = terminated if isinstance(terminated, tuple) else (terminated,)
        self.reader = None
        self.tracker = RestTracker(shape, profile, n_rests)
        self.meta: dict = {}
        self.start_unix: float | None = None
        self.outages = 0
        self.gave_up = False
        self.ended: str | None = None  # why the session ended early (a one-line reason)
        self.paused = False
        self.start_time_read = False
        self.journals: dict = {}  # id(segment) -> (PhyphoxJournal, written counts)
        self._n_journals = 0
        self._t_start_cmd = None
        self._not_measuring_since = None
        self._last_data = None
        self.stop_requested: str | None = None  # "interrupted" or "terminated", set by the signal handler
        self.last_problem = ""  # the last network trouble, for the final message

    # -- the phone ---------------------------------------------------------------------------
    def _kept(self) -> str:
        if self.reader is None:
            return ""
        secs = sum(s.duration for s in self.reader.segments)
        return f"; the {secs:.1f} s received are kept" if secs > 0 else ""

    def _retry(self, what, label: str, limit_s: float | None = None):
        """Call ``what()`` until it answers; messages on trouble; None after ``give_up_s`` (or ``limit_s``)."""
        from .io.phyphox_remote import PhoneUnreachable

        first, wait, said = None, 0.25, False
        limit = self.give_up_s if limit_s is None else min(limit_s, self.give_up_s)
        while True:
            try:
                out = what()
            except PhoneUnreachable as exc:
                self.last_problem = str(exc)
                now = time.monotonic()
                first = first or now
                if now - first > limit:
                    if limit_s is None:
                        self.say(f"the phone has not answered for {now - first:.0f} s ({exc}): giving up")
                        self.gave_up = True
                    return None
                if self.stop_requested:
                    return None
                if not said:
                    self.outages += 1
                    self.say(f"{label}: the phone does not answer ({exc}); retrying (is it asleep or off the "
                             f"Wi-Fi? keep phyphox open){self._kept()}")
                    said = True
                self.sleep(wait)
                wait = min(wait * 2, 2.0)
                continue
            if said:
                self.say(f"the phone answers again after {time.monotonic() - first:.1f} s; nothing was lost")
            return out

    def _first_contact(self):
        """``/config``, failing fast (a few quick tries) when the phone never answers."""
        from .data import RecordingError
        from .io.phyphox_remote import PhoneAnswerInvalid, PhoneUnreachable

        wait = 0.25
        for k in range(CONNECT_TRIES):
            try:
                return self.client.config()
            except PhoneAnswerInvalid as exc:
                raise RecordingError(self.client.label, f"answered, but not as phyphox does ({exc}): is this the "
                                                        "address phyphox shows under remote access?") from None
            except PhoneUnreachable as exc:
                last = exc
                if k + 1 < CONNECT_TRIES:
                    self.sleep(wait)
                    wait *= 2
        raise RecordingError(self.client.label, f"no answer after {CONNECT_TRIES} tries ({last}): is remote access "
                                                "on in phyphox, and is this computer on the same Wi-Fi as the phone?")

    def connect(self):
        """Check the experiment's buffers, read the device, clear and start the measurement."""
        from .io.phyphox_remote import PhoneUnreachable, StreamReader, find_streams

        config = self._first_contact()
        specs = find_streams(config, self.client.label)
        title = config.get("localTitle") or config.get("title")
        try:
            self.meta = self.client.meta()
        except PhoneUnreachable as exc:  # /meta is optional (phyphox < 1.1.8); a wrong answer is not metadata
            self.meta = {}
            self.say(f"no device metadata from the phone ({exc}): the recording is saved without it")
        device = " ".join(str(p) for p in (self.meta.get("deviceBrand"), self.meta.get("deviceModel")) if p)
        from .io.phyphox_http import short

        self.say(f"connected to {self.client.label}: '{short(title)}'" + (f" on {short(device)}" if device else ""))
        self.reader = StreamReader(self.client, specs)
        self.tracker.warm_up()
        self._retry(lambda: self.client.control("clear"), "clearing")
        ok = self._retry(lambda: self.client.control("start"), "starting")
        if self.gave_up:
            return
        if not ok:
            self.say("the phone did not accept the start: press play in phyphox")
        self._t_start_cmd = time.monotonic()
        self.start_unix = time.time()

    def _start_time(self) -> None:
        from .io.phyphox_remote import PhoneUnreachable

        try:
            events = self.client.time()
        except PhoneUnreachable:  # /time is optional (phyphox < 1.1.8)
            return
        start = [e for e in events if isinstance(e, dict) and e.get("event") == "START"]
        try:
            if start:
                t = float(start[0]["systemTime"]) - float(start[0].get("experimentTime", 0.0))
                if 1e9 < t < 1e11:
                    self.start_unix = t
        except (KeyError, TypeError, ValueError):
            pass

    def _arrays(self):
        (ta, a), (tg, w) = (self.reader.current.streams[r].arrays() for r in ("accel", "gyro"))
        return ta, a, tg, w

    # -- the journal -------------------------------------------------------------------------
    def _journal(self) -> None:
        """Append what arrived to each segment's journal."""
        if self.journal is None:
            return
        ios = str(self.meta.get("deviceBrand") or "").lower() == "apple"
        for seg in self.reader.segments:
            key = id(seg)
            if key not in self.journals:
                self._n_journals += 1
                j = self.journal(self._n_journals, self.meta, self.start_unix or time.time(), ios)
                self.journals[key] = (seg, j, {"accel": 0, "gyro": 0})
            _, j, written = self.journals[key]
            for role, data in seg.streams.items():
                if data.count > written[role]:
                    t, xyz = data.arrays()
                    j.append(role, t[written[role]:], xyz[written[role]:])
                    written[role] = data.count
            if seg is not self.reader.current:
                j.close()  # a finished segment gets no more samples

    # -- reading -----------------------------------------------------------------------------
    def step(self) -> bool:
        """One read + tracker update; False when the recording should end (complete, given up, or
        the phone cannot be read on)."""
        from .io.phyphox_remote import AnswerTooLarge

        try:
            poll = self._retry(self.reader.poll, "reading")
        except AnswerTooLarge as exc:
            self.ended = f"{exc}: stopped"
            return False
        if poll is None:
            return bool(self.stop_requested)  # a stop asked while retrying: the loop ends it
        self._journal()
        now = time.monotonic()
        if poll.dropped:
            self.say(f"{poll.dropped} samples came without a time or value (null) and were not kept")
        if poll.clock_back:
            self.ended = self.reader.stopped + " (the samples from the jump on are saved separately)"
            self.say(self.ended)
            return False
        if poll.restarted:
            old = self.reader.finished[-1].duration if self.reader.finished else 0.0
            how = "reloaded" if poll.why == "reload" else "data cleared"
            self.say(f"the experiment was restarted on the phone ({how}): starting over on A (the {old:.1f} s "
                     "before are kept and saved separately)")
            self.tracker = RestTracker(self.shape, self.profile, self.n_rests)
        if poll.measuring:
            self._not_measuring_since = None
            if self.paused:
                self.paused = False
                self.say("measuring again")
        else:
            self._not_measuring_since = self._not_measuring_since or now
            grace = NOT_MEASURING_S if self._t_start_cmd is None else max(
                NOT_MEASURING_S, START_GRACE_S - (self._not_measuring_since - self._t_start_cmd))
            if not self.paused and now - self._not_measuring_since > grace:
                self.paused = True
                self.say("the phone is not measuring: press play in phyphox")
        if any(poll.new.values()):
            self._last_data = now
            ta, a, tg, w = self._arrays()
            for ev in self.tracker.update(ta, a, tg, w):
                self.say(ev.message, ev.t)
        else:
            self._last_data = self._last_data or now
            if now - self._last_data > self.give_up_s:
                self.ended = f"the phone sent no new sample for {now - self._last_data:.0f} s: stopped"
                self.say(self.ended)
                return False
        if self.reader.stopped:
            self.ended = self.reader.stopped + ": stopped"
            self.say(self.ended)
            return False
        return not self.tracker.complete

    def _on_signal(self, signum, frame) -> None:
        self.stop_requested = "terminated" if signum == signal.SIGTERM else "interrupted"

    def record(self) -> str:
        """Read until the rests are complete, Ctrl-C, SIGTERM, giving up, or an end the phone forces;
        stop the phone. Returns why it ended: ``complete``, ``interrupted``, ``terminated``,
        ``gave-up`` or ``ended`` (:attr:`ended` says why).

        Ctrl-C and SIGTERM only ask the loop to stop (in the main thread): a read and its journal
        entry are never cut in half; the loop ends within one ``--timeout``."""
        import threading

        previous = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                previous[sig] = signal.signal(sig, self._on_signal)
        try:
            return self._record()
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    def _record(self) -> str:
        why = "complete"
        try:
            if self.gave_up:
                return "gave-up"
            while True:
                t_poll = time.monotonic()
                if not self.step():
                    why = "gave-up" if self.gave_up else ("ended" if self.ended else "complete")
                    break
                if self.stop_requested:
                    why = self.stop_requested
                    self.say("stopped (SIGTERM)" if why == "terminated" else "stopped (Ctrl-C)")
                    break
                if not self.start_time_read and self.reader.current.streams["accel"].count:
                    self.start_time_read = True
                    self._start_time()
                self.sleep(max(self.poll_s - (time.monotonic() - t_poll), 0.0))
            if why == "complete":
                t_end = time.monotonic() + TAIL_S
                while time.monotonic() < t_end and not self.gave_up and not self.ended and not self.stop_requested:
                    self.step()
                    self.sleep(self.poll_s)
        except self.terminated:
            why = "terminated"
            self.say("stopped (SIGTERM)")
        except KeyboardInterrupt:
            why = "interrupted"
            self.say("stopped (Ctrl-C)")
        if not self.gave_up and self.reader is not None:
            try:
                self._retry(lambda: self.client.control("stop"), "stopping", limit_s=STOP_WAIT_S)
                t_end = time.monotonic() + STOP_WAIT_S
                while not self.reader.stopped and time.monotonic() < t_end:  # Android stops on its 400 ms loop
                    poll = self._retry(self.reader.poll, "reading the last samples", limit_s=STOP_WAIT_S)
                    self._journal()
                    if poll is None or not poll.measuring:
                        break
                    self.sleep(min(self.poll_s, 0.1))
            except KeyboardInterrupt:
                pass
            except Exception:  # noqa: BLE001 - the last read is a bonus; what came is saved whatever it raised
                pass
        return why

    # -- saving ------------------------------------------------------------------------------
    def save(self, names, write_segment) -> list[tuple[str, float]]:
        """Write every segment with data: segment ``k`` to ``names[k]`` (the main one, the last, to
        ``names[-1]``), through its journal or ``write_segment(path, segment, start_unix, meta)``;
        returns ``[(path, seconds), ...]``, the main one last.

        Args:
            names: one path per segment of :attr:`reader` (the caller picks free names).
            write_segment: writes a segment that has no journal.
        """
        segs = self.reader.segments if self.reader is not None else []
        saved = []
        for seg, path in zip(segs, names):
            self._journal()
            entry = self.journals.get(id(seg))
            if entry is not None:
                _, j, _ = entry
                if self.start_unix:
                    j.set_start(self.start_unix)
                j.finish(path)
            else:
                write_segment(path, seg, self.start_unix, self.meta)
            saved.append((path, seg.duration))
        return saved


__all__ = ["LiveConfig", "corner_labels", "rests_needed", "LiveEvent", "RestTracker", "Recorder"]
