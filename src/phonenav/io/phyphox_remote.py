"""Client of phyphox's remote-access REST interface (phyphox wiki "Remote-interface communication").

With remote access on, the phone runs a web server (Android: port 8080 by default; iOS: 80)
answering JSON (:mod:`phonenav.io.phyphox_http` makes the requests, bounded in time and size):

- ``/config``: the running experiment: ``title``, ``buffers`` ``[{"name", "size"}]``, ``inputs``
  ``[{"source": "accelerometer", "outputs": [{"x": "accX"}, ..., {"t": "acc_time"}]}]``, ``export``.
- ``/meta``: the device (``deviceModel``, ``deviceBrand``, ``version``, ...).
- ``/time``: ``[{"event": "START"|"PAUSE", "experimentTime": s, "systemTime": unix s}, ...]``.
- ``/control?cmd=start|stop|clear``: ``{"result": true|false}``.
- ``/get?T=full&X=full|T``, ``/get?T=12.34&X=12.34|T`` or ``/get?T=``: ``{"buffer": {name: {"size",
  "updateMode": "single"|"full"|"partial", "buffer": [values]}}, "status": {"session", "measuring",
  "timedRun", "countDown"}}``. ``T=12.34`` returns the values of buffer T above 12.34 (the threshold
  raised by one unit of the 8th significant digit, so asking from the last time received never
  repeats a sample); ``X=12.34|T`` the values of X where T is above 12.34; ``T=`` (empty) only T's
  last value. Values of NaN or infinity come as JSON ``null``.

The two apps differ, and the reader relies on neither difference:

- Numbers: Android writes 8 significant digits (``0.#######E0``), iOS full doubles.
- After a clear, Android answers the next request of every buffer in full (``updateMode: full``);
  iOS only the buffers asked with the literal value ``partial``, so a threshold read after a clear
  on an iPhone returns nothing until the new run's time passes the old threshold.
- Neither changes the ``session`` id on a clear (only when an experiment is loaded).
- Android applies a remote start (and stop) on its 400 ms loop: ``measuring`` turns true up to
  0.4 s after ``/control?cmd=start`` answered.

:class:`StreamReader` reads the accelerometer and gyro streams incrementally: each poll downloads
only the samples newer than the last one it holds. It tells what happened to the phone's buffers
from the data, the same way on both apps: a new ``session`` id is a reload; a ``full`` answer that
does not line up with what was received (its samples are compared, not only counted: a ring buffer
that dropped its oldest samples, or a ``full`` answer that lags, lines up) is a clear; when the
phone says it is measuring but no sample came for a while, the last value of each time buffer is
asked (``T=``): a last time below the one held means the data were cleared (or the clock jumped
back), and one full read tells which. A restart keeps the data so far as a finished segment; the
samples after a clock that jumped back are kept as a segment of their own, and the reader stops
(thresholds on a time that went back would return old samples again). Network errors surface as
:class:`PhoneUnreachable` and leave the received data as they were, so a retry loses nothing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..data import RecordingError
from .phyphox_http import (DEFAULT_PORT, MAX_ANSWER_BYTES, AnswerTooLarge, PhoneAnswerInvalid, PhoneUnreachable,
                           PhyphoxClient, lan_address, parse_address, serve_files, short)

#: A time stamp this much below the one before it (s) is a clock that jumped back, not jitter.
CLOCK_BACK_S = 1.0

#: Ask the phone's last times after it has measured this long (s, wall clock) without sending a sample.
STALL_PROBE_S = 0.3

#: A last time on the phone this much below the one held (s) means its buffer lost samples.
PROBE_TOLERANCE_S = 0.05

#: Most samples held per stream (about 3.5 hours at 400 Hz; 160 MB per stream).
MAX_SAMPLES = 5_000_000


@dataclass(frozen=True)
class StreamSpec:
    """A 3-axis sensor stream in the experiment: its role and its buffers.

    Attributes:
        role: ``"accel"`` or ``"gyro"``.
        sensor: phyphox sensor name (``"accelerometer"``, ``"gyroscope"``).
        t: time buffer (experiment time, s).
        xyz: x, y, z buffers.
    """

    role: str
    sensor: str
    t: str
    xyz: tuple[str, str, str]


#: Buffer names (t, x, y, z) of phonenav's experiment and of phyphox's own Android simple experiment:
#: used when the phone's ``/config`` does not list its inputs.
DEFAULT_BUFFERS = {"accel": ("acc_time", "accX", "accY", "accZ"), "gyro": ("gyr_time", "gyrX", "gyrY", "gyrZ")}

#: The sensors the measurement needs, by role, with what they are called to the user.
NEEDED = {"accel": ("accelerometer", "accelerometer WITH gravity"), "gyro": ("gyroscope", "gyroscope")}


def _dicts(value) -> list:
    return [v for v in value if isinstance(v, dict)] if isinstance(value, list) else []


def find_streams(config: dict, source: str) -> dict[str, StreamSpec]:
    """The accelerometer and gyroscope buffers of the running experiment, from its ``/config``.

    Args:
        config: the decoded ``/config`` answer.
        source: names the phone in errors (``PhyphoxClient.label``).

    Returns:
        ``{"accel": StreamSpec, "gyro": StreamSpec}``.

    Raises:
        RecordingError: naming every sensor or buffer (x, y, z, t) that is missing, and what to do.
    """
    if not isinstance(config, dict):
        raise RecordingError(source, "/config is not phyphox's configuration (not a JSON object)")
    title = short(config.get("localTitle") or config.get("title") or "?")
    known = {b.get("name") for b in _dicts(config.get("buffers")) if isinstance(b.get("name"), str)}
    inputs = _dicts(config.get("inputs"))
    found: dict[str, StreamSpec] = {}
    problems = []
    if "inputs" not in config:  # a phyphox that does not describe its inputs: go by buffer names
        for role, (sensor, label) in NEEDED.items():
            names = DEFAULT_BUFFERS[role]
            missing = [n for n in names if n not in known]
            if missing:
                problems.append(f"no buffers {', '.join(missing)} ({label})")
            else:
                found[role] = StreamSpec(role, sensor, names[0], names[1:])
    for role, (sensor, label) in NEEDED.items():
        if "inputs" not in config:
            break
        outputs = {}
        present = False
        for inp in inputs:
            if str(inp.get("source", "")).lower() == sensor:
                present = True
                for out in _dicts(inp.get("outputs")):
                    outputs.update({k: v for k, v in out.items() if isinstance(v, str)})
        if not present:
            problems.append(f"no {label} sensor")
            continue
        missing = [c for c in ("x", "y", "z", "t") if not outputs.get(c) or outputs[c] not in known]
        if missing:
            problems.append(f"{label} without buffers for {', '.join(missing)}")
            continue
        found[role] = StreamSpec(role, sensor, outputs["t"], (outputs["x"], outputs["y"], outputs["z"]))
    if problems:
        lin = any(str(i.get("source", "")).lower() == "linear_acceleration" for i in inputs)
        hint = (" (it has linear acceleration, which has gravity removed: it cannot be used)" if lin and "accel"
                not in found else "")
        raise RecordingError(source, f"the running experiment '{title}' has {'; '.join(problems)}{hint}: load "
                                     "phonenav's experiment on the phone (phonenav phyphox-experiment OUT.phyphox "
                                     "prints its QR code)")
    return found


@dataclass
class StreamData:
    """Samples received of one stream, kept as chunks (appending is O(new samples)).

    Attributes:
        spec: the stream's buffers.
        chunks: ``(t (n,), xyz (n, 3))`` pieces in time order.
        last_text: the last time value as received (the next request's threshold), or None.
        count: samples held.
    """

    spec: StreamSpec
    chunks: list = field(default_factory=list)
    last_text: str | None = None
    count: int = 0

    def append(self, t: np.ndarray, xyz: np.ndarray, last_text: str | None = None) -> None:
        """Add ``t`` (n,) and ``xyz`` (n, 3) after what is held.

        Args:
            t: new times, s.
            xyz: new values.
            last_text: the next request's threshold (default: the last of ``t``).
        """
        if len(t):
            self.chunks.append((t, xyz))
            self.count += len(t)
            self.last_text = last_text or _text(t[-1])

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """All samples: ``(t (N,), xyz (N, 3))``; the chunks are merged into one."""
        if not self.chunks:
            return np.zeros(0), np.zeros((0, 3))
        if len(self.chunks) > 1:
            self.chunks = [(np.concatenate([c[0] for c in self.chunks]), np.concatenate([c[1] for c in self.chunks]))]
        return self.chunks[0]

    @property
    def last_time(self) -> float | None:
        """Time of the newest sample, s (None when empty)."""
        return float(self.chunks[-1][0][-1]) if self.chunks else None


@dataclass
class Segment:
    """The data of one run of the experiment (from a start or clear to the next restart).

    Attributes:
        streams: ``{"accel": StreamData, "gyro": StreamData}``.
        session: the phone's session id for this run (None until the first answer).
        why: what began it: ``"start"``, ``"reload"`` (new session), ``"clear"``, ``"clock"``
            (the phone's time jumped back).
    """

    streams: dict
    session: str | None = None
    why: str = "start"

    @property
    def duration(self) -> float:
        """Seconds covered by the accelerometer stream (0 when it holds < 2 samples)."""
        t, _ = self.streams["accel"].arrays()
        return float(t[-1] - t[0]) if len(t) > 1 else 0.0

    @property
    def count(self) -> int:
        """Samples held over both streams."""
        return sum(s.count for s in self.streams.values())


@dataclass
class Poll:
    """What one poll brought.

    Attributes:
        new: new samples per role (of the current segment).
        measuring: the phone's ``status.measuring``.
        restarted: the experiment was cleared or reloaded: the data so far became a finished segment.
        why: ``"reload"`` or ``"clear"`` for a restart.
        clock_back: ``(t, jump)``: the phone's time went back by ``jump`` s after ``t`` s; the
            reader stopped (None otherwise).
        dropped: samples of this answer with a missing (null) time or value, not kept.
        probed: the last times were asked (the phone measured but sent nothing).
    """

    new: dict
    measuring: bool
    restarted: bool = False
    why: str | None = None
    clock_back: tuple | None = None
    dropped: int = 0
    probed: bool = False


def _one_number(v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return np.nan
    try:
        return float(v)
    except OverflowError:  # a JSON integer beyond float range
        return np.nan


def _numbers(values) -> np.ndarray:
    """A JSON array as float64; null, strings, out-of-range integers and other non-numbers become NaN."""
    try:
        return np.array(values, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return np.array([_one_number(v) for v in values], dtype=float)


def _text(value) -> str:
    """A received number as the threshold text of the next request (repr keeps every digit received)."""
    return repr(float(value))


def _line_up(held: np.ndarray, ans: np.ndarray, held_x: np.ndarray, ans_x: np.ndarray) -> int | None:
    """Where the new samples of an answer begin, given what was received from the same buffer:
    times ``held`` and first values ``held_x`` (rows with a finite time, in buffer order), against
    the answer's ``ans`` and ``ans_x``; None when the answer does not line up (the buffer was
    cleared, or the phone sent something else).

    Lines up: ``ans`` starts after ``held`` (a threshold answer: all new); or ``ans[0]`` is one of
    ``held`` and the answer repeats ``held`` - times and values - from there on (a full answer, a
    ring buffer that lost its oldest samples, or a full answer that lags: nothing new).
    """
    if not len(held) or not len(ans):
        return 0
    if ans[0] > held[-1]:
        return 0
    k = int(np.searchsorted(held, ans[0]))
    if k >= len(held) or held[k] != ans[0]:
        return None
    m = min(len(held) - k, len(ans))
    if not (np.array_equal(ans[:m], held[k:k + m]) and np.array_equal(ans_x[:m], held_x[k:k + m], equal_nan=True)):
        return None
    return m


class StreamReader:
    """Incremental reads of the experiment's accelerometer and gyroscope buffers.

    Args:
        client: the phone.
        specs: ``find_streams`` result.
        clock: wall clock for the stall check (``time.monotonic``).
    """

    def __init__(self, client: PhyphoxClient, specs: dict[str, StreamSpec], clock=time.monotonic):
        self.client = client
        self.specs = specs
        self.clock = clock
        self.current = Segment({r: StreamData(s) for r, s in specs.items()})
        self.finished: list[Segment] = []
        self.dropped = 0
        self.stopped: str | None = None  # why the reader cannot go on (clock back)
        self._seen = {r: [] for r in specs}  # (t, x) chunks of the finite-time rows received since the last clear
        self._last_new = None
        self._last_probe = None

    def _params(self) -> list[tuple[str, str]]:
        params = []
        for role, spec in self.specs.items():
            last = self.current.streams[role].last_text
            params.append((spec.t, "full" if last is None else last))
            params += [(b, "full" if last is None else f"{last}|{spec.t}") for b in spec.xyz]
        return params

    def _restart(self, session: str | None, why: str) -> None:
        if self.current.count:
            self.finished.append(self.current)
        self.current = Segment({r: StreamData(s) for r, s in self.specs.items()}, session, why)
        if why != "clock":
            self._seen = {r: [] for r in self.specs}

    def _seen_arrays(self, role: str) -> tuple[np.ndarray, np.ndarray]:
        """(t, x) of the finite-time rows received from ``role``'s buffer since the last clear."""
        chunks = self._seen[role]
        if not chunks:
            return np.zeros(0), np.zeros(0)
        if len(chunks) > 1:
            self._seen[role] = chunks = [(np.concatenate([c[0] for c in chunks]), np.concatenate([c[1] for c in chunks]))]
        return chunks[0]

    def _answer(self, params):
        answer = self.client.request("/get", params)
        if not isinstance(answer, dict) or not isinstance(answer.get("buffer"), dict):
            raise PhoneAnswerInvalid("/get: an answer without phyphox's 'buffer' object")
        status = answer.get("status") if isinstance(answer.get("status"), dict) else {}
        session = status.get("session")
        session = None if session is None or isinstance(session, (dict, list)) else short(session, 40)
        return answer["buffer"], session, status.get("measuring") is True

    def _columns(self, buffers: dict, spec: StreamSpec):
        cols = []
        for name in (spec.t,) + spec.xyz:
            entry = buffers.get(name)
            if not isinstance(entry, dict) or not isinstance(entry.get("buffer"), list):
                raise PhoneAnswerInvalid(f"/get: no data for buffer {short(name, 30)!r} in the answer")
            cols.append(entry["buffer"])
        n = min(len(c) for c in cols)
        full = any(isinstance(buffers.get(name), dict) and buffers[name].get("updateMode") == "full"
                   for name in (spec.t,) + spec.xyz)
        t = _numbers(cols[0][:n])
        xyz = np.column_stack([_numbers(c[:n]) for c in cols[1:]]) if n else np.zeros((0, 3))
        return t, xyz, full

    def _probe(self) -> float | None:
        """The lowest 'last time' the phone holds now over the streams that have data, or None."""
        buffers, _, _ = self._answer([(spec.t, "") for spec in self.specs.values()])
        lows = []
        for role, spec in self.specs.items():
            entry = buffers.get(spec.t)
            if not self.current.streams[role].count:
                continue
            vals = entry.get("buffer") if isinstance(entry, dict) else None
            v = _numbers(vals[-1:])[0] if isinstance(vals, list) and vals else np.nan
            lows.append(-np.inf if not np.isfinite(v) else float(v))  # null: the buffer is empty (cleared)
        return min(lows) if lows else None

    def poll(self) -> Poll:
        """Fetch the samples newer than those held (all of them on the first call).

        Raises:
            PhoneUnreachable: nothing was changed; call again.
            AnswerTooLarge: the phone's answer is over the client's limit.
        """
        if self.stopped:
            raise RecordingError(self.client.label, self.stopped)
        now = self.clock()
        probed, forced_full = False, False
        params = self._params()
        if self._last_new is not None and now - self._last_new > STALL_PROBE_S and self.current.count and \
                (self._last_probe is None or now - self._last_probe > STALL_PROBE_S):
            self._last_probe = now
            low = self._probe()
            probed = True
            held_last = min(s.last_time for s in self.current.streams.values() if s.count)
            if low is not None and low < held_last - PROBE_TOLERANCE_S:
                params = [(n, "full") for n, _ in params]  # cleared, or the clock went back: one full read tells
                forced_full = True
        buffers, session, measuring = self._answer(params)
        if self.current.session is None:
            self.current.session = session
        elif session is not None and session != self.current.session:
            self._restart(session, "reload")
            return Poll({r: 0 for r in self.specs}, measuring, True, "reload", probed=probed)
        parsed = {role: self._columns(buffers, spec) for role, spec in self.specs.items()}
        starts = {}
        for role, (t, xyz, full) in parsed.items():
            fin = np.isfinite(t)
            tf = t[fin]
            last_seen = self._seen[role][-1][0][-1] if self._seen[role] else None
            k = 0
            if full or forced_full or (len(tf) and last_seen is not None and tf[0] <= last_seen):
                seen_t, seen_x = self._seen_arrays(role)
                k = _line_up(seen_t, tf, seen_x, xyz[fin, 0])
            if k is not None and forced_full and k == len(tf) and self.current.streams[role].count:
                k = None  # the phone's last time fell below ours, yet it holds no more than we do: cleared
            starts[role] = k
        restarted = any(k is None for k in starts.values())
        if restarted:
            self._restart(session, "clear")
            if not all(full or forced_full for _, _, full in parsed.values()):
                return Poll({r: 0 for r in self.specs}, measuring, True, "clear", probed=probed)  # next: ask for all
            starts = {r: 0 for r in starts}  # full answers: they are the new run
        new, dropped, clock_back = {}, 0, None
        for role, (t, xyz, _) in parsed.items():
            finite_t = np.isfinite(t)
            skip = starts[role]
            if skip:  # drop the first `skip` finite-time rows (already held)
                idx_f = np.flatnonzero(finite_t)
                t, xyz, finite_t = t[idx_f[skip - 1] + 1:], xyz[idx_f[skip - 1] + 1:], finite_t[idx_f[skip - 1] + 1:]
            if finite_t.any():
                self._seen[role].append((t[finite_t], xyz[finite_t, 0]))
            ok = finite_t & np.isfinite(xyz).all(axis=1)
            dropped += int((~ok).sum())
            t, xyz = t[ok], xyz[ok]
            data = self.current.streams[role]
            prev = data.last_time
            steps = np.diff(np.r_[prev if prev is not None else -np.inf, t])
            back = np.flatnonzero(steps < -CLOCK_BACK_S)
            cut = int(back[0]) if back.size else len(t)
            data.append(t[:cut], xyz[:cut])
            new[role] = cut
            if cut < len(t):
                before = float(t[cut - 1]) if cut else float(prev)
                jump = before - float(t[cut])
                clock_back = clock_back or (before, jump)
                parsed[role] = (t[cut:], xyz[cut:], None)
            else:
                parsed[role] = None
        self.dropped += dropped
        if clock_back is not None:
            self._restart(session, "clock")
            for role, rest in parsed.items():
                if rest is not None:
                    self.current.streams[role].append(rest[0], rest[1])
            self.stopped = (f"the phone's time went back by {clock_back[1]:.1f} s after {clock_back[0]:.1f} s: "
                            "its buffers can no longer be read in order")
        if any(new.values()) or clock_back is not None:
            self._last_new = now
        elif self._last_new is None and measuring:
            self._last_new = now
        if not measuring:
            self._last_new = None
        if max(s.count for s in self.current.streams.values()) > MAX_SAMPLES:
            self.stopped = f"over {MAX_SAMPLES} samples received: the recording is long enough"
        why = "clock" if clock_back else ("clear" if restarted else None)
        return Poll(new, measuring, restarted or clock_back is not None, why, clock_back, dropped, probed)

    @property
    def segments(self) -> list[Segment]:
        """Every segment with data, in order (the finished ones, then the current one)."""
        return [s for s in self.finished + [self.current] if s.count]


__all__ = ["DEFAULT_PORT", "MAX_ANSWER_BYTES", "CLOCK_BACK_S", "STALL_PROBE_S", "MAX_SAMPLES", "PhoneUnreachable",
           "PhoneAnswerInvalid", "AnswerTooLarge", "parse_address", "PhyphoxClient", "StreamSpec", "DEFAULT_BUFFERS",
           "find_streams", "StreamData", "Segment", "Poll", "StreamReader", "lan_address", "serve_files"]
