"""Speed of the Monte Carlo accuracy study: 200 seeded ~30 s boxes at 100 Hz, all cores.

:func:`phonenav.accuracy.run_study` with the ``smartphone`` preset, moves U(2.0, 3.0) s and rests
U(2.0, 3.5) s (about 29 s per box), sides U(0.1, 0.6) m, rests detected. The numba code is
compiled (or loaded from its cache) once in this process before timing; the pool forks from it,
so the timed part is pool start-up plus the 200 runs. Goal: under 60 s on 2 cores.
Usage: ``python benchmarks/bench_montecarlo.py [N_RUNS]`` (default 200).
"""

from __future__ import annotations

import dataclasses
import sys
import time

N_RUNS = 200
GOAL_S = 60.0


def _config(n_runs: int):
    from phonenav.accuracy import StudyConfig

    return StudyConfig(shape="box", size_range=(0.1, 0.6), n_runs=n_runs, seed=2026,
                       motion={"move_range": (2.0, 3.0), "rest_range": (2.0, 3.5)})


def run(n_runs: int = N_RUNS) -> dict:
    from phonenav import accuracy

    cfg = _config(n_runs)
    t0 = time.perf_counter()
    accuracy.simulate_run(cfg, 0)  # compile / load the numba code once, before forking
    warm = time.perf_counter() - t0
    workers = accuracy.default_workers()
    t0 = time.perf_counter()
    res = accuracy.run_study(cfg, workers=workers)
    wall = time.perf_counter() - t0
    t1 = time.perf_counter()
    accuracy.run_study(dataclasses.replace(cfg, n_runs=20), workers=1)
    serial = (time.perf_counter() - t1) / 20
    durations = [r["duration_s"] for r in res.runs]
    sides = res.stats("sides")
    out = {
        f"montecarlo_{n_runs}_boxes_s": wall,
        "montecarlo_per_run_serial_ms": 1e3 * serial,
        "montecarlo_workers": workers,
        "montecarlo_mean_box_duration_s": sum(durations) / len(durations),
        "montecarlo_warmup_s": warm,
        "montecarlo_failed_runs": res.summary()["n_failed"],
        "montecarlo_side_rms_mm": 1e3 * sides["rms"],
    }
    print(f"{'metric':<34} {'value':>10}")
    for k, v in out.items():
        print(f"{k:<34} {v:>10.3f}" if isinstance(v, float) else f"{k:<34} {v:>10}")
    print(f"{n_runs} boxes of {out['montecarlo_mean_box_duration_s']:.1f} s in {wall:.1f} s on {workers} "
          f"worker(s): goal < {GOAL_S:g} s {'met' if wall < GOAL_S else 'NOT met'}")
    return out


if __name__ == "__main__":
    run(int(sys.argv[1]) if len(sys.argv) > 1 else N_RUNS)
