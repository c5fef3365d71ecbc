"""The seed's Kalman-filter experiment (ch. 6), made real, and the same data through the full filter.

1. ``seed_pseudocode``: the seed square (0.3 m, ch. 5) with ``seed2012`` noise, processed as the
   seed's pseudocode says: linearised KF (LKF, no feedback) around the mechanised trajectory,
   time update at 100 Hz (``cov_step = 1``), one ZUPT (``H = [0, I, 0, 0, 0]``) at the *start* of
   each rest, no smoother; initial 1-sigma 1 mm, 1 mm/s, 1 deg (known start attitude ``R = I``).
2. ``smoothed_true_rests``: feedback filter (TKF), ZUPT + ZARU at every 10th sample of each true
   rest, RTS smoother.
3. ``smoothed_detected_rests``: as 2 with the rests found by :func:`phonenav.rests.detect_rests`
   and the start attitude from leveling at the first rest.

Side errors: ``|corner_k - corner_{k-1}| - 0.3 m`` for the four sides (corner_0 = the start).
"""

from __future__ import annotations

import numpy as np

from .eskf import FilterConfig, Solution, run_filter
from .imu import preset, simulate
from .motion import seed_square

SIDE = 0.3


def _sides(sol: Solution, start: np.ndarray) -> np.ndarray:
    pts = np.vstack([start, sol.corners])
    return np.linalg.norm(np.diff(pts, axis=0), axis=1)


def seed_filter_runs(rng_seed: int = 0) -> dict:
    """Run the three variants; returns ``motion``, ``imu``, ``truth`` and the three Solutions.

    Args:
        rng_seed: seed of the ``numpy.random.Generator`` that draws the ``seed2012`` sensor errors
            and noise.

    Returns:
        dict with ``motion``, ``imu``, ``truth``, ``profile``, ``true_rests`` (sample indices),
        ``true_errors``, ``detected_rests`` and the Solutions ``seed_pseudocode``,
        ``smoothed_true_rests``, ``smoothed_detected_rests``.
    """
    from .rests import detect_rests

    m = seed_square()
    prof = preset("seed2012")
    sim = simulate(m, prof, np.random.default_rng(rng_seed))
    imu = sim.imu
    truth = m.sample(imu.t)
    true_rests = np.searchsorted(imu.t, m.rests)
    seed_cfg = FilterConfig(mode="linearized", cov_step=1, rest_step=1, rest_update="start",
                            zaru=False, R0=np.eye(3), sigma_p0=1e-3, sigma_v0=1e-3,
                            sigma_att0=np.radians(1.0))
    out = {"motion": m, "imu": imu, "truth": truth, "profile": prof, "true_rests": true_rests,
           "true_errors": sim.truth.errors}
    out["seed_pseudocode"] = run_filter(imu, true_rests, prof, seed_cfg, smooth=False)
    out["smoothed_true_rests"] = run_filter(imu, true_rests, prof, FilterConfig(R0=np.eye(3)))
    detected = detect_rests(imu, profile=prof)
    out["detected_rests"] = detected
    out["smoothed_detected_rests"] = run_filter(imu, detected, prof, FilterConfig())
    return out


def _summary(sol: Solution, truth, start) -> dict:
    sides = _sides(sol, start)
    err = sides - SIDE
    true_c = truth.p[sol.corner_index]
    return {
        "n_rests": int(len(sol.corner_index)),
        "rest_times_s": [[float(truth.t[a]), float(truth.t[b - 1])] for a, b in sol.rests],
        "sides_m": sides.tolist(),
        "side_errors_m": err.tolist(),
        "side_rms_m": float(np.sqrt(np.mean(err**2))),
        "corner_errors_m": np.linalg.norm(sol.corners - true_c, axis=1).tolist(),
        "corner_sigma_m": [float(np.sqrt(np.trace(c[:3, :3]))) for c in sol.corner_state_cov],
        "final_position_error_m": float(np.linalg.norm(sol.p[-1] - truth.p[-1])),
    }


def seed_filter_experiment(rng_seed: int = 0, runs: dict | None = None) -> dict:
    """Numbers of the seed KF experiment (see the module docstring).

    Args:
        rng_seed: seed of the simulated run (recorded in the output; used only when ``runs`` is None).
        runs: output of :func:`seed_filter_runs` to reuse, or None to compute it.

    Returns:
        JSON-ready dict: per variant the rest count, side lengths and their errors against 0.3 m,
        corner errors and sigmas, final position error (all m).
    """
    r = runs if runs is not None else seed_filter_runs(rng_seed)
    start = r["truth"].p[0]
    out = {"rng_seed": int(rng_seed), "profile": "seed2012", "side_m": SIDE}
    for key in ("seed_pseudocode", "smoothed_true_rests", "smoothed_detected_rests"):
        out[key] = _summary(r[key], r["truth"], start)
    out["smoothed_detected_rests"]["n_rests_true"] = int(len(r["true_rests"]))
    return out
