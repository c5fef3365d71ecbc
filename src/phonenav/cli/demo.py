"""``phonenav demo``: simulate a box measured with a smartphone, measure it, compare with the truth.

Writes the simulated recording (phyphox zip), its truth, the measurement JSON and the HTML
report into ``--out``. The phone touches the corners with its bottom-left corner while its IMU
sits ``LEVER_ARM`` from it (as in a real phone); the measurement is told so (``--lever-arm``).
"""

from __future__ import annotations

import argparse
import os

#: From the phone's bottom-left corner to its IMU, m, phone axes (a 7 x 15 cm phone, IMU mid-width).
LEVER_ARM = (0.035, 0.05, 0.0)


def register(sub) -> None:
    """Add the ``demo`` sub-command to the sub-parsers.

    Args:
        sub: the ``add_subparsers()`` object of the ``phonenav`` parser.
    """
    p = sub.add_parser("demo", help="simulate a box, measure it, show truth vs measurement and a report",
                       description="Simulate a 40 x 30 x 20 cm box measured with a smartphone (phyphox zip), "
                                   "measure it and write the truth, the measurement JSON and an HTML report.")
    p.add_argument("--out", default="demo-out", metavar="DIR", help="output folder (default demo-out)")
    p.add_argument("--seed", type=int, default=1, help="random seed of the simulation (default 1)")
    p.add_argument("--size", nargs=3, type=float, default=[0.40, 0.30, 0.20], metavar=("L", "W", "H"),
                   help="box length, width, height, m (default 0.40 0.30 0.20)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``phonenav demo``; returns the exit code.

    Args:
        args: the parsed arguments.
    """
    from ..imu import DEFAULT_PROFILE, preset
    from ..io import write_json
    from ..io.outputs import staged_folder
    from .common import protect_outputs
    from .main import UsageError
    from .measure import measure_file, measure_output
    from .simulate import MAX_SIZE_M, simulate_recording, truth_dict, truth_metadata, write_run

    if not all(0.05 <= v <= MAX_SIZE_M for v in args.size):
        raise UsageError(f"--size {' '.join(f'{v:g}' for v in args.size)}: give sides from 0.05 to {MAX_SIZE_M:g} m")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    protect_outputs(args, (), ("out",), folders=("out",), labels={"out": "--out"})
    profile = preset("smartphone")
    motion, sim = simulate_recording("box", args.size, profile, args.seed, lever_arm=LEVER_ARM)
    imu = sim.imu
    final = {name: os.path.join(args.out, name) for name in ("box.zip", "truth.json", "measurement.json", "report")}
    L, W, H = args.size
    with staged_folder(args.out) as tmp:
        rec = os.path.join(tmp, "box.zip")
        write_run(rec, "phyphox", motion, sim, "box", profile, args.seed, os.path.join(tmp, "truth.json"),
                  metadata=lambda: truth_metadata(args, rec, "smartphone", profile, final["box.zip"], command="demo"))
        print(f"simulated a {L * 100:g} x {W * 100:g} x {H * 100:g} cm box, smartphone IMU, seed {args.seed}: "
              f"{imu.duration:.1f} s -> {final['box.zip']}")
        print(f"IMU {LEVER_ARM[0] * 100:g} cm right and {LEVER_ARM[1] * 100:g} cm up the screen from the phone's "
              f"corner that touches the box (measured with --lever-arm {' '.join(f'{x:g}' for x in LEVER_ARM)})")
        m_profile = preset(DEFAULT_PROFILE)
        m = measure_file(rec, "box", m_profile, lever_arm=LEVER_ARM)  # as `phonenav measure` does
        m.source = final["box.zip"]
        truth = truth_dict(motion, "box")
        print(m.summary(truth))
        write_json(os.path.join(tmp, "measurement.json"),
                   measure_output(m, "demo", argparse.Namespace(shape="box", lever_arm=list(LEVER_ARM), **vars(args)),
                                  rec, DEFAULT_PROFILE, m_profile, final["box.zip"]))
        from ..report import write_report

        write_report(os.path.join(tmp, "report"), m, title="phonenav demo: a simulated box", truth=truth)
    print(f"wrote {final['truth.json']}, {final['measurement.json']} and {os.path.join(final['report'], 'index.html')}")
    return 0
