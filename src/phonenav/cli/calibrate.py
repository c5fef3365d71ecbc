"""``phonenav calibrate RECORDING [--json OUT] [--profile-out OUT] [--corrected OUT]``: multi-position calibration.

The phone rests (>= 2 s each) in 6 or more orientations, e.g. on each face. Estimates the
accelerometer bias, scale factors (and misalignment when the poses allow) against |g|, and the
gyro bias; writes the correction (JSON, applicable to any recording of this phone), a calibrated
sensor profile and optionally the corrected recording.
"""

from __future__ import annotations

import numpy as np

from ..characterize import AXES, DEG, G0, calibrate_multiposition
from ..io import read_recording, write_json, write_profile, write_recording
from .common import add_profile_out, add_reader_options, load_profile, protect_outputs, reader_options, say_deprecated
from .numbers import check_number, gravity_from_args


def register(subparsers) -> None:
    """Add the ``calibrate`` sub-command.

    Args:
        subparsers: the ``add_subparsers()`` object of the main parser.
    """
    p = subparsers.add_parser(
        "calibrate",
        help="multi-position calibration: accelerometer bias/scale/misalignment and gyro bias",
        description="Calibrate from a recording with the phone resting (>= 2 s each) in 6 or more orientations, "
        "e.g. on each face; add tilted poses (on edges) to observe the misalignment too.",
    )
    p.add_argument("recording", help="phone export: folder, .zip or CSV (format detected)")
    p.add_argument("--json", metavar="OUT", help="write the calibration (correction + sigmas) as JSON")
    add_profile_out(p, "write the calibrated sensor profile (JSON)")
    p.add_argument("--corrected", metavar="OUT", help="write the corrected recording (phonenav format)")
    p.add_argument("--base", default="uncalibrated-phone",
                   help="preset or profile JSON whose noise model the calibrated profile keeps (default: uncalibrated-phone)")
    p.add_argument("--model", choices=("auto", "diag", "full"), default="auto", help="accelerometer model (default: auto)")
    p.add_argument("--min-rest", type=float, default=2.0, help="shortest rest counted as a pose, s (default 2)")
    add_reader_options(p)
    g = p.add_argument_group("local gravity (sets the scale; default: latitude unknown, 9.8062 +- 0.026 m/s^2)")
    g.add_argument("--latitude", type=float, metavar="DEG", help="geodetic latitude of the site, deg (WGS-84 normal gravity)")
    g.add_argument("--height", type=float, metavar="M", help="height above sea level, m (free-air correction; default 0)")
    g.add_argument("--g", type=float, metavar="M/S2", help="local gravity itself, m/s^2 (e.g. from a gravity map)")
    p.set_defaults(func=run)


def summary(cal, source: str) -> str:
    """The human summary table (mg, ppm, mrad, deg/h).

    Args:
        cal: the :class:`~phonenav.characterize.Calibration`.
        source: the recording's name.
    """
    lines = [
        f"phonenav calibrate: {source}",
        f"  {cal.n_poses} poses, model '{cal.model}', residual |f| - g: {cal.residual_rms * 1e3 / G0:.3g} mg rms, "
        f"against g = {cal.g:.5f} +- {cal.g_sigma:.2g} m/s^2",
        "",
        f"  {'':28s}{'x':>18s}{'y':>18s}{'z':>18s}",
    ]

    def row(label, v, s, scale, f="{:>10.4g} +-{:<6.2g}"):
        lines.append(f"  {label:28s}" + "".join(f.format(a * scale, b * scale) for a, b in zip(v, s)))

    row("accel bias (mg)", cal.accel_bias, cal.accel_bias_sigma, 1e3 / G0)
    row("accel scale error (ppm)", 1 / np.diag(cal.accel_T) - 1, np.diag(cal.accel_T_sigma), 1e6, "{:>10.0f} +-{:<6.0f}")
    if cal.model == "full":
        iu = [(0, 1), (0, 2), (1, 2)]
        lines.append(
            "  accel misalignment (mrad)   "
            + "".join(f"{AXES[i]}{AXES[j]}: {cal.accel_T[i, j] * 1e3:.3g} +- {cal.accel_T_sigma[i, j] * 1e3:.2g}   " for i, j in iu)
        )
    row("gyro bias (deg/h)", cal.gyro_bias, cal.gyro_bias_sigma, DEG * 3600)
    if np.isfinite(getattr(cal, "accel_gyro_offset_sigma", np.inf)):
        lines.append(f"  {'accel-gyro time offset (ms)':28s}{cal.accel_gyro_offset * 1e3:>10.2f} +-{cal.accel_gyro_offset_sigma * 1e3:<6.2g}"
                     "(gyro stamp minus accelerometer stamp)")
    lines.append("")
    lines += [f"  note: {n}" for n in cal.notes]
    return "\n".join(lines)


def run(args) -> int:
    """Run ``phonenav calibrate``; returns the exit code (bad input raises, and the CLI prints one line, exit 2).

    Args:
        args: the parsed arguments.
    """
    check_number(args.min_rest, "--min-rest", 0.0, 600.0, "s", lo_open=True)
    g, g_sigma = gravity_from_args(args)
    say_deprecated(args, "calibrate")
    protect_outputs(args, ("recording", "base"), ("json", "profile_out", "corrected"), recordings=("corrected",),
                    folders=(), kinds={"profile_out": ".json"})
    base = load_profile(args.base, "--base")
    imu = read_recording(args.recording, reader_options(args))
    cal = calibrate_multiposition(imu, g=g, min_rest_s=args.min_rest, model=args.model, g_sigma=g_sigma)
    print(summary(cal, args.recording))
    if args.json:
        from ..provenance import with_metadata
        from .common import input_ref, metadata_block, profile_entry

        block = metadata_block("calibrate", args, inputs=[input_ref("recording", args.recording)],
                               profile=profile_entry(args.base, base),
                               drop=("recording", "json", "profile_out", "corrected", "base"))
        write_json(args.json, with_metadata(block, cal.to_dict()))
        print(f"\n  wrote {args.json}")
    if args.profile_out:
        write_profile(args.profile_out, cal.to_profile(base))
        print(f"  wrote calibrated sensor profile {args.profile_out} (measure --profile {args.profile_out} applies the correction)")
    if args.corrected:
        write_recording(args.corrected, cal.apply(imu), fmt="phonenav")
        print(f"  wrote corrected recording {args.corrected}")
    return 0
