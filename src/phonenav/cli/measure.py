"""``phonenav measure RECORDING``: sides, area and volume of an object, each with 1-sigma.

Reads the recording (folder, .zip or CSV; format detected), finds the rests, runs the
filter and smoother and fits the shape (:func:`phonenav.pipeline.measure_imu`); prints a summary,
optionally writes the ``measure`` JSON (DESIGN.md) and an HTML report.
"""

from __future__ import annotations

import os
import sys

from ..geometry import SHAPES, Measurement, ShapeError
from ..data import RecordingError
from .common import add_reader_options, load_profile, reader_options

#: Show a progress bar for recordings longer than this (s), when stderr is a terminal.
PROGRESS_MIN_S = 20.0


def register(sub) -> None:
    p = sub.add_parser("measure", help="measure an object from a recording (sides, area, volume +- sigma)",
                       description="Measure an object from a phone IMU recording: rest the phone ~2 s on "
                                   "each corner (rectangle: A B C D A; box: then the floor corner below A).")
    p.add_argument("recording", metavar="RECORDING", help="phone export: folder, .zip or CSV file")
    p.add_argument("--shape", choices=SHAPES, default="rectangle",
                   help="rectangle (5 rests, default), box (6), polygon (closed, >= 4), path (>= 2)")
    p.add_argument("--json", metavar="OUT", help="write the measurement as JSON")
    p.add_argument("--report", metavar="DIR", help="write figures and index.html to DIR")
    p.add_argument("--profile", metavar="SENSOR", default="smartphone",
                   help="sensor profile: a JSON file (phonenav characterize) or a preset name (default smartphone)")
    p.add_argument("--rate", metavar="HZ", type=float, help="resample to this rate (or the rate of a file without times)")
    p.add_argument("--lever-arm", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="from the phone's point that touches the corners to its IMU, m, phone axes "
                        "(x right, y up the screen, z out of it); corrects corners for heading changes")
    p.add_argument("--placement-sigma", type=float, default=0.0, metavar="M",
                   help="1-sigma of placing the phone on each corner by hand, m (default 0; e.g. 0.001)")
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


def _fmt_len(x, s) -> str:
    return f"{x * 1e3:9.1f} mm  +- {s * 1e3:.1f} mm"


def summary_lines(m: Measurement, source: str = "", truth: dict | None = None) -> list[str]:
    """The human summary: dimensions +- sigma (mm, cm^2, litres), sides, rests, warnings.

    ``truth`` (optional, keys as in ``to_json_dict``) adds the true value and the error.
    """
    d = m.to_json_dict()
    lines = []
    if source:
        lines.append(f"{source}: {m.shape}, {m.n_rests} rests")
    rows = []
    for key, skey, label, scale, unit in (
            ("length_m", "length_sigma_m", "length", 1e3, "mm"), ("width_m", "width_sigma_m", "width", 1e3, "mm"),
            ("height_m", "height_sigma_m", "height", 1e3, "mm"), ("area_m2", "area_sigma_m2", "area", 1e4, "cm^2"),
            ("volume_m3", "volume_sigma_m3", "volume", 1e3, "L")):
        v, s = d[key], d[skey]
        if v is None:
            continue
        dec = 1 if unit in ("mm", "cm^2") else 3
        row = f"  {label:<7}{v * scale:12.{dec}f} {unit:<5}+- {s * scale:.{dec}f} {unit}"
        if truth and truth.get(key) is not None:
            tv = truth[key]
            err = v - tv
            rel = 100 * err / tv if tv else float("nan")
            row += f"   true {tv * scale:.{dec}f}  error {err * scale:+.{dec}f} {unit} ({rel:+.2f} %)"
        rows.append(row)
    if m.shape == "path" and m.length is not None:
        rows[0] = rows[0].replace("length ", "total  ")
    lines += rows
    names = [chr(ord("A") + k) for k in range(m.n_rests)]
    if m.shape in ("rectangle", "box", "polygon"):
        names[len(names) - 1 if m.shape != "box" else 4] = "A"
        if m.shape == "box":
            names[5] = "A'"
    lines.append("  sides:")
    for k, (s, sg) in enumerate(zip(m.sides, m.sides_sigma)):
        lines.append(f"    {names[k]}->{names[k + 1]:<3}{_fmt_len(s, sg)}")
    if m.rests is not None:
        lines.append("  rests: " + ", ".join(f"{names[k]} {a:.1f}-{b:.1f} s" for k, (a, b) in enumerate(m.rests)))
    if m.warnings:
        lines.append("warnings:")
        lines += [f"  - {w}" for w in m.warnings]
    return lines


def measure_file(path: str, shape: str, profile, rate_hz: float | None = None, progress: bool | None = None,
                 read_options: dict | None = None, lever_arm=None, placement_sigma: float = 0.0):
    """Read ``path`` and measure it; ShapeError becomes a RecordingError naming the file."""
    from ..pipeline import measure_imu
    from ..io import read_recording

    imu = read_recording(path, rate_hz=rate_hz, **(read_options or {}))
    show = progress if progress is not None else (sys.stderr.isatty() and imu.duration > PROGRESS_MIN_S)
    bar = _Progress(show)
    try:
        return measure_imu(imu, shape, profile, progress=bar if show else None, lever_arm=lever_arm,
                           placement_sigma=placement_sigma)
    except ShapeError as exc:
        raise RecordingError(path, str(exc)) from None
    finally:
        bar.close()


def run(args) -> int:
    from ..io import write_json

    profile = load_profile(args.profile)
    if not 0.0 <= args.placement_sigma < 0.1:
        from .main import UsageError

        raise UsageError(f"--placement-sigma {args.placement_sigma:g}: give metres, from 0 to 0.1")
    m = measure_file(args.recording, args.shape, profile, args.rate, read_options=reader_options(args),
                     lever_arm=args.lever_arm, placement_sigma=args.placement_sigma)
    print("\n".join(summary_lines(m, args.recording)))
    if args.json:
        write_json(args.json, m.to_json_dict())
        print(f"wrote {args.json}")
    if args.report:
        from ..report import write_report

        index = write_report(args.report, m, title=f"phonenav measure: {os.path.basename(args.recording)}")
        print(f"wrote {index}")
    return 0


__all__ = ["register", "run", "summary_lines", "measure_file", "load_profile"]
