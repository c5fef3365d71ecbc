"""``phonenav seed [--out DIR]``: the seed thesis's chapter-5 experiment, redone with its bugs fixed.

The seed (Kyllo 2012) generated one loop of a 0.3 m square (figs. 5.1-5.6), added noise and
ran the navigation equations by forward Euler (figs. 5.8-5.10), which diverged wildly because
of bugs in its Matlab (R started as zeros, the whole data set's skew matrix fed into the
Euler-rate matrix, a 6-long state). Here: the same motion and noise (``seed2012`` preset,
seeded), the same Euler in DCM form, and a 4th-order integrator beside it.

Each experiment in :data:`EXPERIMENTS` is a function ``(seed) -> (summary dict, figures)``,
figures being ``(file name, make() -> Figure)`` pairs; a later experiment (e.g. the
Kalman filter on the same runs) is appended to that list.
"""

from __future__ import annotations

import json
import os

from ..frames import GRAVITY

DEFAULT_OUT = "phonenav-seed"
DEFAULT_SEED = 2012
RUNS = 3
RATE_HZ = 100.0
PROFILE = "seed2012"


def navigation_experiment(seed: int = DEFAULT_SEED, runs: int = RUNS, g: float = GRAVITY):
    """Seed ch. 5: the square, its noise-free and noisy IMU data, Euler vs high-order runs
    (:func:`phonenav.seed_experiments.seed_navigation_runs`), and their figures.

    Args:
        seed: seed of the ``numpy.random.Generator`` from which the noisy runs' generators are spawned.
        runs: number of noisy runs (each its own spawned generator).
        g: local gravity, m/s^2, used by the simulation and the mechanisation alike.

    Returns:
        ``(summary, figures)``: the JSON-ready summary and ``(file name, make() -> Figure)`` pairs.
    """
    from ..plots import seed as plots
    from ..seed_experiments import seed_navigation_runs

    r = seed_navigation_runs(seed, runs, g, RATE_HZ, PROFILE)
    truth, noisy, noisy_sols, clean_sols = r["truth"], r["noisy"], r["noisy_solutions"], r["clean_solutions"]
    figures = [
        ("fig_5_01_path.png", lambda: plots.fig_5_1_path(truth)),
        ("fig_5_02_position_x.png", lambda: plots.fig_5_2_position_x(truth)),
        ("fig_5_03_velocity_x.png", lambda: plots.fig_5_3_velocity_x(truth)),
        ("fig_5_04_acceleration_x.png", lambda: plots.fig_5_4_acceleration_x(truth)),
        ("fig_5_05_specific_force_noisy.png", lambda: plots.fig_5_5_specific_force(truth, noisy[0], g)),
        ("fig_5_06_angular_rate.png", lambda: plots.fig_5_6_angular_rate(truth, noisy[0])),
        ("fig_5_07_euler_method.png", lambda: plots.fig_5_7_euler_method(truth, (0.4, 0.2, 0.1))),
    ]
    for k in range(runs):
        figures.append((f"fig_5_{8 + k:02d}_navigation_run{k + 1}.png",
                        lambda k=k: plots.fig_nav_run(k + 1, truth, noisy_sols[k], clean_sols, profile=PROFILE)))
    return r["summary"], figures


def filter_experiment(seed: int = DEFAULT_SEED):
    """Seed ch. 6: the square with ``seed2012`` noise through the seed's own scheme (LKF, one
    ZUPT at the start of each rest) and through the feedback filter + RTS smoother with true and
    with detected rests (:mod:`phonenav.seed_experiments`). Returns ``(summary, figures)``.

    Args:
        seed: seed of the simulated ``seed2012`` run (:func:`phonenav.seed_experiments.seed_filter_runs`).

    Returns:
        ``(summary, figures)``: the side errors per variant and ``(file name, make() -> Figure)`` pairs.
    """
    from ..plots import filter as plots
    from ..seed_experiments import seed_filter_experiment, seed_filter_runs

    runs = seed_filter_runs(seed)
    summary = seed_filter_experiment(seed, runs)
    te = runs.get("true_errors")
    sols = {"seed pseudocode (LKF, ZUPT at rest start)": runs["seed_pseudocode"],
            "TKF + RTS, true rests": runs["smoothed_true_rests"],
            "TKF + RTS, detected rests": runs["smoothed_detected_rests"]}
    best = runs["smoothed_detected_rests"]
    figures = [
        ("fig_6_01_filter_path.png", lambda: plots.plot_path(sols, runs["truth"])),
        ("fig_6_02_filter_velocity.png", lambda: plots.plot_velocity(best, runs["truth"])),
        ("fig_6_03_filter_biases.png", lambda: plots.plot_biases(
            best, getattr(te, "accel_bias_series", None), getattr(te, "gyro_bias_series", None))),
    ]
    return summary, figures


#: (name, experiment) pairs run in order by ``phonenav seed``; append new ones here.
EXPERIMENTS = [("navigation", navigation_experiment), ("filter", filter_experiment)]

FILTER_LABELS = {
    "seed_pseudocode": "seed's scheme (LKF, one ZUPT at each rest start, no smoother)",
    "smoothed_true_rests": "feedback filter + RTS smoother, true rests",
    "smoothed_detected_rests": "feedback filter + RTS smoother, detected rests",
}


def format_summary(summary: dict) -> str:
    """Human-readable lines for the navigation experiment's summary.

    Args:
        summary: the merged summary of :func:`run_experiments` (key ``navigation``, optional
            ``filter``); errors in m and m/s.

    Returns:
        The lines joined by newlines.
    """
    nav = summary["navigation"]
    lines = [f"seed square, {nav['duration_s']:g} s at {nav['rate_hz']:g} Hz; "
             f"noise: {nav['profile']} (seed {nav['seed']})",
             "noise-free integration error (max |p - p_true| over the run, final):"]
    for m, e in nav["noise_free"].items():
        lines.append(f"  {m:>5}: {e['max_position_error_m']:.3e} m max, {e['final_position_error_m']:.3e} m final, "
                     f"velocity {e['max_velocity_error_m_s']:.3e} m/s max")
    lines.append("noisy runs, position error after 16 s:")
    for r in nav["runs"]:
        lines.append(f"  run {r['run']}: euler {r['euler_drift_m']:.4f} m, high {r['high_drift_m']:.4f} m "
                     f"(euler - high {r['euler_minus_high_m']:.2e} m; biases alone {r['bias_drift_estimate_m']:.2f} m)")
    lines.append("the drift is the sensors' bias and noise, not the integrator: Euler and high order agree "
                 "to millimetres while both drift by metres.")
    kf = summary.get("filter")
    if kf:
        lines.append(f"Kalman filter with zero-velocity updates, side errors of the {kf['side_m']:g} m square:")
        for key, label in FILTER_LABELS.items():
            r = kf[key]
            errs = ", ".join(f"{e * 1e3:+.1f}" for e in r["side_errors_m"])
            lines.append(f"  {label}: {r['n_rests']} rests; sides {errs} mm (RMS {r['side_rms_m'] * 1e3:.2f} mm)")
    return "\n".join(lines)


def run_experiments(out: str, seed: int = DEFAULT_SEED, progress=None) -> dict:
    """Run every experiment, save its figures in ``out`` and return the merged summary.

    Also writes ``summary.json`` to ``out``.

    Args:
        out: output folder (created if missing).
        seed: random seed passed to every experiment.
        progress: optional callable ``progress(text)`` told each step as it starts.

    Returns:
        dict of experiment name -> summary, plus ``figures`` (the file names written).
    """
    from ..io.figures import save_figure
    from ..io.outputs import staged_folder, write_text

    summary, files = {}, []
    with staged_folder(out) as tmp:
        for name, experiment in EXPERIMENTS:
            if progress:
                progress(f"the {name.replace('_', ' ')} experiment")
            summary[name], figures = experiment(seed)
            for fname, make in figures:
                if progress:
                    progress(f"drawing {fname}")
                save_figure(make(), os.path.join(tmp, fname), dpi=None, tight=True)
                files.append(fname)
        summary["figures"] = files
        write_text(os.path.join(tmp, "summary.json"), json.dumps(summary, indent=2))
    return summary


def register(sub) -> None:
    """Add the ``seed`` sub-command to the sub-parsers.

    Args:
        sub: the ``add_subparsers()`` object of the ``phonenav`` parser.
    """
    p = sub.add_parser("seed", help="reproduce the seed thesis's figures 5.1-5.10 (fixed)",
                       description="Reproduce the 2012 thesis's trajectory generator and navigation "
                                   "simulation (figs. 5.1-5.10) with its bugs fixed: Euler vs a "
                                   "4th-order integrator, noise-free and with the seed's noise.")
    p.add_argument("--out", metavar="DIR", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT}/)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"random seed of the noisy runs (default {DEFAULT_SEED})")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``phonenav seed``: the experiments, their figures and summary in ``--out``.

    Args:
        args: the parsed arguments (``out``, ``seed``).

    Returns:
        The exit code, 0.
    """
    from .common import protect_outputs
    from .main import UsageError

    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    protect_outputs(args, (), ("out",), folders=("out",), labels={"out": "--out"})
    import sys
    import time

    t0 = time.perf_counter()

    def progress(text):
        if sys.stderr.isatty():
            sys.stderr.write(f"\r\033[K[{time.perf_counter() - t0:5.1f} s] {text} ...")
            sys.stderr.flush()

    summary = run_experiments(args.out, args.seed, progress)
    if sys.stderr.isatty():
        sys.stderr.write(f"\r\033[K[{time.perf_counter() - t0:5.1f} s] done\n")
    print(format_summary(summary))
    print(f"wrote {len(summary['figures'])} figures and summary.json to {args.out}/")
    return 0
