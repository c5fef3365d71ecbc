"""``phonenav record --phyphox HOST[:PORT] --shape S``: record live from phyphox, guided, then measure.

Connects to the phone's phyphox remote interface, checks that the running experiment has an
accelerometer WITH gravity and a gyroscope (each with t, x, y, z buffers), clears and starts it,
reads the buffers incrementally (:class:`phonenav.phyphox_remote.StreamReader`: only new samples
each poll), and guides the user in the terminal with :class:`phonenav.live.RestTracker` ("hold
still on A ... A: still for 2.0 s - move to B ... rest A found (2.1 s)"). When the shape's rests
are in (or on Ctrl-C) it stops the phone, saves everything received as a phyphox zip (the layout
``phonenav measure`` reads: re-measuring the file gives the same result) and prints the measurement.

Network trouble (a phone that went to sleep, a Wi-Fi drop, a timeout) is retried with a message;
what was received is never dropped: on giving up, or when the experiment is restarted on the phone,
what was received so far is saved as well.
"""

from __future__ import annotations

import os
import sys
import time

from ..geometry import SHAPES

#: Keep reading this long after the last rest is long enough before stopping the phone, s.
TAIL_S = 0.3


def register(sub) -> None:
    """Add the ``record`` sub-command to the CLI.

    Args:
        sub: the ``argparse`` sub-parsers object of ``phonenav``.
    """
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
    p.add_argument("--json", metavar="OUT", help="write the measurement as JSON")
    p.add_argument("--profile", metavar="SENSOR", default="uncalibrated-phone",
                   help="sensor profile: a JSON file (phonenav calibrate / characterize) or a preset name "
                   "(default uncalibrated-phone, as measure)")
    p.add_argument("--poll", type=float, default=0.1, metavar="S", help="seconds between reads (default 0.1)")
    p.add_argument("--timeout", type=float, default=2.0, metavar="S", help="seconds to wait for each answer (default 2)")
    p.add_argument("--give-up", type=float, default=120.0, metavar="S",
                   help="stop retrying after the phone has not answered for this long, s (default 120)")
    p.add_argument("--no-measure", action="store_true", help="only record and save")
    p.set_defaults(func=run)


def default_out(now: float | None = None) -> str:
    """``phonenav-live-YYYYmmdd-HHMMSS.zip`` (local time) in the current folder.

    Args:
        now: unix time (default: now).
    """
    return time.strftime("phonenav-live-%Y%m%d-%H%M%S.zip", time.localtime(now))


class _Say:
    """Guidance lines with the recording time in front."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stdout

    def __call__(self, text: str, t: float | None = None) -> None:
        stamp = f"[{t:6.1f} s] " if t is not None else " " * 11
        print(stamp + text, file=self.stream, flush=True)


class Recorder:
    """One guided recording: the phone, the incremental reader, the rest tracker, the retry policy.

    Args:
        client: :class:`~phonenav.phyphox_remote.PhyphoxClient`.
        shape: the shape measured.
        profile: sensor profile for the rest detector.
        n_rests: rests to collect (polygon/path), or None.
        poll_s: seconds between reads.
        give_up_s: stop retrying after this long without an answer, s.
        say: where guidance goes (callable ``say(text, t)``).
        sleep: the sleep function (tests may pass a faster one).
    """

    def __init__(self, client, shape, profile, n_rests=None, poll_s=0.1, give_up_s=120.0, say=None, sleep=None):
        from ..live import RestTracker

        self.client, self.shape, self.profile, self.n_rests = client, shape, profile, n_rests
        self.poll_s, self.give_up_s = poll_s, give_up_s
        self.say = say or _Say()
        self.sleep = sleep or time.sleep
        self.reader = None
        self.tracker = RestTracker(shape, profile, n_rests)
        self.meta: dict = {}
        self.start_unix: float | None = None
        self.lags: list[float] = []
        self.outages = 0
        self.gave_up = False
        self.paused = False
        self.start_time_read = False

    def _retry(self, what, label: str):
        """Call ``what()`` until it answers; messages on trouble; None after ``give_up_s``."""
        from ..io.phyphox_remote import PhoneUnreachable

        first, wait, said = None, 0.25, False
        while True:
            try:
                out = what()
            except PhoneUnreachable as exc:
                now = time.monotonic()
                first = first or now
                if now - first > self.give_up_s:
                    self.say(f"the phone has not answered for {now - first:.0f} s ({exc}): giving up")
                    self.gave_up = True
                    return None
                if not said:
                    self.outages += 1
                    kept = self.reader.current.duration if self.reader else 0.0
                    self.say(f"{label}: the phone does not answer ({exc}); retrying (is it asleep or off the "
                             f"Wi-Fi? keep phyphox open); the {kept:.1f} s received are kept")
                    said = True
                self.sleep(wait)
                wait = min(wait * 2, 2.0)
                continue
            if said:
                self.say(f"the phone answers again after {time.monotonic() - first:.1f} s; nothing was lost")
            return out

    def connect(self):
        """Check the experiment's buffers, read the device, clear and start the measurement."""
        from ..io.phyphox_remote import StreamReader, find_streams

        config = self._retry(self.client.config, "connecting")
        if config is None:
            from ..data import RecordingError

            raise RecordingError(self.client.label, "no answer: is remote access on, and is this computer on the "
                                                    "same Wi-Fi as the phone?")
        specs = find_streams(config, self.client.label)
        title = config.get("localTitle") or config.get("title")
        try:
            self.meta = self.client.meta() or {}
        except Exception:  # noqa: BLE001 - /meta is optional (phyphox < 1.1.8)
            self.meta = {}
        device = " ".join(p for p in (self.meta.get("deviceBrand"), self.meta.get("deviceModel")) if p)
        self.say(f"connected to {self.client.label}: '{title}'" + (f" on {device}" if device else ""))
        self.reader = StreamReader(self.client, specs)
        self.tracker.warm_up()
        self._retry(lambda: self.client.control("clear"), "clearing")
        ok = self._retry(lambda: self.client.control("start"), "starting")
        if not ok:
            self.say("the phone did not start the measurement: press play in phyphox")
        self.start_unix = time.time()

    def _start_time(self) -> None:
        try:
            events = self.client.time()
            start = [e for e in events if isinstance(e, dict) and e.get("event") == "START"]
            if start:
                self.start_unix = float(start[0]["systemTime"]) - float(start[0].get("experimentTime", 0.0))
        except Exception:  # noqa: BLE001 - /time is optional (phyphox < 1.1.8)
            pass

    def _arrays(self):
        (ta, a), (tg, w) = (self.reader.current.streams[r].arrays() for r in ("accel", "gyro"))
        return ta, a, tg, w

    def step(self) -> bool:
        """One read + tracker update; False when the recording should end (complete or given up)."""
        from ..live import RestTracker

        poll = self._retry(self.reader.poll, "reading")
        if poll is None:
            return False
        if poll.restarted:
            old = self.reader.finished[-1].duration if self.reader.finished else 0.0
            self.say(f"the experiment was restarted on the phone: starting over on A (the {old:.1f} s before "
                     "are kept and saved separately)")
            self.tracker = RestTracker(self.shape, self.profile, self.n_rests)
        if not poll.measuring and not self.paused:
            self.paused = True
            self.say("the phone is not measuring: press play in phyphox")
        elif poll.measuring and self.paused:
            self.paused = False
            self.say("measuring again")
        if any(poll.new.values()):
            ta, a, tg, w = self._arrays()
            for ev in self.tracker.update(ta, a, tg, w):
                self.say(ev.message, ev.t)
        return not self.tracker.complete

    def record(self) -> str:
        """Read until the rests are complete, Ctrl-C or giving up; stop the phone. Returns why it ended."""
        why = "complete"
        try:
            while True:
                t_poll = time.monotonic()
                if not self.step():
                    why = "gave-up" if self.gave_up else "complete"
                    break
                if not self.start_time_read and self.reader.current.streams["accel"].count:
                    self.start_time_read = True
                    self._start_time()
                self.sleep(max(self.poll_s - (time.monotonic() - t_poll), 0.0))
            if why == "complete":
                t_end = time.monotonic() + TAIL_S
                while time.monotonic() < t_end and not self.gave_up:
                    self.step()
                    self.sleep(self.poll_s)
        except KeyboardInterrupt:
            why = "interrupted"
            self.say("stopped (Ctrl-C)")
        if not self.gave_up:
            try:
                self._retry(lambda: self.client.control("stop"), "stopping")
                self._retry(self.reader.poll, "reading the last samples")
            except KeyboardInterrupt:
                pass
        return why


def save_segment(path: str, segment, start_unix: float | None, meta: dict) -> float:
    """Write one segment's streams as a phyphox zip (Accelerometer.csv + Gyroscope.csv); its duration, s.

    Args:
        path: output .zip (or folder).
        segment: :class:`~phonenav.phyphox_remote.Segment`.
        start_unix: unix time of the experiment's start (meta/time.csv), or None (now).
        meta: the phone's ``/meta`` answer (device model and brand).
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
                    start_time_unix=start_unix or time.time(), device=meta.get("deviceModel") or None,
                    platform="ios" if brand.lower() == "apple" else "android")
    return float(max(ta[-1], tg[-1]) - min(ta[0], tg[0]))


def run(args) -> int:
    """Run ``phonenav record``; 0 on success (bad input raises UsageError/RecordingError: exit 2).

    Args:
        args: the parsed command line.
    """
    from ..io.phyphox_remote import PhyphoxClient, parse_address
    from ..io import write_json
    from .common import load_profile
    from .main import UsageError
    from .measure import measure_file

    try:
        host, port = parse_address(args.phyphox)
    except ValueError as exc:
        raise UsageError(f"--phyphox {exc}") from None
    if args.shape in ("rectangle", "box") and args.rests is not None:
        raise UsageError(f"--rests is for a polygon or a path; the {args.shape} has its own count")
    if args.rests is not None and args.rests < (4 if args.shape == "polygon" else 2):
        raise UsageError(f"--rests {args.rests}: the {args.shape} needs at least {4 if args.shape == 'polygon' else 2}")
    if args.poll < 0 or args.timeout <= 0:
        raise UsageError("--poll must be >= 0 s and --timeout > 0 s")
    out = args.out or default_out()
    if os.path.exists(out):
        raise UsageError(f"--out {out}: exists; give a new file name (a recording is never written over)")
    if args.json and os.path.realpath(args.json) == os.path.realpath(out):
        raise UsageError(f"--json {args.json}: that is where the recording goes (--out); choose another file")
    profile = load_profile(args.profile)
    say = _Say()
    rec = Recorder(PhyphoxClient(host, port, args.timeout), args.shape, profile, args.rests, args.poll,
                   args.give_up, say)
    rec.connect()
    from ..live import corner_labels

    say(f"put the phone screen up on corner {corner_labels(args.shape, 1)[0]} and hold it still")
    why = rec.record()
    for k, seg in enumerate(rec.reader.finished, 1):
        root, ext = os.path.splitext(out)
        extra = f"{root}.restart-{k}{ext or '.zip'}"
        if seg.duration > 0 and not os.path.exists(extra):
            save_segment(extra, seg, rec.start_unix, rec.meta)
            say(f"saved the data before restart {k} to {extra} ({seg.duration:.1f} s)")
    seconds = save_segment(out, rec.reader.current, rec.start_unix, rec.meta)
    c = rec.client
    say(f"saved {out} ({seconds:.1f} s; {c.requests} requests, {c.bytes_received / 1e3:.0f} kB received)")
    if why == "gave-up":
        from ..data import RecordingError

        raise RecordingError(c.label, f"lost the phone; what was received is saved in {out}")
    if args.no_measure:
        return 0
    m = measure_file(out, args.shape, profile, progress=False)
    print(m.summary())
    if args.json:
        write_json(args.json, m.to_json())
        print(f"wrote {args.json}")
    return 0


__all__ = ["register", "run", "Recorder", "save_segment", "default_out"]
