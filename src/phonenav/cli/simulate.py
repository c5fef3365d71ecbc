"""``phonenav simulate``: a realistic hand-held measuring run as a phone export, plus its truth.

A :func:`phonenav.motion.realistic` run (minimum-jerk moves, rests, wobble, heading changes,
curved paths) through :func:`phonenav.imu.simulate` (separate accelerometer and gyro clocks),
written with :func:`phonenav.io.write_recording` in the chosen app format, and a truth
JSON (corners, sides, dimensions, area, volume, rest times, profile, seed, the drawn sensor errors).
``--artefact NAME=VALUE`` adds what real phones do (:mod:`phonenav.artefacts`). ``--still
MINUTES`` writes a phone lying still (for ``characterize``), ``--poses 6|12`` a multi-position
calibration recording (for ``calibrate``).
"""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

from ..geometry import polygon_area
from ..shapes import NAMES


class _Numbers(argparse.Action):
    """``--size 0.4 0.3 0.2 box.zip``: the numbers are the option's; a word after them is OUT."""

    def __call__(self, parser, namespace, values, option_string=None):
        numbers = []
        for i, v in enumerate(values):
            try:
                numbers.append(float(v))
            except ValueError:
                if i == 0 or len(values) - i > 1:
                    parser.error(f"argument {option_string}: invalid number: {v!r}")
                namespace.out_after_size = v
                break
        setattr(namespace, self.dest, numbers)


def register(sub) -> None:
    """Add the ``simulate`` subcommand and its options.

    Args:
        sub: the ``argparse`` subparsers object of the ``phonenav`` parser.
    """
    p = sub.add_parser("simulate", help="simulate a measuring run as a phone recording (+ truth.json)",
                       description="Simulate resting a phone on the corners of a shape and write the IMU "
                                   "data as a phone app would export it, with the truth next to it.")
    p.add_argument("out", metavar="OUT", nargs="?",
                   help="recording to write: .zip or folder (phyphox, sensorlogger), .csv or folder (phonenav)")
    p.add_argument("--shape", choices=NAMES, default="box")
    p.add_argument("--size", nargs="+", action=_Numbers, metavar="M", default=None,
                   help="L W (rectangle) or L W H (box), metres (default 0.40 0.30 0.20); OUT may follow")
    p.add_argument("--points", metavar="X,Y[,Z];...", help="corners for polygon/path, metres, e.g. '0,0;0.4,0;0.2,0.3'")
    p.add_argument("--profile", default="smartphone", metavar="SENSOR", help="preset name or profile JSON (default smartphone)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--format", choices=("phyphox", "sensorlogger", "phonenav"), default="phyphox")
    p.add_argument("--truth", metavar="PATH", help="truth JSON (default: OUT without extension + .truth.json)")
    p.add_argument("--lever-arm", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="put the IMU this far (m, phone axes) from the phone's point that touches the corners")
    p.add_argument("--artefact", action="append", default=[], metavar="NAME=VALUE",
                   help="a real-phone artefact, repeatable (e.g. gyro_delay=20ms, gyro_rate=59Hz, accel_lowpass=20Hz, "
                        "clump=5, dropout=7, tremor=0.3..1mm, drift=1mm, clack=10mm, accel_scale=1%%, "
                        "accel_misalignment=5mrad, accel_bias=50mg, move_time=3..5s, style=hump or style=hump,none)")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--still", type=float, metavar="MINUTES",
                      help="a phone lying still, screen up, for MINUTES (a recording for characterize)")
    what.add_argument("--poses", type=int, choices=(6, 12), metavar="6|12",
                      help="a multi-position calibration: 6 or 12 orientations held 4 s each (for calibrate)")
    what.add_argument("--walk", type=int, metavar="STRIDES",
                      help="an IMU on a foot walking STRIDES strides between two stand-stills (for track --mount foot)")
    p.add_argument("--walk-rate", type=float, default=100.0, metavar="HZ", help="--walk: sample rate (default 100 Hz)")
    p.set_defaults(func=run)


def parse_points(text: str) -> np.ndarray:
    """The corners of ``--points``: ``'x,y[,z];x,y[,z];...'`` in metres, z = 0 when left out.

    Args:
        text: the option's value.

    Returns:
        (K, 3) points, m.

    Raises:
        UsageError: a point that is not 2 or 3 numbers.
    """
    from .main import UsageError

    try:
        pts = [[float(v) for v in item.split(",")] for item in text.replace(" ", "").split(";") if item]
        P = np.array([p + [0.0] * (3 - len(p)) for p in pts], float)
    except ValueError:
        raise UsageError(f"--points {text!r}: want 'x,y[,z];x,y[,z];...' in metres") from None
    if P.ndim != 2 or P.shape[1] != 3:
        raise UsageError(f"--points {text!r}: each point needs 2 or 3 coordinates")
    if not np.isfinite(P).all() or np.abs(P).max() > MAX_SIZE_M:
        raise UsageError(f"--points {text!r}: give finite coordinates within {MAX_SIZE_M:g} m")
    return P


def truth_dict(motion, shape: str) -> dict:
    """True corners, sides and dimensions in the keys of the ``measure`` JSON, plus rest times.

    Corners are the contact points (the waypoints, not the IMU's positions, when the motion has a
    lever arm).

    Args:
        motion: the simulated :class:`phonenav.motion.Motion`.
        shape: rectangle, box, polygon or path (which dimensions are filled in).

    Returns:
        JSON-able dict: ``corners_m`` (K, 3), ``sides_m`` (K-1,), ``length_m`` ... ``volume_m3``
        (None where the shape has none), ``rests_s`` (K, 2).
    """
    C = np.asarray(motion.meta.get("contact_points", motion.corners), float)
    if len(C) != len(motion.corners):  # zero-length rests are no corners
        C = np.asarray(motion.corners, float)
    sides = np.linalg.norm(np.diff(C, axis=0), axis=1)
    d = {"shape": shape, "n_rests": int(len(C)), "corners_m": C.tolist(), "sides_m": sides.tolist(),
         "length_m": None, "width_m": None, "height_m": None, "area_m2": None, "volume_m3": None,
         "rests_s": np.asarray(motion.rests, float).tolist()}
    if shape in ("rectangle", "box"):
        L, W = float(sides[0]), float(sides[1])
        d.update(length_m=L, width_m=W, area_m2=L * W)
        if shape == "box":
            H = float(np.linalg.norm(C[5] - C[4]))
            d.update(height_m=H, volume_m3=L * W * H)
    elif shape == "polygon":
        d["area_m2"] = float(polygon_area(C[:-1]))
    else:
        d["length_m"] = float(sides.sum())
    return d


def simulate_recording(shape: str, size, profile, seed: int, points=None, lever_arm=None, artefacts=None):
    """``(motion, simulation)`` of one seeded realistic run.

    Args:
        shape: rectangle, box, polygon or path.
        size: (L, W[, H]) m for rectangle/box.
        profile: the simulated sensor.
        seed: the run's seed.
        points: corners for polygon/path, m.
        lever_arm: (3,) m, phone axes.
        artefacts: :class:`phonenav.artefacts.Artefacts` (None: none).
    """
    from ..imu import simulate
    from ..motion import realistic

    rng = np.random.default_rng(seed)
    kw = artefacts.motion_kwargs() if artefacts else {}
    motion = realistic(shape, size, rng, points=points, lever_arm=lever_arm, **kw)
    sensor = artefacts.sensor(profile) if artefacts else profile
    sim = simulate(motion, sensor, rng, artefacts=artefacts.stream() if artefacts else None)
    return motion, sim


def default_truth_path(out: str) -> str:
    """Where the truth JSON goes by default: ``out`` without a .zip/.csv extension + ``.truth.json``.

    Args:
        out: the recording path (a file or a folder).
    """
    base = out.rstrip("/\\")
    root, ext = os.path.splitext(base)
    return (root if ext.lower() in (".zip", ".csv") else base) + ".truth.json"


def truth_metadata(args, recording, profile_spec=None, profile=None, shown_as=None, command: str = "simulate",
                   only=None) -> dict:
    """The metadata block of a truth JSON: the recording it describes (hashed) as its output, the
    profile simulated, the options of ``args`` except output paths.

    Args:
        args: the parsed command line.
        recording: the recording written (hashed).
        profile_spec: the profile as given (preset name or file), or None.
        profile: the loaded profile, or None.
        shown_as: the recording's path as the truth names it (default ``recording``).
        command: the command that simulated.
        only: the option names that shaped this simulation, where only some did (a walk), or None: all.
    """
    from ..provenance import FileRef
    from .common import file_sha256, metadata_block, profile_entry

    ref = FileRef("recording", os.fsdecode(shown_as or recording), file_sha256(recording))
    prof = profile_entry(profile_spec, profile) if profile is not None else None
    drop = {"out", "truth", "truth_out", "profile"}
    if only is not None:
        drop |= set(vars(args)) - set(only)
    return metadata_block(command, args, outputs=[ref], profile=prof, drop=drop)


def write_run(out: str, fmt: str, motion, sim, shape: str, profile, seed: int, truth_path: str | None = None,
              artefacts=None, metadata=None) -> str:
    """Write the recording (the delivered streams for the app formats) and the truth JSON; returns
    the truth path.

    Args:
        out: recording path.
        fmt: phyphox, sensorlogger or phonenav.
        motion: the simulated motion.
        sim: its :class:`phonenav.imu.Simulation`.
        shape: the shape name (or "still", "poses").
        profile: the sensor profile (for its name).
        seed: the seed.
        truth_path: where to write the truth (default next to ``out``).
        artefacts: the artefacts used (recorded in the truth).
        metadata: a callable returning the truth's metadata block (:func:`truth_metadata`), called
            once the recording is written (it hashes it), or None for no block.
    """
    from ..io import write_json, write_recording
    from ..provenance import with_metadata

    streams = sim.truth.streams.as_dict() if fmt != "phonenav" else None
    write_recording(out, sim.imu, fmt, streams=streams)
    truth = truth_dict(motion, shape) if shape not in ("still", "poses") else {
        "shape": shape, "rests_s": np.asarray(motion.rests, float).tolist(), **motion.meta}
    if "style" in getattr(motion, "meta", {}):
        truth["style"] = motion.meta["style"]
    truth.update(profile=getattr(sim.truth.profile, "name", getattr(profile, "name", "custom")), seed=int(seed),
                 format=fmt, recording=out, true_errors=sim.truth.errors.to_dict())
    if artefacts:
        truth["artefacts"] = artefacts.to_json_dict()
        truth["accel_gyro_offset_s"] = sim.truth.accel_gyro_offset
        truth["dropouts_s"] = sim.truth.dropouts.tolist()
        truth["impacts_s"] = sim.truth.impacts.tolist()
    truth_path = truth_path or default_truth_path(out)
    write_json(truth_path, truth if metadata is None else with_metadata(metadata(), truth))
    return truth_path


#: Largest side simulated, m (a room; a hand carries the phone between corners).
MAX_SIZE_M = 50.0


def _size_for(shape: str, size):
    from .main import UsageError

    if shape in ("polygon", "path"):
        return None
    size = list(size) if size else [0.40, 0.30, 0.20]
    need = 3 if shape == "box" else 2
    if len(size) < need:
        raise UsageError(f"--size: the {shape} needs {need} numbers (L W{' H' if need == 3 else ''}), got {len(size)}")
    if not all(math.isfinite(v) and 0 < v <= MAX_SIZE_M for v in size[:need]):
        raise UsageError(f"--size {' '.join(f'{v:g}' for v in size[:need])}: give finite sizes in (0, {MAX_SIZE_M:g}] m")
    return size[:need]


#: Longest still recording ``--still`` writes, min.
MAX_STILL_MINUTES = 240.0


def _calibration_run(args, profile, artefacts):
    """``(name, motion, simulation)`` of ``--still`` / ``--poses``."""
    from ..imu import simulate
    from ..motion import poses, still
    from .main import UsageError

    if args.still is not None:
        if not (0 < args.still <= MAX_STILL_MINUTES):
            raise UsageError(f"--still: minutes must be in (0, {MAX_STILL_MINUTES:g}], got {args.still:g}")
        name, motion = "still", still(args.still)
    else:
        name, motion = "poses", poses(args.poses)
    if artefacts and (artefacts.motion_kwargs() or artefacts.calibrate_poses):
        raise UsageError(f"--{name}: only sensor and stream artefacts apply, not "
                         + ", ".join(artefacts.describe(target="motion") + artefacts.describe(target="study")))
    sensor = artefacts.sensor(profile) if artefacts else profile
    sim = simulate(motion, sensor, np.random.default_rng(args.seed), artefacts=artefacts.stream() if artefacts else None)
    return name, motion, sim


def _walk_run(args) -> int:
    """``--walk``: a simulated foot walk (:func:`phonenav.walk.simulate_walk`) and its truth."""
    from ..io import write_json, write_recording
    from ..walk import simulate_walk
    from .common import protect_outputs
    from .main import UsageError

    if not 1 <= args.walk <= 10000 or not 50.0 <= args.walk_rate <= 2000.0:
        raise UsageError(f"--walk {args.walk} at --walk-rate {args.walk_rate:g} Hz: want 1-10000 strides at 50-2000 Hz")
    args.truth_out = args.truth or default_truth_path(args.out)
    protect_outputs(args, ("profile",), ("out", "truth_out"), recordings=("out",), folders=())
    truth, imu = simulate_walk(args.seed, n_strides=args.walk, rate_hz=args.walk_rate)
    write_recording(args.out, imu, "phonenav")
    h = np.hypot(*(truth.p[:, :2] - truth.p[0, :2]).T)
    from ..provenance import with_metadata

    write_json(args.truth_out, with_metadata(truth_metadata(args, args.out, only=("walk", "walk_rate", "seed")), {"shape": "foot walk", "n_strides": args.walk, "seed": int(args.seed), "format": "phonenav",
                                "recording": args.out, "rests_s": np.asarray(truth.rests, float).tolist(),
                                "distance_m": truth.meta["distance_m"], "footprints_m": truth.meta["footprints"],
                                "final_displacement_xyz_m": (truth.p[-1] - truth.p[0]).tolist(),
                                "farthest_point_m": float(h.max())}))
    print(f"wrote {args.out} (phonenav, {imu.duration:.1f} s, foot walk of {args.walk} strides, "
          f"{truth.meta['distance_m']:.1f} m, seed {args.seed}) and {args.truth_out}")
    return 0


def run(args) -> int:
    """Simulate the run the arguments ask for, write the recording and its truth.

    Args:
        args: the parsed ``argparse`` namespace of ``simulate``.

    Returns:
        Exit code 0 (bad input raises ``UsageError``, exit 2).
    """
    from ..artefacts import parse_artefacts
    from .main import UsageError
    from .common import load_profile, protect_outputs

    trailing = getattr(args, "out_after_size", None)
    if trailing is not None:
        if args.out is not None:
            raise UsageError(f"two recordings to write: {args.out} and {trailing}")
        args.out = trailing
    if args.out is None:
        raise UsageError("OUT is missing: the recording to write (e.g. box.zip)")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    if args.walk is not None:
        return _walk_run(args)
    if args.format == "phonenav" and args.out.lower().endswith(".zip"):
        raise UsageError(f"{args.out}: the phonenav format is a .csv file or a folder, not a .zip")
    if args.lever_arm is not None and not math.hypot(*args.lever_arm) <= 0.5:
        raise UsageError(f"--lever-arm {' '.join(f'{x:g}' for x in args.lever_arm)}: give a lever arm of at most "
                         "0.5 m (metres, not mm)")
    if args.still is not None and not (0 < args.still <= MAX_STILL_MINUTES):
        raise UsageError(f"--still: minutes must be in (0, {MAX_STILL_MINUTES:g}], got {args.still:g}")
    calibration = args.still is not None or args.poses is not None
    size = points = None
    if not calibration:
        size = _size_for(args.shape, args.size)
        if args.shape in ("polygon", "path"):
            if not args.points:
                raise UsageError(f"the {args.shape} needs --points 'x,y;x,y;...'")
            points = parse_points(args.points)
            from ..shapes import get_shape

            least = get_shape(args.shape).n_rests - (1 if args.shape == "polygon" else 0)
            if len(points) < least:
                raise UsageError(f"--points: the {args.shape} needs at least {least} points, got {len(points)}")
            if (np.linalg.norm(np.diff(points, axis=0), axis=1) < 0.01).any():
                raise UsageError("--points: consecutive points closer than 1 cm (a move needs somewhere to go)")
    args.truth_out = args.truth or default_truth_path(args.out)
    protect_outputs(args, ("profile",), ("out", "truth_out"), recordings=("out",) + (() if args.truth_out.lower()
                    .endswith(".json") else ("truth_out",)), folders=())
    profile = load_profile(args.profile)
    try:
        artefacts = parse_artefacts(args.artefact)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        if calibration:
            shape, motion, sim = _calibration_run(args, profile, artefacts)
        else:
            shape = args.shape
            motion, sim = simulate_recording(args.shape, size, profile, args.seed, points, args.lever_arm, artefacts)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    truth_path = write_run(args.out, args.format, motion, sim, shape, profile, args.seed, args.truth, artefacts,
                           metadata=lambda: truth_metadata(args, args.out, args.profile, profile))
    extra = f", artefacts {' '.join(artefacts.describe())}" if artefacts else ""
    print(f"wrote {args.out} ({args.format}, {sim.imu.duration:.1f} s, {len(motion.rests)} rests, "
          f"profile {getattr(profile, 'name', 'custom')}, seed {args.seed}{extra}) and {truth_path}")
    return 0
