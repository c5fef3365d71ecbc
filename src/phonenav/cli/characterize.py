"""``phonenav characterize RECORDING [--json OUT] [--report DIR] [--profile OUT]``: a phone lying still.

Reads the recording, checks that the phone did not move, measures bias, noise density, bias
instability, rate random walk (and temperature dependence when there is a temperature channel),
prints a summary table in datasheet units, and writes the JSON result, a sensor profile for
``simulate``/``measure --profile`` and figures.
"""

from __future__ import annotations

import os

import numpy as np

from ..characterize import AXES, DEG, G0, characterize, integrated_spread
from ..data import RecordingError
from ..io import read_recording, write_json, write_profile
from .common import add_reader_options, load_profile, protect_outputs, reader_options
from .numbers import check_number, gravity_from_args


def register(subparsers) -> None:
    """Add the ``characterize`` sub-command.

    Args:
        subparsers: the ``add_subparsers()`` object of the main parser.
    """
    p = subparsers.add_parser(
        "characterize",
        help="characterise the sensors of a phone lying still (bias, noise, Allan deviation, temperature)",
        description="Characterise a phone's accelerometer and gyro from a recording of the phone lying still "
        "(ideally 1-2 hours; at least 10 minutes). Writes JSON, a sensor profile and figures.",
    )
    p.add_argument("recording", help="phone export: folder, .zip or CSV (format detected)")
    p.add_argument("--json", metavar="OUT", help="write the result as JSON")
    p.add_argument("--report", metavar="DIR", help="write figures, the detailed JSON and the profile into DIR")
    p.add_argument("--profile", metavar="OUT", help="write the measured sensor profile (JSON) here (default: DIR/profile.json with --report)")
    p.add_argument("--base", default="smartphone", help="preset name or profile JSON whose values fill the fields not measured (default: smartphone)")
    p.add_argument("--name", help="name of the written profile")
    add_reader_options(p)
    g = p.add_argument_group("local gravity (for the accelerometer bias on the gravity axis; default 9.8062 m/s^2, latitude unknown)")
    g.add_argument("--latitude", type=float, metavar="DEG", help="geodetic latitude of the site, deg (WGS-84 normal gravity)")
    g.add_argument("--height", type=float, metavar="M", help="height above sea level, m (free-air correction; default 0)")
    g.add_argument("--g", type=float, metavar="M/S2", help="local gravity itself, m/s^2")
    p.add_argument("--window", type=float, default=10.0, help="window of the integrated-spread experiment, s (default 10)")
    p.set_defaults(func=run)


def _fmt3(v, scale=1.0, f="{:10.4g}") -> str:
    return "".join(f.format(x * scale) for x in v)


def summary(char, source: str, start_time_unix: float | None = None) -> str:
    """The human summary table (datasheet units).

    Args:
        char: the :class:`~phonenav.characterize.Characterization`.
        source: the recording's name.
        start_time_unix: when the recording started, Unix s (None: not known).
    """
    import time

    a, w = char.accel, char.gyro
    started = ("" if start_time_unix is None else
               ", started " + time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(start_time_unix)))
    lines = [
        f"phonenav characterize: {source}{started}",
        f"  {char.duration_s:.0f} s at {char.rate_hz:.1f} Hz, {char.n_samples} samples, gravity on {char.gravity_axis}",
        "",
        f"  {'':34s}{'x':>10s}{'y':>10s}{'z':>10s}",
    ]

    def row(label, vals, scale=1.0):
        if vals is None:
            cells = "       n/a" * 3
        else:
            cells = "".join("  not est." if v is None else f"{v * scale:10.4g}" for v in vals)
        lines.append(f"  {label:34s}" + cells)

    row("accel bias (mg)", a.bias, 1e3 / G0)
    row("  standard error (mg)", a.bias_se, 1e3 / G0)
    row("accel std (mg)", a.std, 1e3 / G0)
    row("accel noise density (ug/rtHz)", a.arr("white"), 1e6 / G0)
    row("  VRW (m/s/rt h)", a.arr("white"), 60.0)
    row("accel bias instability (ug)", a.arr("bias_instability"), 1e6 / G0)
    row("  Gauss-Markov fit sigma (ug)", a.arr("gm_sigma"), 1e6 / G0)
    row("  Gauss-Markov fit T (s)", a.arr("gm_tau"))
    rr = char._rrw(a)
    row("accel rate random walk (m/s^2/rt h)", rr, 60.0)
    row("gyro bias (deg/h)", w.bias, DEG * 3600)
    row("  standard error (deg/h)", w.bias_se, DEG * 3600)
    row("gyro std (deg/s)", w.std, DEG)
    row("gyro noise density (deg/s/rtHz)", w.arr("white"), DEG)
    row("  ARW (deg/rt h)", w.arr("white"), DEG * 60)
    row("gyro bias instability (deg/h)", w.arr("bias_instability"), DEG * 3600)
    row("  Gauss-Markov fit sigma (deg/h)", w.arr("gm_sigma"), DEG * 3600)
    row("  Gauss-Markov fit T (s)", w.arr("gm_tau"))
    rr = char._rrw(w)
    row("gyro rate random walk (deg/h/rt h)", rr, DEG * 3600 * 60)
    tf = char.temperature
    if tf is not None:
        lines.append("")
        lines.append(f"  temperature {tf.t_range_c[0]:.1f} .. {tf.t_range_c[1]:.1f} degC, bias regressed on {tf.window_s:.0f} s means:")
        for key, scale, unit in (("accel", 1e6 / G0, "ug/K"), ("gyro", DEG * 3600, "deg/h/K")):
            c, s, sig = getattr(tf, f"{key}_coeff"), getattr(tf, f"{key}_sigma"), getattr(tf, f"{key}_significant")
            cells = "".join(
                f"  {AXES[k]}: {c[k] * scale:.3g} +- {s[k] * scale:.2g}{' *' if sig[k] else ''}" for k in range(3)
            )
            lines.append(f"    {key} ({unit}):{cells}")
        lines.append("    (* significant: |coefficient| > 3 sigma)")
    else:
        lines.append("")
        lines.append("  no temperature channel: temperature dependence not analysed")
    if char.notes:
        lines.append("")
        lines += [f"  note: {m}" for m in char.notes]
    if char.warnings:
        lines.append("")
        for m in char.warnings:
            code = getattr(m, "code", None)
            kind = "note" if getattr(m, "severity", "warning") == "info" else "warning"
            lines.append(f"  {kind}: {m}" + (f" [{code}]" if code else ""))
    return "\n".join(lines)


def run(args) -> int:
    """Run ``phonenav characterize``; returns the exit code (bad input raises, and the CLI prints one line, exit 2).

    Args:
        args: the parsed arguments.
    """
    check_number(args.window, "--window", 0.0, 3600.0, "s", lo_open=True)
    g, _ = gravity_from_args(args)
    protect_outputs(args, ("recording", "base"), ("json", "profile", "report"))
    imu = read_recording(args.recording, reader_options(args))
    char = characterize(imu, g=g)
    print(summary(char, args.recording, imu.meta.get("start_time_unix")))
    base = load_profile(args.base, "--base")
    profile = char.to_profile(base, name=args.name)
    if args.json:
        write_json(args.json, char.to_json_dict())
        print(f"\n  wrote {args.json}")
    prof_path = args.profile or (os.path.join(args.report, "profile.json") if args.report else None)
    if prof_path:
        write_profile(prof_path, profile)
        print(f"  wrote sensor profile {prof_path} (use with --profile)")
    if args.report:
        from ..plots.characterize import save_all

        os.makedirs(args.report, exist_ok=True)
        try:
            spread = integrated_spread(imu, window_s=args.window, compensation=char.temperature_compensation)
        except RecordingError as exc:
            print(f"  integrated spread skipped: {exc.problem}")
            spread = None
        detail = char.to_detail_dict()
        if spread is not None:
            detail["integrated_spread"] = {k: np.asarray(v).tolist() for k, v in spread.items()}
        write_json(os.path.join(args.report, "characterization.json"), detail)
        paths = save_all(imu, char, spread, args.report)
        print(f"  wrote {len(paths) + 1} files into {args.report}")
    if not prof_path:
        print("  (add --profile OUT.json to save the measured sensor profile)")
    return 0
