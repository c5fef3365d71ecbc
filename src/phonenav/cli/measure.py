"""``phonenav measure RECORDING``: sides, area and volume of an object, each with 1-sigma.

Reads the recording (folder, .zip or CSV; format detected), finds the rests, runs the
filter and smoother and fits the shape (:func:`phonenav.measure.measure`); prints a summary,
optionally writes the ``measure`` JSON (its schema: ``data_files/schema/measure.json``) and an HTML
report.
"""

from __future__ import annotations

import math
import os
import sys

from ..data import RecordingError
from ..shapes import NAMES
from .common import add_reader_options, load_profile, protect_outputs, reader_options

#: The range of --rate, Hz (phones log 10-500 Hz; above 10 kHz only memory would grow).
MIN_RATE_HZ, MAX_RATE_HZ = 1.0, 10000.0

#: Show a progress bar for recordings longer than this (s), when stderr is a terminal.
PROGRESS_MIN_S = 20.0


def add_measure_options(p, profile_help: str = "") -> None:
    """Add the options that shape a measurement (``measure`` and ``record`` share them): ``--json``,
    ``--report``, ``--profile``, ``--lever-arm``, ``--placement-sigma`` and local gravity
    (``--latitude``, ``--height``, ``--g``).

    Args:
        p: an ``argparse`` parser.
        profile_help: words added to ``--profile``'s help.
    """
    from ..sensors import DEFAULT_PROFILE

    p.add_argument("--json", metavar="OUT", help="write the measurement as JSON")
    p.add_argument("--report", metavar="DIR", help="write figures and index.html to DIR")
    p.add_argument("--profile", metavar="SENSOR", default=DEFAULT_PROFILE,
                   help="sensor profile: a JSON file (phonenav calibrate / characterize) or a preset name "
                   "(default uncalibrated-phone: datasheet-typical errors of a phone nobody calibrated)" + profile_help)
    p.add_argument("--lever-arm", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="from the phone's point that touches the corners to its IMU, m, phone axes "
                        "(x right, y up the screen, z out of it); corrects corners for heading changes")
    p.add_argument("--placement-sigma", type=float, default=0.0, metavar="M",
                   help="1-sigma of placing the phone on each corner by hand, m (default 0; e.g. 0.001)")
    g = p.add_argument_group("local gravity (default: the rests' own |f|)")
    g.add_argument("--latitude", type=float, metavar="DEG", help="geodetic latitude of the site, deg (WGS-84 normal gravity)")
    g.add_argument("--height", type=float, metavar="M", help="height above sea level, m (free-air correction; default 0)")
    g.add_argument("--g", type=float, metavar="M/S2", help="local gravity itself, m/s^2")


def check_measure_options(args, shape: str):
    """The local gravity of ``args`` (m/s^2, or None), after checking every measurement option
    (UsageError: one line, before any work).

    Args:
        args: the parsed command line (:func:`add_measure_options`).
        shape: the shape measured.
    """
    from ..measure import MeasureConfig
    from .main import UsageError
    from .numbers import gravity_from_args

    gravity, _ = gravity_from_args(args)
    try:
        MeasureConfig(shape=shape, lever_arm=args.lever_arm, placement_sigma=args.placement_sigma, gravity=gravity)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return gravity


def write_outputs(m, command: str, args, recording, profile) -> None:
    """Write ``--json`` (with its metadata) and ``--report`` of measurement ``m``, saying where.

    Args:
        m: the :class:`~phonenav.measure.MeasureResult`.
        command: ``measure`` or ``record``.
        args: the parsed command line.
        recording: the recording measured.
        profile: the loaded profile (``args.profile`` names it).
    """
    from ..io import write_json
    from ..io.outputs import staged_folder
    from .common import in_final

    if args.json:
        write_json(args.json, measure_output(m, command, args, recording, args.profile, profile))
        print(f"wrote {args.json}")
    if args.report:
        from ..report import write_report

        with staged_folder(args.report) as tmp:
            index = write_report(tmp, m, title=f"phonenav {command}: {os.path.basename(os.fsdecode(recording))}")
        print(f"wrote {in_final(index, tmp, args.report)}")


def register(sub) -> None:
    """Add the ``measure`` sub-command to the sub-parsers.

    Args:
        sub: the ``add_subparsers()`` object of the ``phonenav`` parser.
    """
    p = sub.add_parser("measure", help="measure an object from a recording (sides, area, volume +- sigma)",
                       description="Measure an object from a phone IMU recording: rest the phone ~2 s on "
                                   "each corner (rectangle: A B C D A; box: then the floor corner below A).")
    p.add_argument("recording", metavar="RECORDING", help="phone export: folder, .zip or CSV file")
    p.add_argument("--shape", choices=NAMES, default="rectangle",
                   help="rectangle (5 rests, default), box (6), polygon (closed, >= 4), path (>= 2)")
    add_measure_options(p)
    p.add_argument("--rate", metavar="HZ", type=float, help="resample to this rate (or the rate of a file without times)")
    add_reader_options(p)
    p.set_defaults(func=run)


class _Progress:
    """A tqdm bar fed by ``progress(stage, fraction)``, ``progress(fraction)`` or ``progress(done, total)``."""

    def __init__(self, enabled: bool, desc: str = "filtering"):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=1000, desc=desc, file=sys.stderr, leave=False,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

    def __call__(self, *args):
        if self.bar is None or not args:
            return
        if isinstance(args[0], str):  # progress(stage, fraction)
            self.bar.set_description_str(args[0], refresh=False)
            frac = float(args[1]) if len(args) > 1 else 0.0
        else:  # progress(fraction) or progress(done, total)
            frac = args[0] / args[1] if len(args) >= 2 and args[1] else float(args[0])
        n = int(round(min(max(frac, 0.0), 1.0) * 1000))
        if n > self.bar.n:
            self.bar.update(n - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def measure_file(path: str, shape: str, profile, rate_hz: float | None = None, progress: bool | None = None,
                 read_options=None, lever_arm=None, placement_sigma: float = 0.0, gravity: float | None = None):
    """:func:`phonenav.measure.measure` of ``path`` with a progress bar on a terminal for long recordings.

    Args:
        path: the recording.
        shape: shape name.
        profile: a SensorProfile.
        rate_hz: resample to this rate (or the rate of a file without times), Hz.
        progress: force the progress bar on or off (None: on a terminal, for long recordings).
        read_options: further reader options (:class:`phonenav.io.ReadOptions`).
        lever_arm: (3,) m, phone axes, or None.
        placement_sigma: corner-placement 1-sigma, m.
        gravity: local gravity, m/s^2 (None: the rests' own ``|f|``).
    """
    from ..io import ReadOptions, read_recording
    from ..jit import MEASURE, compiling
    from ..measure import MeasureConfig, measure
    from ..shapes import ShapeError
    from .main import UsageError

    options = read_options or ReadOptions()
    if rate_hz is not None and not (math.isfinite(rate_hz) and MIN_RATE_HZ <= rate_hz <= MAX_RATE_HZ):
        raise UsageError(f"--rate {rate_hz:g}: give a sample rate from {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz")
    if rate_hz is not None:
        options = options.with_(rate_hz=rate_hz)
    try:
        config = MeasureConfig(shape=shape, profile=profile, lever_arm=lever_arm, placement_sigma=placement_sigma,
                               read=options, gravity=gravity)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    imu = read_recording(path, options)
    show = progress if progress is not None else (sys.stderr.isatty() and imu.duration > PROGRESS_MIN_S)
    bar = _Progress(show)
    try:
        with compiling(MEASURE):
            result = measure(imu, config=config, progress=bar if show else None)
    except ShapeError as exc:
        raise RecordingError(path, str(exc)) from None
    finally:
        bar.close()
    result.source = path
    return result


def measure_output(m, command: str, args, recording, profile_spec, profile, shown_as=None) -> dict:
    """The ``measure`` JSON of result ``m`` with its metadata block (the recording hashed, the
    profile named, the options of ``args`` except output paths).

    Args:
        m: the :class:`~phonenav.measure.MeasureResult`.
        command: the command that measured (``measure``, ``record``, ``demo``).
        args: the parsed command line.
        recording: the recording's path.
        profile_spec: the profile as given (preset name or file).
        profile: the loaded profile.
        shown_as: the recording's path as the output names it (default ``recording``; the demo
            hashes its staged file and names the final one).
    """
    from ..provenance import FileRef, with_metadata
    from .common import input_ref, metadata_block, profile_entry

    ref = input_ref("recording", recording)
    if shown_as is not None:
        ref = FileRef(ref.role, os.fsdecode(shown_as), ref.sha256)
    block = metadata_block(command, args, inputs=[ref],
                           profile=profile_entry(profile_spec, profile),
                           drop=("recording", "json", "report", "out", "profile"))
    return with_metadata(block, m.to_dict())


def run(args) -> int:
    """Run ``phonenav measure``; returns the exit code.

    Args:
        args: the parsed arguments.
    """
    from .common import MEASURE_REPORT_FILES
    from .numbers import gravity_from_args

    protect_outputs(args, ("recording", "profile"), ("json", "report"), folder_files={"report": MEASURE_REPORT_FILES})
    profile = load_profile(args.profile)
    gravity, _ = gravity_from_args(args)
    m = measure_file(args.recording, args.shape, profile, args.rate, read_options=reader_options(args),
                     lever_arm=args.lever_arm, placement_sigma=args.placement_sigma, gravity=gravity)
    print(m.summary())
    write_outputs(m, "measure", args, args.recording, profile)
    return 0


__all__ = ["register", "run", "measure_file", "measure_output", "add_measure_options", "check_measure_options",
           "write_outputs"]
