"""``phonenav record --phyphox HOST[:PORT] --shape S``: record live from phyphox, guided, then measure.

Checks ``--out`` first (its folder exists and is writable, no recording is there), then connects
to the phone's phyphox remote interface, checks that the running experiment has an accelerometer
WITH gravity and a gyroscope (each with t, x, y, z buffers), clears and starts it, reads the
buffers incrementally (:class:`phonenav.io.phyphox_remote.StreamReader`: only new samples each
poll), and guides the user in the terminal with :class:`phonenav.live.RestTracker` ("hold still on
A ... A: still for 2.0 s - move to B ... rest A found (2.1 s)"). When the shape's rests are in (or on
Ctrl-C) it stops the phone, saves everything received as a phyphox zip (the layout ``phonenav
measure`` reads: re-measuring the file gives the same result) and prints the measurement.

What arrives is journaled to disk at once (``OUT.part/``, a phyphox export folder; a killed
process leaves it readable) and finished into the zip on every way out: complete, Ctrl-C, SIGTERM,
the phone gone, an error. A restarted experiment keeps the data before it in ``OUT.restart-K.zip``
(the next free K). The saved ``meta/device.csv`` carries what the phone's ``/meta`` said.

Every wait is bounded: each answer (``--timeout`` for the whole answer, and a size cap), the
retries (``--give-up`` without an answer, or without a new sample while answers come; a phone never
reached fails after a few quick tries), the session (a phone whose clock jumps back, or that
sends more than the reader holds, ends it with a message, saving what came).
"""

from __future__ import annotations

import os
import signal
import sys
import time

from ..geometry import SHAPES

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


def register(sub) -> None:
    """Add the ``record`` sub-command to the CLI.

    Args:
        sub: the ``argparse`` sub-parsers object of ``phonenav``.
    """
    from .measure import add_measure_options

    p = sub.add_parser("record", help="record live from phyphox's remote access, guided, then measure",
                       description="Record from a phone running phyphox with remote access on: phonenav starts "
                                   "the experiment, tells you when to move to the next corner, stops when the "
                                   "shape's rests are in, saves the recording and measures it.")
    p.add_argument("--phyphox", metavar="HOST[:PORT]", required=True,
                   help="the address phyphox shows under 'remote access' (e.g. 192.168.0.42:8080)")
    p.add_argument("--shape", choices=SHAPES, default="rectangle", help="rectangle (5 rests, default), box (6), "
                   "polygon or path (give --rests, or stop with Ctrl-C)")
    p.add_argument("--rests", type=int, metavar="N", help="rests to collect for a polygon (corners + 1) or a path")
    p.add_argument("--out", metavar="REC.zip", help="where to save the recording (default phonenav-live-DATE.zip)")
    add_measure_options(p, "; the same measurement options as phonenav measure")
    p.add_argument("--poll", type=float, default=0.1, metavar="S", help="seconds between reads (default 0.1)")
    p.add_argument("--timeout", type=float, default=2.0, metavar="S",
                   help="seconds for each whole answer (default 2)")
    p.add_argument("--give-up", type=float, default=120.0, metavar="S",
                   help="stop after the phone has not answered, or sent no new sample, for this long, s (default 120)")
    p.add_argument("--no-measure", action="store_true", help="only record and save")
    p.set_defaults(func=run)


def default_out(now: float | None = None) -> str:
    """``phonenav-live-YYYYmmdd-HHMMSS.zip`` (local time) in the current folder.

    Args:
        now: unix time (default: now).
    """
    return time.strftime("phonenav-live-%Y%m%d-%H%M%S.zip", time.localtime(now))


def journal_path(out: str, k: int = 1) -> str:
    """The journal folder of segment ``k`` (1: ``OUT.part``, then ``OUT.part-2``, ...).

    Args:
        out: the recording path.
        k: the segment number.
    """
    return f"{out}.part" + ("" if k == 1 else f"-{k}")


class _Say:
    """Guidance lines with the recording time in front."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stdout

    def __call__(self, text: str, t: float | None = None) -> None:
        stamp = f"[{t:6.1f} s] " if t is not None else " " * 11
        print(stamp + text, file=self.stream, flush=True)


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
        say: where guidance goes (callable ``say(text, t)``).
        sleep: the sleep function (tests may pass a faster one).
        out: the recording path; its segments are journaled to :func:`journal_path` folders (None:
            held in memory only).
    """

    def __init__(self, client, shape, profile, n_rests=None, poll_s=0.1, give_up_s=120.0, say=None, sleep=None,
                 out: str | None = None):
        from ..live import RestTracker

        self.client, self.shape, self.profile, self.n_rests = client, shape, profile, n_rests
        self.poll_s, self.give_up_s = poll_s, give_up_s
        self.say = say or _Say()
        self.sleep = sleep or time.sleep
        self.out = out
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
        from ..io.phyphox_remote import PhoneUnreachable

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
        from ..data import RecordingError
        from ..io.phyphox_remote import PhoneAnswerInvalid, PhoneUnreachable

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
        from ..io.phyphox_remote import PhoneUnreachable, StreamReader, find_streams

        config = self._first_contact()
        specs = find_streams(config, self.client.label)
        title = config.get("localTitle") or config.get("title")
        try:
            self.meta = self.client.meta()
        except PhoneUnreachable as exc:  # /meta is optional (phyphox < 1.1.8); a wrong answer is not metadata
            self.meta = {}
            self.say(f"no device metadata from the phone ({exc}): the recording is saved without it")
        device = " ".join(str(p) for p in (self.meta.get("deviceBrand"), self.meta.get("deviceModel")) if p)
        from ..io.phyphox_http import short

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
        from ..io.phyphox_remote import PhoneUnreachable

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
        """Append what arrived to each segment's journal folder."""
        if self.out is None:
            return
        from ..io.writers import PhyphoxJournal

        ios = str(self.meta.get("deviceBrand") or "").lower() == "apple"
        for seg in self.reader.segments:
            key = id(seg)
            if key not in self.journals:
                self._n_journals += 1
                j = PhyphoxJournal(journal_path(self.out, self._n_journals), self.meta, self.start_unix or time.time(),
                                   ios=ios)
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
        from ..io.phyphox_remote import AnswerTooLarge
        from ..live import RestTracker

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
        from .main import Terminated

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
        except Terminated:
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
    def save(self, out: str) -> list[tuple[str, float]]:
        """Write every segment with data: the last to ``out``, the earlier ones to
        ``OUT.restart-K.zip`` (the next free K); returns ``[(path, seconds), ...]``, the main one last.

        Args:
            out: the recording path.
        """
        segs = self.reader.segments if self.reader is not None else []
        if not segs:
            return []
        root, ext = os.path.splitext(out)
        names, k = [], 0
        for _ in segs[:-1]:
            while True:
                k += 1
                extra = f"{root}.restart-{k}{ext or '.zip'}"
                if not os.path.lexists(extra) and not os.path.lexists(journal_path(extra)):
                    break
            names.append(extra)
        names.append(out)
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
                save_segment(path, seg, self.start_unix, self.meta)
            saved.append((path, seg.duration))
        return saved


def save_segment(path: str, segment, start_unix: float | None, meta: dict) -> float:
    """Write one segment's streams as a phyphox zip (Accelerometer.csv + Gyroscope.csv); its duration, s.

    Args:
        path: output .zip (or folder).
        segment: :class:`~phonenav.io.phyphox_remote.Segment`.
        start_unix: unix time of the experiment's start (meta/time.csv), or None (now).
        meta: the phone's ``/meta`` answer (written as meta/device.csv).
    """
    from ..data import ImuData, RecordingError, align_streams
    from ..io import write_recording

    (ta, a), (tg, w) = (segment.streams[r].arrays() for r in ("accel", "gyro"))
    if len(ta) < 2 or len(tg) < 2:
        raise RecordingError(path, f"nothing to save: {len(ta)} accelerometer and {len(tg)} gyroscope samples "
                                   "were received")
    imu = align_streams(ta, a, tg, w, meta={"source": path}) if ta[-1] > tg[0] and tg[-1] > ta[0] else \
        ImuData(ta, a, a * 0.0, meta={"source": path})
    brand = str(meta.get("deviceBrand") or "")
    write_recording(path, imu, "phyphox", streams={"accel": (ta, a), "gyro": (tg, w)},
                    start_time_unix=start_unix or time.time(), platform="ios" if brand.lower() == "apple" else "android",
                    device_meta=meta or {})
    return float(max(ta[-1], tg[-1]) - min(ta[0], tg[0]))


def _check_args(args):
    """The validated ``(host, port, out)``; UsageError/RecordingError for anything wrong, before connecting."""
    from ..data import RecordingError
    from ..io.paths import check_output
    from ..io.phyphox_remote import parse_address
    from .common import protect_outputs
    from .main import UsageError
    from .numbers import check_number

    try:
        host, port = parse_address(args.phyphox)
    except ValueError as exc:
        raise UsageError(f"--phyphox {exc}") from None
    if args.shape in ("rectangle", "box") and args.rests is not None:
        raise UsageError(f"--rests is for a polygon or a path; the {args.shape} has its own count")
    if args.rests is not None and not (4 if args.shape == "polygon" else 2) <= args.rests <= 1000:
        raise UsageError(f"--rests {args.rests}: the {args.shape} needs at least {4 if args.shape == 'polygon' else 2}"
                         " (at most 1000)")
    check_number(args.poll, "--poll", 0.0, 60.0, "s")
    check_number(args.timeout, "--timeout", 0.0, 600.0, "s", lo_open=True)
    check_number(args.give_up, "--give-up", 0.0, 86400.0, "s", lo_open=True)
    args.out = args.out or default_out()
    if os.path.lexists(args.out):
        raise UsageError(f"--out {args.out}: exists; give a new file name (a recording is never written over)")
    part = journal_path(args.out)
    if os.path.lexists(part):
        raise RecordingError(args.out, f"--out: {part} exists (an earlier session's data? phonenav measure reads it); "
                                       "move it away or choose another --out")
    check_output(args.out, [], "--out", recording=True, must_exist_folder=True)
    if args.json and os.path.realpath(args.json) == os.path.realpath(args.out):
        raise UsageError(f"--json {args.json}: that is where the recording goes (--out); choose another file")
    if args.report and os.path.realpath(args.report) == os.path.realpath(args.out):
        raise UsageError(f"--report {args.report}: that is where the recording goes (--out); choose another folder")
    from .common import MEASURE_REPORT_FILES
    from .measure import check_measure_options

    args.gravity = check_measure_options(args, args.shape)
    protect_outputs(args, ("profile",), ("out", "json", "report"), recordings=("out",), folders=("report",),
                    folder_files={"report": MEASURE_REPORT_FILES}, labels={"out": "--out"})
    return host, port


def run(args) -> int:
    """Run ``phonenav record``; 0 on success (bad input raises UsageError/RecordingError: exit 2;
    SIGTERM: what came is saved, exit 143).

    Args:
        args: the parsed command line.
    """
    from ..data import RecordingError
    from ..io.phyphox_remote import PhyphoxClient
    from .common import load_profile
    from .main import Terminated
    from .measure import measure_file, write_outputs

    host, port = _check_args(args)
    out = args.out
    profile = load_profile(args.profile)
    say = _Say()
    rec = Recorder(PhyphoxClient(host, port, args.timeout), args.shape, profile, args.rests, args.poll,
                   args.give_up, say, out=out)
    why = "error"
    try:
        rec.connect()
        from ..live import corner_labels

        if not rec.gave_up:
            say(f"put the phone screen up on corner {corner_labels(args.shape, 1)[0]} and hold it still "
                f"(receiving into {journal_path(out)})")
        why = rec.record()
    except Terminated:
        why = "terminated"
        raise
    finally:
        saved = rec.save(out) if rec.reader is not None else []
        for path, seconds in saved[:-1]:
            say(f"saved the data before a restart to {path} ({seconds:.1f} s)")
        if saved:
            c = rec.client
            say(f"saved {saved[-1][0]} ({saved[-1][1]:.1f} s; {c.requests} requests, "
                f"{c.bytes_received / 1e3:.0f} kB received)")
        elif rec.reader is not None:
            say("nothing was received: no recording saved")
    if why == "terminated":
        raise Terminated()
    c = rec.client
    if why in ("gave-up", "ended"):
        where = f"what was received is saved in {', '.join(p for p, _ in saved)}" if saved else "nothing was received"
        reason = f"lost the phone ({rec.last_problem})" if why == "gave-up" else rec.ended
        raise RecordingError(c.label, f"{reason}; {where}")
    if not saved:
        raise RecordingError(c.label, "nothing was received: is the experiment measuring on the phone?")
    if args.no_measure:
        return 0
    m = measure_file(out, args.shape, profile, progress=False, lever_arm=args.lever_arm,
                     placement_sigma=args.placement_sigma, gravity=args.gravity)
    print(m.summary())
    write_outputs(m, "record", args, out, profile)
    return 0


__all__ = ["register", "run", "Recorder", "save_segment", "default_out", "journal_path"]
