"""``phonenav accuracy``: how well does the chain measure a box? Monte Carlo, real logs, error budget.

- Simulation: ``phonenav accuracy [--runs N] [--shape box] [--size L W H | --size-range LO HI]``
  N seeded hand-held runs through the whole chain (rests -> filter + smoother -> geometry) in
  parallel processes; prints the accuracy table (``--json``: the table and every run; ``--report``:
  figures).
- Known geometry: ``phonenav accuracy --truth L W H RECORDING...`` measures real logs of an object
  of known size and prints the same table.
- ``--budget``: the Monte Carlo again with one error source at a time; which source dominates
  each dimension, and what the zero-velocity updates can and cannot observe.
- ``--artefact NAME=VALUE`` (repeatable): what real phones do (:mod:`phonenav.artefacts`), e.g.
  ``--artefact gyro_delay=20ms --artefact gyro_rate=59Hz``; the runs go through the reader and
  rests are detected automatically.
"""

from __future__ import annotations

import os
import sys

import numpy as np



def register(sub) -> None:
    """Add the ``accuracy`` subcommand and its options.

    Args:
        sub: the ``argparse`` subparsers object of the ``phonenav`` parser.
    """
    from .common import add_reader_options

    p = sub.add_parser(
        "accuracy", help="accuracy of measuring a box: Monte Carlo, known-geometry logs, error budget",
        description="Monte Carlo accuracy of the measuring chain (simulated hand-held runs), or the "
                    "errors of real recordings of an object of known size (--truth), or the error budget.")
    p.add_argument("recordings", nargs="*", metavar="RECORDING",
                   help="with --truth: recordings (folder, .zip or CSV) of the object of known size")
    p.add_argument("--truth", nargs="+", metavar="M",
                   help="true L W [H] of the recorded object, m (known-geometry mode); the "
                        "recordings may follow: --truth 0.4 0.3 0.2 rec1.zip rec2.zip")
    p.add_argument("--runs", type=int, default=100, help="simulated runs (default 100)")
    p.add_argument("--shape", choices=("box", "rectangle"), default=None,
                   help="box (default) or rectangle; with --truth taken from the number of lengths")
    p.add_argument("--size", nargs="+", type=float, metavar="M", default=None,
                   help="L W [H] of the simulated object, m (default 0.4 0.3 0.2)")
    p.add_argument("--size-range", nargs=2, type=float, metavar=("LO", "HI"),
                   help="draw each side U(LO, HI) m per run instead of --size")
    p.add_argument("--profile", metavar="SENSOR", default=None,
                   help="sensor profile: preset name or JSON file (default: smartphone for the simulated phone; "
                        "with --truth, uncalibrated-phone as measure)")
    p.add_argument("--filter-profile", metavar="SENSOR",
                   help="profile the filter is told (default: --profile)")
    p.add_argument("--move-time", nargs=2, type=float, metavar=("LO", "HI"), default=(1.2, 2.8),
                   help="duration of each move, s, drawn U(LO, HI) (default 1.2 2.8)")
    p.add_argument("--rest-time", nargs=2, type=float, metavar=("LO", "HI"), default=(1.6, 3.0),
                   help="duration of each rest, s, drawn U(LO, HI) (default 1.6 3.0)")
    p.add_argument("--wobble", nargs=2, type=float, metavar=("LO", "HI"), default=(1.0, 5.0),
                   help="hand wobble amplitude per axis, deg (default 1 5)")
    p.add_argument("--tilt", type=float, default=0.0, metavar="DEG",
                   help="table tilt: roll and pitch U(-DEG, DEG) (default 0)")
    p.add_argument("--true-rests", action="store_true",
                   help="give the filter the true rests (isolate navigation from rest detection)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--budget", action="store_true", help="error budget: one error source at a time")
    p.add_argument("--artefact", action="append", default=[], metavar="NAME=VALUE",
                   help="a real-phone artefact, repeatable, e.g. gyro_delay=20ms, accel_lowpass=20Hz, clump=5, "
                        "dropout=7, tremor=0.3..1mm, drift=1mm, clack=10mm, accel_scale=1%%, "
                        "accel_misalignment=5mrad, accel_bias=50mg, move_time=3..5s, calibrate=12 "
                        "(list: phonenav.artefacts.ARTEFACTS)")
    p.add_argument("--json", metavar="OUT", help="write the table (and every run) as JSON")
    p.add_argument("--report", metavar="DIR", help="write figures (PNG) to DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_reader_options(p)
    p.set_defaults(func=run)


def _profile(spec, option: str = "--profile"):
    from .common import load_profile

    return None if spec is None else load_profile(spec, option)


def _range(name, v, lo_ok=0.0, hi_ok=60.0, unit="s"):
    from .main import UsageError

    lo, hi = float(v[0]), float(v[1])
    if not (lo_ok <= lo <= hi <= hi_ok):
        raise UsageError(f"{name}: expected {lo_ok:g} <= LO <= HI <= {hi_ok:g} {unit}, got {lo:g} {hi:g}")
    return (lo, hi)


#: Largest simulated side, m; most worker processes.
MAX_SIZE_M, MAX_WORKERS = 50.0, 256


#: Memory a simulated run's result and its job take while the study runs, bytes (a generous bound:
#: its result pickles to ~0.6 kB).
BYTES_PER_RUN = 8192


def _available_memory() -> float:
    """Memory the system has free for this process, bytes (Linux MemAvailable; else physical memory)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8e9


def _check_memory(n_runs: int) -> None:
    """UsageError when ``n_runs`` simulated runs would hold more than half the free memory."""
    from .main import UsageError

    free = _available_memory()
    need = float(n_runs) * BYTES_PER_RUN
    if need > 0.5 * free:
        most = int(0.5 * free / BYTES_PER_RUN)
        raise UsageError(f"--runs {n_runs}: the results would need {need / 1e9:.3g} GB, over half the "
                         f"{free / 1e9:.1f} GB of free memory; give at most {most} runs")


def build_config(args):
    """The :class:`~phonenav.accuracy.StudyConfig` the arguments ask for (UsageError if inconsistent).

    Args:
        args: the parsed ``argparse`` namespace of ``accuracy``.
    """
    from ..accuracy import StudyConfig
    from ..accuracy.budget import BUDGET_MOTION_SOURCES, BUDGET_SENSOR_SOURCES
    from ..artefacts import parse_artefacts
    from .main import UsageError

    shape = args.shape or "box"
    need = 3 if shape == "box" else 2
    if args.size is not None and args.size_range is not None:
        raise UsageError("give --size or --size-range, not both")
    size = (0.40, 0.30, 0.20)[:need] if args.size is None else tuple(args.size)
    if len(size) != need or not all(0 < s <= MAX_SIZE_M for s in size):
        raise UsageError(f"--size: the {shape} needs {need} lengths in (0, {MAX_SIZE_M:g}] m, got "
                         f"{' '.join(f'{s:g}' for s in size)}")
    size_range = None
    if args.size_range is not None:
        size_range = _range("--size-range", args.size_range, hi_ok=MAX_SIZE_M, unit="m")
        if size_range[0] <= 0:
            raise UsageError("--size-range: LO must be > 0 m")
    if args.runs < 1:
        raise UsageError(f"--runs must be >= 1, got {args.runs}")
    _check_memory(args.runs * (len(BUDGET_SENSOR_SOURCES) + len(BUDGET_MOTION_SOURCES) + 1 if args.budget else args.runs))
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise UsageError(f"--workers must be from 1 to {MAX_WORKERS}, got {args.workers}")
    move = _range("--move-time", args.move_time)
    if move[0] <= 0:
        raise UsageError("--move-time: moves must last > 0 s")
    rest = _range("--rest-time", args.rest_time)
    if rest[0] < 0.5:
        raise UsageError("--rest-time: rests shorter than 0.5 s are not detected as rests; give LO >= 0.5 s")
    wob = _range("--wobble", args.wobble, hi_ok=45.0, unit="deg")
    if not 0 <= args.tilt < 45:
        raise UsageError(f"--tilt must be in [0, 45) deg, got {args.tilt:g}")
    motion = {"move_range": move, "rest_range": rest, "wobble_deg": wob, "tilt_deg": float(args.tilt)}
    try:
        artefacts = parse_artefacts(args.artefact)
        return StudyConfig(shape=shape, size=size, size_range=size_range, profile=_profile(args.profile or "smartphone"),
                           filter_profile=_profile(args.filter_profile, "--filter-profile"), motion=motion, n_runs=args.runs,
                           seed=args.seed, true_rests=args.true_rests, artefacts=artefacts or None)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _split_truth(values) -> tuple[list, list]:
    """``--truth`` takes the leading numbers; what follows them are recordings."""
    nums = []
    for k, v in enumerate(values):
        try:
            nums.append(float(v))
        except ValueError:
            return nums, list(values[k:])
    return nums, []


def _progress(args) -> bool:
    return not args.no_progress and sys.stderr.isatty()


def _write(args, result, budget=None, extra=None, profile=None):
    from ..io import write_json
    from ..provenance import with_metadata
    from .common import input_ref, metadata_block, profile_entry

    if args.json:
        spec = args.filter_profile or args.profile or getattr(profile, "name", None)
        block = metadata_block("accuracy", args, inputs=[input_ref("recording", p) for p in args.recordings or ()],
                               profile=None if profile is None else profile_entry(spec, profile),
                               drop=("recordings", "json", "report"))
        d = with_metadata(block, {"accuracy": result.to_json_dict() if result is not None else None})
        if budget is not None:
            d["budget"] = budget.to_json_dict()
        if extra:
            d.update(extra)
        write_json(args.json, d)
        print(f"wrote {args.json}")
    if args.report:
        from ..io.outputs import staged_folder
        from ..io.figures import save_figures
        from ..plots.accuracy import figures
        from .common import in_final

        with staged_folder(args.report) as tmp:
            paths = save_figures(tmp, figures(result, budget=budget), dpi=110)
        for path in paths:
            print(f"wrote {in_final(path, tmp, args.report)}")


def _title(cfg) -> str:
    size = (f"sides U({cfg.size_range[0]:g}, {cfg.size_range[1]:g}) m" if cfg.size_range
            else "size " + " x ".join(f"{s:g}" for s in cfg.size) + " m")
    art = f", artefacts {' '.join(cfg.artefacts.describe())}" if cfg.artefacts else ""
    return (f"phonenav accuracy: {cfg.n_runs} simulated {cfg.shape} runs, {size}, profile '{cfg.profile.name}', "
            f"seed {cfg.seed}" + (", true rests" if cfg.true_rests else "") + art)


def run(args) -> int:
    """Run the Monte Carlo study (optionally its error budget) or the known-geometry mode
    (``--truth L W [H]`` with recordings), print the table and write the JSON / report asked for.

    Args:
        args: the parsed ``argparse`` namespace of ``accuracy``.

    Returns:
        Exit code: 0, or 1 when a recording of ``--truth`` could not be measured (bad input raises
        ``UsageError``, exit 2).
    """
    from .. import accuracy
    from .common import protect_outputs
    from .main import UsageError

    def protect():  # after the options are checked, before any work
        protect_outputs(args, ("recordings",), ("json", "report"), folder_files={"report": ("*.png",)})

    if args.truth is not None:
        args.truth, more = _split_truth(args.truth)
        args.recordings = more + list(args.recordings)
        if args.budget:
            raise UsageError("--budget is a simulation; it does not combine with --truth")
        if args.artefact:
            raise UsageError("--artefact is a simulation option; it does not combine with --truth")
        if not args.recordings:
            raise UsageError("--truth L W [H] needs one or more RECORDINGs of the object")
        if len(args.truth) not in (2, 3) or not all(0 < s <= MAX_SIZE_M for s in args.truth):
            raise UsageError("--truth: give 2 (rectangle) or 3 (box) positive lengths in m")
        shape = args.shape or ("box" if len(args.truth) == 3 else "rectangle")
        if (shape == "box") != (len(args.truth) == 3):
            raise UsageError(f"--truth: the {shape} needs {3 if shape == 'box' else 2} lengths")
        from ..io import read_recording

        from .common import reader_options

        opts = reader_options(args)
        protect()
        imus = [read_recording(p, opts) for p in args.recordings]
        from ..imu import DEFAULT_PROFILE

        prof = _profile(args.filter_profile, "--filter-profile") if args.filter_profile else \
            _profile(args.profile or DEFAULT_PROFILE)
        res = accuracy.measure_known(imus, args.truth, shape, prof, names=args.recordings)
        print(res.format_table(f"phonenav accuracy: {len(imus)} recording(s) of a {shape} "
                               + " x ".join(f"{s:g}" for s in args.truth) + f" m, profile '{prof.name}'"))
        _write(args, res, profile=prof)
        n_failed = int((~np.asarray(res.ok)).sum())
        if n_failed:
            print(f"phonenav: error: {n_failed} of {len(imus)} recording(s) could not be measured (see 'failed:' above)",
                  file=sys.stderr)
            return 1
        return 0
    if args.recordings:
        raise UsageError("recordings given without --truth L W [H]; add --truth, or drop them to simulate")
    cfg = build_config(args)
    protect()
    if args.budget:
        b = accuracy.run_budget(cfg, args.workers, _progress(args))
        print(f"{_title(cfg)}\n")
        print(b.format())
        _write(args, b.results["all"], budget=b, profile=cfg.filter_profile or cfg.profile)
        return 0
    res = accuracy.run_study(cfg, args.workers, _progress(args))
    print(res.format_table(_title(cfg)))
    _write(args, res, profile=cfg.filter_profile or cfg.profile)
    return 0


if __name__ == "__main__":  # pragma: no cover
    from .main import main

    sys.exit(main(["accuracy", *sys.argv[1:]]))
