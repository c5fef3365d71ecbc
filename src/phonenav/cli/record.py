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
import sys
import time

from ..geometry import SHAPES
from ..live import Recorder  # noqa: F401 - the session's logic (re-exported for the benchmarks)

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


def segment_names(out: str, n: int) -> list[str]:
    """Where ``n`` segments go: the last to ``out``, the earlier ones to ``OUT.restart-K.zip`` (the next
    free K, its journal folder free too).

    Args:
        out: the recording path.
        n: the number of segments.
    """
    root, ext = os.path.splitext(out)
    names, k = [], 0
    for _ in range(max(n - 1, 0)):
        while True:
            k += 1
            extra = f"{root}.restart-{k}{ext or '.zip'}"
            if not os.path.lexists(extra) and not os.path.lexists(journal_path(extra)):
                break
        names.append(extra)
    return names + [out] if n else []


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
    from ..io.writers import PhyphoxJournal

    def journal(k, meta, start_unix, ios):
        return PhyphoxJournal(journal_path(out, k), meta, start_unix, ios=ios)

    rec = Recorder(PhyphoxClient(host, port, args.timeout), args.shape, profile, args.rests, args.poll,
                   args.give_up, say, journal=journal, terminated=Terminated)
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
        segments = rec.reader.segments if rec.reader is not None else []
        saved = rec.save(segment_names(out, len(segments)), save_segment) if segments else []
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


__all__ = ["register", "run", "Recorder", "save_segment", "segment_names", "default_out", "journal_path"]
