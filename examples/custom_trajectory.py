"""Build your own trajectory, simulate the phone on it, and run the filter.

Four rests along a zig-zag on a table tilted by 3 degrees: waypoints in the table frame, moves of
1.5-2.5 s with the phone turning (heading changes), a hand wobble and a bulged path. The rests are
detected from the data, the error-state filter applies zero-velocity (and zero-rate) updates at
them, and the RTS smoother spreads that information back over the moves.
"""

from __future__ import annotations

import os

import numpy as np

from phonenav.eskf import run_filter
from phonenav.imu import preset, simulate_imu
from phonenav.motion import scenario
from phonenav.rests import detect_rests
from phonenav.strapdown import mechanise

WAYPOINTS = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.3, 0.05], [0.9, 0.3, 0.05]]  # m, table frame


def main(fast: bool = False, seed: int = 5) -> dict:
    motion = scenario(WAYPOINTS, move_durations=[1.5, 2.5, 2.0], rest_durations=2.0,
                      heading_changes=np.radians([20.0, -35.0, 10.0]),
                      wobble=np.radians([2.0, 2.0, 3.0]), wobble_cycles=1.0,
                      bulge=[[0.0, 0.02, 0.0], [0.01, 0.0, 0.01], [0.0, -0.02, 0.0]],
                      tilt=np.radians([3.0, -2.0]))
    truth = motion.truth()
    profile = preset("smartphone")
    imu = simulate_imu(motion, profile, np.random.default_rng(seed))
    rests = detect_rests(imu, profile=profile)
    print(f"{imu.duration:.1f} s, {len(rests)} rests found (true {len(truth.rests)})")
    sol = run_filter(imu, rests, profile)
    corners = np.asarray(sol.corners)
    err = np.linalg.norm(corners - corners[0] - (truth.corners - truth.corners[0]), axis=1)
    d_true = np.linalg.norm(np.diff(truth.corners, axis=0), axis=1)
    d_meas = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    free = mechanise(imu, R0=truth.R[0])
    free_err = float(np.linalg.norm(free.p[-1] - truth.p[-1]))
    for k, (a, b) in enumerate(zip(d_meas, d_true)):
        print(f"  rest {k + 1} -> {k + 2}: {a * 1e3:7.1f} mm (true {b * 1e3:7.1f}, error {(a - b) * 1e3:+.1f})")
    print(f"  corner position errors (mm, relative to the first): {np.round(err * 1e3, 1).tolist()}"
          " (they include the heading error, which zero-velocity updates cannot observe; distances do not)")
    print(f"  without the filter (free inertial) the end point is off by {free_err * 1e3:.0f} mm")
    return {"n_rests": len(rests), "distances": d_meas, "true_distances": d_true, "corner_errors": err,
            "free_inertial_error": free_err}


if __name__ == "__main__":
    main(fast=os.environ.get("PHONENAV_FAST") == "1")
