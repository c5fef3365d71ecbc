"""``phonenav simulate``: a realistic hand-held measuring run as a phone export, plus its truth.

A :func:`phonenav.motion.realistic` run (minimum-jerk moves, rests, wobble, heading changes,
curved paths) through :func:`phonenav.imu.simulate_imu` (separate accelerometer and gyro clocks),
written with :func:`phonenav.io.write_recording` in the chosen app format, and a truth
JSON (corners, sides, dimensions, area, volume, rest times, profile, seed, the drawn sensor errors).
"""

from __future__ import annotations

import os

import numpy as np

from ..geometry import polygon_area
from ..shapes import NAMES


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate a measuring run as a phone recording (+ truth.json)",
                       description="Simulate resting a phone on the corners of a shape and write the IMU "
                                   "data as a phone app would export it, with the truth next to it.")
    p.add_argument("out", metavar="OUT", help="recording to write: .zip or folder (phyphox, sensorlogger), .csv or folder (phonenav)")
    p.add_argument("--shape", choices=NAMES, default="box")
    p.add_argument("--size", nargs="+", type=float, metavar="M", default=None,
                   help="L W (rectangle) or L W H (box), metres (default 0.40 0.30 0.20)")
    p.add_argument("--points", metavar="X,Y[,Z];...", help="corners for polygon/path, metres, e.g. '0,0;0.4,0;0.2,0.3'")
    p.add_argument("--profile", default="smartphone", metavar="SENSOR", help="preset name or profile JSON (default smartphone)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--format", choices=("phyphox", "sensorlogger", "phonenav"), default="phyphox")
    p.add_argument("--truth", metavar="PATH", help="truth JSON (default: OUT without extension + .truth.json)")
    p.add_argument("--lever-arm", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="put the IMU this far (m, phone axes) from the phone's point that touches the corners")
    p.set_defaults(func=run)


def parse_points(text: str) -> np.ndarray:
    from .main import UsageError

    try:
        pts = [[float(v) for v in item.split(",")] for item in text.replace(" ", "").split(";") if item]
        P = np.array([p + [0.0] * (3 - len(p)) for p in pts], float)
    except ValueError:
        raise UsageError(f"--points {text!r}: want 'x,y[,z];x,y[,z];...' in metres") from None
    if P.ndim != 2 or P.shape[1] != 3:
        raise UsageError(f"--points {text!r}: each point needs 2 or 3 coordinates")
    return P


def truth_dict(motion, shape: str) -> dict:
    """True corners, sides and dimensions in the keys of the ``measure`` JSON, plus rest times."""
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


def simulate_run(shape: str, size, profile, seed: int, points=None, lever_arm=None):
    """(motion, imu) of one seeded realistic run."""
    from ..imu import simulate_imu
    from ..motion import realistic

    rng = np.random.default_rng(seed)
    motion = realistic(shape, size, rng, points=points, lever_arm=lever_arm)
    imu = simulate_imu(motion, profile, rng)
    return motion, imu


def default_truth_path(out: str) -> str:
    base = out.rstrip("/\\")
    root, ext = os.path.splitext(base)
    return (root if ext.lower() in (".zip", ".csv") else base) + ".truth.json"


def write_run(out: str, fmt: str, motion, imu, shape: str, profile, seed: int, truth_path: str | None = None) -> str:
    """Write the recording and the truth JSON; returns the truth path."""
    from ..data import ImuData
    from ..io import write_json, write_recording

    s = imu.meta.get("streams")
    streams = None
    if s is not None and fmt != "phonenav":
        streams = {"accel": (s["t_accel"], s["accel"]), "gyro": (s["t_gyro"], s["gyro"])}
    meta = {k: v for k, v in imu.meta.items() if k not in ("streams", "true_errors")}
    clean = ImuData(imu.t, imu.accel, imu.gyro, imu.temperature, meta)
    write_recording(out, clean, fmt, streams=streams)
    truth = truth_dict(motion, shape)
    truth.update(profile=getattr(profile, "name", "custom"), seed=int(seed), format=fmt, recording=out)
    te = imu.meta.get("true_errors")
    if te is not None and hasattr(te, "to_dict"):
        truth["true_errors"] = te.to_dict()
    truth_path = truth_path or default_truth_path(out)
    write_json(truth_path, truth)
    return truth_path


def _size_for(shape: str, size):
    from .main import UsageError

    if shape in ("polygon", "path"):
        return None
    size = list(size) if size else [0.40, 0.30, 0.20]
    need = 3 if shape == "box" else 2
    if len(size) < need:
        raise UsageError(f"--size: the {shape} needs {need} numbers (L W{' H' if need == 3 else ''}), got {len(size)}")
    if any(v <= 0 for v in size[:need]):
        raise UsageError("--size: sizes must be positive (metres)")
    return size[:need]


def run(args) -> int:
    from .main import UsageError
    from .common import load_profile

    profile = load_profile(args.profile)
    size = _size_for(args.shape, args.size)
    points = None
    if args.shape in ("polygon", "path"):
        if not args.points:
            raise UsageError(f"the {args.shape} needs --points 'x,y;x,y;...'")
        points = parse_points(args.points)
    motion, imu = simulate_run(args.shape, size, profile, args.seed, points, args.lever_arm)
    truth_path = write_run(args.out, args.format, motion, imu, args.shape, profile, args.seed, args.truth)
    print(f"wrote {args.out} ({args.format}, {imu.duration:.1f} s, {len(motion.rests)} rests, "
          f"profile {getattr(profile, 'name', 'custom')}, seed {args.seed}) and {truth_path}")
    return 0
