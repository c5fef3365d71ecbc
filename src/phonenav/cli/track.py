"""``phonenav track RECORDING --mount foot|hand|table``: the whole trajectory of a walk or a path.

Reads the recording (folder, .zip or CSV; format detected), finds the stances (foot) or rests
(hand, table), runs the filter and smoother (:func:`phonenav.track.track`), prints a summary and
optionally writes the JSON, the smoothed trajectory as CSV and the report (``index.html`` and figures).
"""

from __future__ import annotations

import os

import numpy as np

from ..data import RecordingError
from .common import add_reader_options, load_profile, protect_outputs, reader_options

from ..api import TRACK_MAX_GAP_S  # noqa: F401 - time steps a walk bridges, s (benchmarks import it from here)

#: Largest --zupt-speed, m/s (a foot at stance moves far slower; a walk is ~1.4 m/s).
MAX_ZUPT_SPEED = 10.0

CSV_COLUMNS = [("t", "s"), ("x", "m"), ("y", "m"), ("z", "m"), ("vx", "m/s"), ("vy", "m/s"), ("vz", "m/s"),
               ("roll", "deg"), ("pitch", "deg"), ("yaw", "deg"),
               ("sigma_x", "m"), ("sigma_y", "m"), ("sigma_z", "m"),
               ("sigma_vx", "m/s"), ("sigma_vy", "m/s"), ("sigma_vz", "m/s"),
               ("sigma_roll", "deg"), ("sigma_pitch", "deg"), ("sigma_yaw", "deg")]


def register(sub) -> None:
    """Add the ``track`` sub-command to the sub-parsers.

    Args:
        sub: the ``add_subparsers()`` object of the ``phonenav`` parser.
    """
    p = sub.add_parser("track", help="track a walk (IMU on a foot) or a path with stops (phone in hand / on a table)",
                       description="Navigate a whole recording: distance walked, final displacement (a loop's "
                                   "closure error) +- sigma, the smoothed trajectory. Axes: x = the sensor's right "
                                   "at the first rest, z up (no magnetometer: not east/north).")
    p.add_argument("recording", metavar="RECORDING", help="IMU export: folder, .zip or CSV file")
    p.add_argument("--mount", choices=["foot", "hand", "table"], required=True,
                   help="foot: IMU on a shoe (stances); hand: phone carried with stops; table: slid with stops")
    p.add_argument("--json", metavar="OUT", help="write the result as JSON")
    p.add_argument("--csv", metavar="OUT", help="write the smoothed trajectory (one row per sample) as CSV")
    p.add_argument("--report", metavar="DIR", help="write index.html and its figures (PNG) to DIR")
    p.add_argument("--profile", metavar="SENSOR", default=None,
                   help="sensor profile: a JSON file (phonenav characterize) or a preset name (default: a foot IMU "
                        "for --mount foot, smartphone otherwise)")
    p.add_argument("--rate", metavar="HZ", type=float, help="resample to this rate (or the rate of a file without times)")
    p.add_argument("--level-floor", choices=["auto", "on", "off"], default="off",
                   help="hold every stance at the first one's height: off (default: a gentle ramp looks level), "
                        "auto (when the unaided stances show no step), on")
    p.add_argument("--zupt-speed", metavar="M/S", type=float, default=None,
                   help="foot: no zero-velocity update where the foot may move faster than this (default 0.05 m/s)")
    p.add_argument("--heading-hold", action="store_true", help="hold the heading within each stance (off by default)")
    add_reader_options(p)
    p.set_defaults(func=run)


def trajectory_table(res) -> np.ndarray:
    """(N, 19) columns of :data:`CSV_COLUMNS` (angles in degrees) from a TrackResult.

    Args:
        res: a :class:`~phonenav.track.TrackResult`.
    """
    return np.column_stack([res.t, res.p, res.v, np.degrees(res.euler), res.std_p, res.std_v,
                            np.degrees(res.std_euler)])


def write_csv(path: str, res) -> None:
    """The smoothed trajectory as CSV with a ``name (unit)`` header.

    Args:
        path: output file.
        res: a :class:`~phonenav.track.TrackResult`.
    """
    from ..io.outputs import atomic_file

    header = ",".join(f"{n} ({u})" for n, u in CSV_COLUMNS)
    with atomic_file(path, "w", newline="") as fh:
        np.savetxt(fh, trajectory_table(res), delimiter=",", header=header, comments="", fmt="%.6f")


def summary_lines(res, source: str = "") -> list[str]:
    """The human summary of a TrackResult.

    Args:
        res: a :class:`~phonenav.track.TrackResult`.
        source: the recording's name for the first line.
    """
    from ..data import notice_lines

    d = res.final_displacement
    lines = [f"{source}: {res.mount}, {res.duration_s:.1f} s, {len(res.rests)} "
             f"{'stances' if res.mount == 'foot' else 'rests'}, profile {getattr(res.profile, 'name', res.profile)}",
             f"  distance (horizontal)  {res.distance_m:9.2f} m",
             f"  final displacement     {np.linalg.norm(d):9.3f} m  +- {res.final_sigma:.3f} m  "
             f"(x {d[0]:+.3f}, y {d[1]:+.3f}, z {d[2]:+.3f} m)",
             f"  closure (horizontal)   {np.hypot(d[0], d[1]):9.3f} m  +- {res.closure_sigma:.3f} m (RMS sigma)",
             f"  farthest from start    {res.farthest[1]:9.2f} m",
             f"  stance velocity sigma  {res.zupt_sigma * 100:9.2f} cm/s",
             "  axes: x = the sensor's right at the first rest, z up (no magnetometer: not east/north)"]
    if not res.reliable:
        lines.append("  NOT RELIABLE: see the notices marked unreliable")
    lines += notice_lines(res.warnings)
    return lines


def run(args) -> int:
    """Run ``phonenav track``: read, track, print the summary, write the requested outputs.

    A bad recording raises :class:`~phonenav.data.RecordingError` naming the file (the CLI's
    main turns it into one line and exit 2).

    Args:
        args: the parsed arguments (``recording``, ``mount``, ``json``, ``csv``, ``report``,
            ``profile``, ``rate``, ``level_floor``, ``zupt_speed``, ``heading_hold`` and the reader
            options).

    Returns:
        The exit code, 0.
    """
    from ..io import read_recording, write_json
    from ..track import TrackConfig, track

    from .main import UsageError
    from .measure import MAX_RATE_HZ, MIN_RATE_HZ

    if args.rate is not None and not (MIN_RATE_HZ <= args.rate <= MAX_RATE_HZ):
        raise UsageError(f"--rate {args.rate:g}: give a sample rate from {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz")
    if args.zupt_speed is not None and not 0 < args.zupt_speed <= MAX_ZUPT_SPEED:
        raise UsageError(f"--zupt-speed {args.zupt_speed:g}: must be > 0 and at most {MAX_ZUPT_SPEED:g} m/s")
    protect_outputs(args, ("recording", "profile"), ("json", "csv", "report"), folder_files={"report": ("index.html", "*.png")})
    profile = load_profile(args.profile) if args.profile else None
    opts = reader_options(args)
    if args.rate is not None:
        opts = opts.with_(rate_hz=args.rate)
    if opts.max_gap is None:
        opts = opts.with_(max_gap=TRACK_MAX_GAP_S)
    imu = read_recording(args.recording, opts)  # duplicated rows dropped, short drop-outs bridged
    cfg = TrackConfig(level_floor=args.level_floor, heading_hold=args.heading_hold)
    if args.zupt_speed is not None:
        from dataclasses import replace

        cfg = replace(cfg, stance=replace(cfg.stance, zupt_speed=float(args.zupt_speed)))
    from ..jit import TRACK, compiling

    try:
        with compiling(TRACK):
            res = track(imu, args.mount, profile, cfg)
    except RecordingError as exc:
        raise RecordingError(args.recording, exc.problem) from None
    print("\n".join(summary_lines(res, args.recording)))
    if args.json:
        from ..provenance import with_metadata
        from .common import input_ref, metadata_block, profile_entry

        used = getattr(res, "profile", None)
        block = metadata_block("track", args, inputs=[input_ref("recording", args.recording)],
                               profile=profile_entry(args.profile or getattr(used, "name", "custom"), used or profile),
                               drop=("recording", "json", "csv", "report", "profile"))
        write_json(args.json, with_metadata(block, res.to_json_dict()))
        print(f"wrote {args.json}")
    if args.csv:
        write_csv(args.csv, res)
        print(f"wrote {args.csv}")
    if args.report:
        from ..io.outputs import staged_folder
        from ..report_track import write_report
        from .common import in_final

        with staged_folder(args.report) as tmp:
            index = write_report(tmp, res, f"phonenav track: {os.path.basename(os.fsdecode(args.recording))}")
        print(f"wrote {in_final(index, tmp, args.report)}")
    return 0


__all__ = ["register", "run", "write_csv", "trajectory_table", "summary_lines"]
