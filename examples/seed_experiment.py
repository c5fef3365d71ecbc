"""The seed thesis's experiment (Kyllo 2012, ch. 5), redone: a 0.3 m square, Euler vs RK4, then ZUPTs.

The phone moves +x, +y, -x, -y along a 0.3 m square (``a = f sin(pi t)`` for 2 s per side, 2 s
rests), 100 Hz, with the seed's noise and biases (``seed2012`` preset). Three navigators:
forward Euler (the seed's integrator, fixed), the 4th-order integrator, and the error-state
filter with zero-velocity updates at the four rests plus the RTS smoother.
(``phonenav seed`` does the same with figures.)
"""

from __future__ import annotations

import os

import numpy as np

from phonenav.eskf import run_filter
from phonenav.imu import preset, simulate_imu
from phonenav.motion import seed_square
from phonenav.strapdown import mechanise


def main(fast: bool = False, seed: int = 2012) -> dict:
    truth = seed_square().truth(100.0)
    x0 = dict(p0=truth.p[0], v0=truth.v[0], R0=truth.R[0])
    out = {}
    clean = simulate_imu(truth, preset("ideal"), np.random.default_rng(seed))
    for method in ("euler", "high"):
        sol = mechanise(clean, method=method, **x0)
        out[f"noise_free_{method}_m"] = float(np.linalg.norm(sol.p - truth.p, axis=1).max())
    prof = preset("seed2012")
    noisy = simulate_imu(truth, prof, np.random.default_rng(seed))
    for method in ("euler", "high"):
        sol = mechanise(noisy, method=method, **x0)
        out[f"noisy_{method}_m"] = float(np.linalg.norm(sol.p[-1] - truth.p[-1]))
    rests = [(int(np.searchsorted(noisy.t, a)), int(np.searchsorted(noisy.t, b, side="right")))
             for a, b in truth.rests]
    kf = run_filter(noisy, rests, prof)
    corner_err = np.linalg.norm(np.asarray(kf.corners) - truth.corners, axis=1)
    out["zupt_corner_errors_m"] = corner_err.tolist()
    print("position error over the 16 s square (m):")
    print(f"  noise-free data, largest: Euler {out['noise_free_euler_m']:.2e}, RK4 {out['noise_free_high_m']:.2e}")
    print(f"  seed noise+bias, at 16 s: Euler {out['noisy_euler_m']:.3f}, RK4 {out['noisy_high_m']:.3f}  (free inertial drift)")
    print("  filter + ZUPTs + smoother, corner errors (mm): " + ", ".join(f"{e * 1e3:.2f}" for e in corner_err))
    return out


if __name__ == "__main__":
    main(fast=os.environ.get("PHONENAV_FAST") == "1")
