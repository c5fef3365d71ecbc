"""``phonenav characterize RECORDING [--json OUT] [--report DIR] [--profile-out OUT]``: a phone lying still.

Reads the recording (the uncalibrated gyro file where the export holds two, unless ``--gyro``
says otherwise), checks that the phone did not move, leaves out the spikes, bias steps and bumps
it finds, measures bias, noise density, bias instability, rate random walk (and temperature
dependence when there is a temperature channel), prints a summary table in datasheet units, and
writes the JSON result, a sensor profile for ``simulate``/``measure --profile`` and figures.
"""

from __future__ import annotations

import os


from ..characterize import AXES, DEG, G0, characterize, integrated_spread
from ..data import RecordingError
from ..io import read_recording, write_json, write_profile
from ..provenance import with_metadata
from .common import add_profile_out, add_reader_options, load_profile, protect_outputs, reader_options, say_deprecated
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
    p.add_argument("--report", metavar="DIR", help="write index.html, figures, the detailed JSON and the profile into DIR")
    add_profile_out(p, "write the measured sensor profile (JSON) here (default: DIR/profile.json with --report)")
    p.add_argument("--base", default="smartphone", help="preset name or profile JSON whose values fill the fields not measured (default: smartphone)")
    p.add_argument("--name", help="name of the written profile")
    add_reader_options(p)
    g = p.add_argument_group("local gravity (for the accelerometer bias on the gravity axis; default 9.8062 m/s^2, latitude unknown)")
    g.add_argument("--latitude", type=float, metavar="DEG", help="geodetic latitude of the site, deg (WGS-84 normal gravity)")
    g.add_argument("--height", type=float, metavar="M", help="height above sea level, m (free-air correction; default 0)")
    g.add_argument("--g", type=float, metavar="M/S2", help="local gravity itself, m/s^2")
    p.add_argument("--window", type=float, default=10.0, help="window of the integrated-spread experiment, s (default 10)")
    p.set_defaults(func=run)


CELL = 12
"""Width of a table cell, characters."""


def _cells(vals, scale=1.0, upper=None, missing="not seen") -> str:
    if vals is None:
        return f"{missing:>{CELL}s}" * 3
    out = ""
    for k, v in enumerate(vals):
        if v is None:
            out += f"{missing:>{CELL}s}"
        else:
            text = f"{v * scale:.4g}"
            out += f"{('<=' if upper is not None and upper[k] else '') + text:>{CELL}s}"
    return out


def summary(char, source: str, start_time_unix: float | None = None) -> str:
    """The human summary table (datasheet units; every number with its unit).

    Where leaving out the detected spikes, steps and bumps moved a figure by more than
    ``char.show_raw_above``, a row "as recorded" under it shows the figure of the record as it is.

    Args:
        char: the :class:`~phonenav.characterize.Characterization`.
        source: the recording's name.
        start_time_unix: when the recording started, Unix s (None: not known).
    """
    import time

    started = ("" if start_time_unix is None else
               ", started " + time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(start_time_unix)))
    lines = [
        f"phonenav characterize: {source}{started}",
        f"  {char.duration_s:.0f} s at {char.rate_hz:.1f} Hz, {char.n_samples} samples, gravity on {char.gravity_axis}",
    ]
    if char.gyro_file:
        kind = {"raw": "uncalibrated: no OS drift compensation", "calibrated": "calibrated by the OS"}.get(char.gyro_kind, "")
        lines.append(f"  gyro read from {char.gyro_file}" + (f" ({kind})" if kind else ""))
    W = 48
    lines += ["", f"  {'':{W}s}" + "".join(f"{a:>{CELL}s}" for a in AXES)]

    def row(label, text):
        lines.append(f"  {label:{W}s}{text}")

    def rows(key, label, attr, scale, unit, upper=False, missing="not seen", sub=None):
        s = getattr(char, key)
        vals = s.arr(attr) if attr not in ("bias", "bias_se", "std") else getattr(s, attr)
        up = s.arr("bi_upper_bound") if upper else None
        row(f"{label} ({unit})", _cells(vals, scale, up, missing))
        if attr in ("white", "bias_instability", "std", "bias") and char.raw_differs(key, attr):
            raw = char.before_cleaning[key]
            rv = raw.arr(attr) if attr not in ("bias", "std") else getattr(raw, attr)
            row(f"{label[:len(label) - len(label.lstrip())]}  as recorded ({unit})", _cells(rv, scale, raw.arr("bi_upper_bound") if upper else None))
        if sub:
            row(f"{sub[0]} ({sub[2]})", _cells(vals, sub[1]))

    ug, mg, dph = 1e6 / G0, 1e3 / G0, DEG * 3600
    lines.append("  accelerometer")
    rows("accel", "  bias", "bias", mg, "mg")
    rows("accel", "    standard error", "bias_se", mg, "mg")
    rows("accel", "  noise per sample, std", "std", mg, "mg")
    rows("accel", "  noise density", "white", ug, "ug/sqrt(Hz)", sub=("    velocity random walk", 60.0, "m/s/sqrt(h)"))
    rows("accel", "  bias instability", "bias_instability", ug, "ug", upper=True)
    rows("accel", "  wandering bias (Gauss-Markov), 1-sigma", "gm_sigma", ug, "ug", missing="not fitted")
    rows("accel", "    its correlation time", "gm_tau", 1.0, "s", missing="not fitted")
    row("  rate random walk (m/s^2/sqrt(h))", _cells(char.accel.rrw(), 60.0))
    lines.append("  gyro")
    rows("gyro", "  bias", "bias", dph, "deg/h")
    rows("gyro", "    standard error", "bias_se", dph, "deg/h")
    rows("gyro", "  noise per sample, std", "std", DEG, "deg/s")
    rows("gyro", "  noise density", "white", DEG, "deg/s/sqrt(Hz)", sub=("    angle random walk", DEG * 60, "deg/sqrt(h)"))
    rows("gyro", "  bias instability", "bias_instability", dph, "deg/h", upper=True)
    rows("gyro", "  wandering bias (Gauss-Markov), 1-sigma", "gm_sigma", dph, "deg/h", missing="not fitted")
    rows("gyro", "    its correlation time", "gm_tau", 1.0, "s", missing="not fitted")
    row("  rate random walk (deg/h/sqrt(h))", _cells(char.gyro.rrw(), dph * 60))
    if any(v for key in ("accel", "gyro") for v in getattr(char, key).arr("bi_upper_bound")):
        lines.append("  (<= : the Allan deviation still falls at the longest averaging time: only an upper bound)")
    if char.cleaning is not None and any(c.changed for c in char.cleaning.values()):
        lines.append("")
        lines.append("  left out of the estimates (the rows 'as recorded' have them left in):")
        for key, name, scale, unit in (("accel", "accelerometer", mg, "mg"), ("gyro", "gyro", dph, "deg/h")):
            c = char.cleaning[key]
            if not c.changed:
                continue
            lines.append(f"    {name}: {c.describe()}")
            s = getattr(char, key)
            if len(s.pieces) > 1:
                nom = s.mean - s.bias
                for p in s.pieces:
                    b = (p.mean - nom) * scale
                    lines.append(f"      bias {p.t_start_s:.1f} .. {p.t_end_s:.1f} s: "
                                 + ", ".join(f"{AXES[k]} {b[k]:.4g}" for k in range(3)) + f" {unit}")
    tf = char.temperature
    if tf is not None:
        lines.append("")
        lines.append(f"  temperature {tf.t_range_c[0]:.1f} .. {tf.t_range_c[1]:.1f} degC, bias regressed on {tf.window_s:.0f} s means:")
        for key, scale, unit in (("accel", 1e6 / G0, "ug/K"), ("gyro", DEG * 3600, "deg/h/K")):
            c, s, sig = getattr(tf, f"{key}_coeff"), getattr(tf, f"{key}_sigma"), getattr(tf, f"{key}_significant")
            cells = "".join(
                f"  {AXES[k]}: {c[k] * scale:.3g} +- {s[k] * scale:.2g} {unit}{' *' if sig[k] else ''}" for k in range(3)
            )
            lines.append(f"    {key}:{cells}")
        lines.append("    (* significant: |coefficient| > 3 sigma)")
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


def _metadata(args, base) -> dict:
    """The metadata block of the outputs: the recording hashed, the base profile, the options."""
    from .common import input_ref, metadata_block, profile_entry

    return metadata_block("characterize", args, inputs=[input_ref("recording", args.recording)],
                          profile=profile_entry(args.base, base), drop=("recording", "json", "report", "profile_out", "base"))


def run(args) -> int:
    """Run ``phonenav characterize``; returns the exit code (bad input raises, and the CLI prints one line, exit 2).

    Args:
        args: the parsed arguments.
    """
    from ..io.outputs import staged_folder
    from .common import in_final

    check_number(args.window, "--window", 0.0, 3600.0, "s", lo_open=True)
    g, _ = gravity_from_args(args)
    say_deprecated(args, "characterize")
    report_files = ("characterization.json", "index.html", "*.png") + (() if args.profile_out else ("profile.json",))
    protect_outputs(args, ("recording", "base"), ("json", "profile_out", "report"), folder_files={"report": report_files},
                    kinds={"profile_out": ".json"})
    base = load_profile(args.base, "--base")
    opts = reader_options(args)
    imu = read_recording(args.recording, opts if args.gyro else opts.with_(gyro="raw"))
    char = characterize(imu, g=g)
    text = summary(char, args.recording, imu.meta.get("start_time_unix"))
    print(text)
    profile = char.to_profile(base, name=args.name)
    block = _metadata(args, base)
    if args.json:
        write_json(args.json, with_metadata(block, char.to_dict()))
        print(f"\n  wrote {args.json}")
    prof_path = args.profile_out
    if prof_path:
        write_profile(prof_path, profile)
        print(f"  wrote sensor profile {prof_path} (use with --profile)")
    if args.report:
        from ..io.figures import save_figures
        from ..plots.characterize import figures

        labels = None if char.cleaning is None else {k: c.labels for k, c in char.cleaning.items()}
        try:
            spread = integrated_spread(char.analysed, window_s=args.window, compensation=char.temperature_compensation,
                                       labels=labels)
        except RecordingError as exc:
            print(f"  integrated spread skipped: {exc.problem}")
            spread = None
        detail = char.to_detail_dict()
        if spread is not None:
            detail["integrated_spread"] = {"t_s": spread["t"].tolist(), "velocity_spread_mps": spread["vel_spread"].tolist(),
                                           "angle_spread_rad": spread["ang_spread"].tolist(),
                                           "n_windows": spread["n_windows"], "window_s": spread["window_s"]}
        with staged_folder(args.report) as tmp:
            if not args.profile_out:
                prof_path = os.path.join(args.report, "profile.json")
                write_profile(os.path.join(tmp, "profile.json"), profile)
            write_json(os.path.join(tmp, "characterization.json"), with_metadata(block, detail))
            paths = save_figures(tmp, figures(char.analysed, char, spread), tight=True)
            from ..io.outputs import write_text
            from ..report_characterize import render_html

            index = os.path.join(tmp, "index.html")
            write_text(index, render_html(char, [os.path.basename(p) for p in paths], text,
                                          title=f"phonenav characterize: {os.path.basename(os.fsdecode(args.recording))}"))
        if not args.profile_out:
            print(f"  wrote sensor profile {in_final(os.path.join(tmp, 'profile.json'), tmp, args.report)} "
                  "(use with --profile)")
        print(f"  wrote {len(paths) + 2 + (0 if args.profile_out else 1)} files into {args.report}: "
              f"{in_final(index, tmp, args.report)}")
    if not prof_path:
        print("  (add --profile-out OUT.json to save the measured sensor profile)")
    return 0
