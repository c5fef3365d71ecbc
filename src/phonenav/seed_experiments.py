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

And the seed's ch. 5 experiment (:func:`seed_navigation_runs`): the square mechanised by forward
Euler and by the high-order integrator, noise-free and with ``seed2012`` noise.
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


def _errors(sol, truth) -> dict:
    e = np.linalg.norm(sol.p - truth.p, axis=1)
    return {
        "max_position_error_m": float(e.max()),
        "final_position_error_m": float(e[-1]),
        "max_velocity_error_m_s": float(np.linalg.norm(sol.v - truth.v, axis=1).max()),
    }


def _bias_drift(errors, t: float, g: float) -> float:
    """Position error (m) after ``t`` s from constant biases alone, phone level and still-ish:
    ``b_a t^2/2 + (b_g x [0, 0, g]) t^3/6`` (the gyro bias tilts the frame, leaking gravity)."""
    b_a, b_g = np.asarray(errors.accel_bias), np.asarray(errors.gyro_bias)
    return float(np.linalg.norm(b_a * t**2 / 2 + np.cross(b_g, [0.0, 0.0, g]) * t**3 / 6))


def seed_navigation_runs(seed: int, runs: int, g: float, rate_hz: float, profile: str) -> dict:
    """The seed's ch. 5 experiment: the 0.3 m square's noise-free and noisy IMU data mechanised
    by forward Euler and by the high-order integrator from the true start state.

    Args:
        seed: seed of the ``numpy.random.Generator`` from which the noisy runs' generators are spawned.
        runs: number of noisy runs (each its own spawned generator).
        g: local gravity, m/s^2, used by the simulation and the mechanisation alike.
        rate_hz: sample rate, Hz.
        profile: preset name of the noisy runs' sensor.

    Returns:
        ``truth``, ``clean_solutions`` (per method), ``noisy`` (the runs' ImuData),
        ``noisy_solutions`` (per run, per method) and ``summary``: ``noise_free`` (per method: max
        and final position error norm over the 16 s, max velocity error) and ``runs`` (per noisy
        run: the position error norm after 16 s per method, the Euler - high difference and what
        the constant biases alone would give).
    """
    from .imu import simulate_imu
    from .strapdown import mechanise

    truth = seed_square().truth(rate_hz)
    x0 = dict(p0=truth.p[0], v0=truth.v[0], R0=truth.R[0], g=g)
    methods = ("euler", "high")

    clean = simulate_imu(truth, preset("ideal"), np.random.default_rng(seed), g=g)
    clean_sols = {m: mechanise(clean, method=m, **x0) for m in methods}

    rngs = np.random.default_rng(seed).spawn(runs)
    noisy, noisy_sols, run_summary = [], [], []
    for k, rng in enumerate(rngs, start=1):
        sim = simulate(truth, preset(profile), rng, g=g)
        imu = sim.imu
        sols = {m: mechanise(imu, method=m, **x0) for m in methods}
        noisy.append(imu)
        noisy_sols.append(sols)
        drift = {m: float(np.linalg.norm(sols[m].p[-1] - truth.p[-1])) for m in methods}
        run_summary.append({
            "run": k,
            "euler_drift_m": drift["euler"],
            "high_drift_m": drift["high"],
            "euler_minus_high_m": float(np.linalg.norm(sols["euler"].p[-1] - sols["high"].p[-1])),
            "bias_drift_estimate_m": _bias_drift(sim.truth.errors, truth.t[-1] - truth.t[0], g),
        })

    summary = {
        "seed": int(seed),
        "profile": profile,
        "rate_hz": rate_hz,
        "duration_s": float(truth.t[-1] - truth.t[0]),
        "noise_free": {m: _errors(s, truth) for m, s in clean_sols.items()},
        "runs": run_summary,
    }
    return {"truth": truth, "clean_solutions": clean_sols, "noisy": noisy, "noisy_solutions": noisy_sols,
            "summary": summary}
