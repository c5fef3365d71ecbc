"""How often the reader's accelerometer-gyro check (phonenav.io.consistency) raises a false alarm on
clean recordings, and how often it catches damaged ones: an accelerometer with x and z swapped, a
gyro in deg/s under a rad/s label.

Simulated boxes: every artefact family of :mod:`phonenav.accuracy.families`, ``N`` boxes each, on
one side of the held-out split (``dev``: seed 0 and the DEV motion styles; ``held_out``: seed 1000
and the held-out styles), read back through the reader as the accuracy study does. Real walks (when
../shared/data is there): the IPOL walks of subjects 1-2 and the x-io walk (development), subject 3
(held out).
Usage: ``python benchmarks/study_consistency.py dev|held_out [N]`` (default 12 boxes per family).
"""

from __future__ import annotations

import glob
import os
import sys

import numpy as np


def _verdicts(t, accel, gyro):
    from phonenav.io.consistency import axis_fit

    out = {}
    for name, a, w in (("clean", accel, gyro), ("swap_xz", accel[:, [2, 1, 0]], gyro),
                       ("deg_as_rad", accel, np.degrees(gyro))):
        fit = axis_fit(t, a, t, w)
        out[name] = (bool(fit is not None and fit.axes_inconsistent), bool(fit is not None and fit.unit_inconsistent))
    return out


def boxes(split_name: str, n: int) -> None:
    from phonenav.accuracy.families import FAMILIES, SPLITS
    from phonenav.accuracy.study import StudyConfig, build_run, run_artefacts, through_reader
    from phonenav.data import RecordingError
    from phonenav.imu import simulate

    split = SPLITS[split_name]
    print(f"{'family':>13} {'boxes':>5} {'false alarms':>12} {'swap_xz caught':>14} {'deg/s caught':>12}")
    total = np.zeros(4, int)
    for fam in FAMILIES:
        cfg = StudyConfig(family=fam, seed=split.seed, n_runs=n, motion={"style": split.styles})
        row = np.zeros(4, int)
        for i in range(n):
            _, mot, srng = build_run(cfg, i)
            art = run_artefacts(cfg, i)
            sim = simulate(mot, art.sensor(cfg.profile) if art else cfg.profile, srng,
                           artefacts=art.stream() if art else None)
            try:
                imu = through_reader(sim) if art else sim.imu
            except RecordingError:
                row[1] += 1  # the reader refused the clean recording
                row[0] += 1
                continue
            v = _verdicts(imu.t, imu.accel, imu.gyro)
            row += [1, any(v["clean"]), any(v["swap_xz"]), v["deg_as_rad"][1]]
        total += row
        print(f"{fam:>13} {row[0]:>5} {row[1]:>12} {row[2]:>14} {row[3]:>12}")
    print(f"{'all':>13} {total[0]:>5} {total[1]:>12} {total[2]:>14} {total[3]:>12}")


def walks() -> None:
    from phonenav.io import read_recording

    data = next((d for d in (os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data"), "/work/shared/data")
                 if os.path.isdir(d)), None)
    if data is None:
        print("real walks: ../shared/data is not here")
        return
    ipol = sorted(glob.glob(os.path.join(data, "ipol-gait-s1-3", "*_?f.txt")))
    sets = {"dev (subjects 1-2, x-io)": [f for f in ipol if os.path.basename(f)[0] in "12"]
            + [os.path.join(data, "xio-long-walk", "long_walk.csv")],
            "held out (subject 3)": [f for f in ipol if os.path.basename(f).startswith("3")]}
    print(f"{'walks':>26} {'n':>3} {'false alarms':>12} {'swap_xz caught':>14} {'deg/s caught':>12}")
    for name, files in sets.items():
        row = np.zeros(3, int)
        for f in files:
            try:
                d = read_recording(f)
            except Exception:  # noqa: BLE001 - a refusal of a clean walk is a false alarm
                row[0] += 1
                continue
            v = _verdicts(d.t, d.accel, d.gyro)
            row += [any(v["clean"]) or d.has_notice("units-corrected"), any(v["swap_xz"]), v["deg_as_rad"][1]]
        print(f"{name:>26} {len(files):>3} {row[0]:>12} {row[1]:>14} {row[2]:>12}")


if __name__ == "__main__":
    split = sys.argv[1] if len(sys.argv) > 1 else "dev"
    boxes(split, int(sys.argv[2]) if len(sys.argv) > 2 else 12)
    walks()
