"""Filter + smoother speed and memory at N = 1e4, 1e5, 1e6 samples; accuracy vs covariance step.

Data: 100 Hz, a 2-s rest every 4 s (2-s minimum-jerk moves between random points within 0.5 m),
``smartphone`` preset, true rests. Forward filter and smoother timed separately (after a warm-up
run that compiles the numba kernels), peak RSS of one filter + smoother run in a fresh process.
Accuracy: seeded realistic boxes (0.1-0.6 m sides), side errors for covariance steps 1, 5, 10, 20.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import measure_in_subprocess  # noqa: E402

SIZES = (10_000, 100_000, 1_000_000)


def _data(n: int, seed: int = 0):
    from phonenav import imu as imum
    from phonenav import motion

    rng = np.random.default_rng(seed)
    k = int(np.ceil(n / 400)) + 1
    pts = np.cumsum(rng.uniform(-0.25, 0.25, size=(k, 3)) * [1, 1, 0.2], axis=0)
    pts -= pts[0]
    m = motion.path(pts, move_durations=2.0, rest_durations=2.0)
    prof = imum.preset("smartphone")
    d = imum.simulate_imu(m, prof, rng)
    d = d.slice(0, min(n, len(d)))
    t = d.t
    rests = np.searchsorted(t, m.rests)
    rests = rests[rests[:, 1] > rests[:, 0]]
    return d, [tuple(r) for r in rests], prof


def _timed(n: int):
    from phonenav.eskf import FilterConfig, run_filter

    d, rests, prof = _data(n)
    small, rs, _ = _data(2000, 1)
    run_filter(small, rs, prof)  # compile / load the numba cache
    sol = run_filter(d, rests, prof, FilterConfig())
    return sol.meta["timing"]["filter_s"], sol.meta["timing"]["smoother_s"], len(d)


def _rss(n: int):
    from phonenav.eskf import run_filter

    d, rests, prof = _data(n)
    run_filter(d, rests, prof)
    return len(d)


def accuracy(n_runs: int = 40, steps=(1, 5, 10, 20), seed: int = 7):
    """Side errors (corner-to-corner distances) of seeded realistic boxes per covariance step."""
    from phonenav import imu as imum
    from phonenav import motion
    from phonenav.eskf import FilterConfig, run_filter

    prof = imum.preset("smartphone")
    errs = {s: [] for s in steps}
    for r in range(n_runs):
        rng = np.random.default_rng(seed * 1000 + r)
        size = rng.uniform(0.1, 0.6, size=3)
        m = motion.realistic("box", size=size, rng=rng)
        d = imum.simulate_imu(m, prof, rng)
        rests = np.searchsorted(d.t, m.rests)
        for s in steps:
            sol = run_filter(d, rests, prof, FilterConfig(cov_step=s, rest_step=s))
            true = m.sample(d.t[sol.corner_index]).p
            est = np.linalg.norm(np.diff(sol.corners, axis=0), axis=1)
            tru = np.linalg.norm(np.diff(true, axis=0), axis=1)
            errs[s].append(np.abs(est - tru))
    out = {}
    for s in steps:
        e = np.concatenate(errs[s])
        out[s] = (float(np.median(e)), float(np.percentile(e, 95)))
    return out


def run() -> dict:
    fs, ss, rss = {}, {}, {}
    print(f"{'N':>9} {'filter samples/s':>18} {'smoother samples/s':>20} {'peak RSS MB':>12}")
    for n in SIZES:
        _, _, (tf, ts, nn) = measure_in_subprocess(_timed, n)
        _, peak, _ = measure_in_subprocess(_rss, n)
        fs[str(n)] = nn / tf
        ss[str(n)] = nn / ts
        rss[str(n)] = peak
        print(f"{nn:>9} {nn / tf:>18,.0f} {nn / ts:>20,.0f} {peak / 1e6:>12.0f}", flush=True)
    print("note: peak RSS includes simulating the IMU data of the run")
    t0 = time.perf_counter()
    acc = accuracy()
    print(f"side |error| over 40 seeded realistic boxes (0.1-0.6 m), per covariance step "
          f"({time.perf_counter() - t0:.0f} s):")
    print(f"{'cov_step':>9} {'median mm':>10} {'p95 mm':>8}")
    for s, (med, p95) in acc.items():
        print(f"{s:>9} {med * 1e3:>10.3f} {p95 * 1e3:>8.3f}")
    return {
        "filter_samples_per_s": fs,
        "smoother_samples_per_s": ss,
        "filter_smoother_peak_rss_bytes": rss,
        "filter_side_error_median_m_by_cov_step": {str(k): v[0] for k, v in acc.items()},
        "filter_side_error_p95_m_by_cov_step": {str(k): v[1] for k, v in acc.items()},
    }


if __name__ == "__main__":
    run()
