"""Filter + smoother speed and memory at N = 1e4, 1e5, 1e6 samples; accuracy vs covariance step.

Data: 100 Hz, a 2-s rest every 4 s (2-s minimum-jerk moves between random points within 0.5 m),
``smartphone`` preset, true rests. Forward filter and smoother timed separately (after a warm-up
run that compiles the numba kernels), peak RSS of one filter + smoother run in a fresh process.
Accuracy: seeded realistic boxes (0.1-0.6 m sides), side errors for covariance steps 1, 5, 10, 20
(covariance and rest-update steps equal) and the default (covariance every 20, rest updates every 10).
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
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


def _save(n: int, folder: str) -> str:
    """Simulate once in this process and store the run, so the measured child holds only it."""
    d, rests, _ = _data(n)
    path = str(Path(folder) / f"run_{n}.npz")
    np.savez(path, t=d.t, accel=d.accel, gyro=d.gyro, rests=np.asarray(rests, np.int64))
    return path


def _load(path: str):
    from phonenav.imu import preset
    from phonenav.data import ImuData

    z = np.load(path)
    return ImuData(z["t"], z["accel"], z["gyro"], meta={"source": path}), z["rests"], preset("smartphone")


def _warm():
    from phonenav.eskf import run_filter

    small, rs, prof = _data(2000, 1)
    run_filter(small, rs, prof)  # compile / load the numba cache


def _timed(path: str):
    from phonenav.eskf import FilterConfig, run_filter

    d, rests, prof = _load(path)
    _warm()
    best = {}
    for _ in range(2):
        sol = run_filter(d, rests, prof, FilterConfig())
        for k, v in dataclasses.asdict(sol.diagnostics.timing).items():
            best[k] = min(best.get(k, np.inf), v)
    return best, len(d)


def _rss(path: str):
    from phonenav.eskf import run_filter

    d, rests, prof = _load(path)
    _warm()
    run_filter(d, rests, prof)
    return len(d)


def accuracy(n_runs: int = 40, configs=None, seed: int = 7):
    """Side errors (corner-to-corner distances) of seeded realistic boxes (sides U(0.1, 0.6) m),
    smartphone preset, true rests, per filter configuration -> {label: (median, p95)} in m."""
    from phonenav import imu as imum
    from phonenav import motion
    from phonenav.eskf import FilterConfig, run_filter

    if configs is None:
        configs = {f"cov_step={s}, rest_step={s}": FilterConfig(cov_step=s, rest_step=s) for s in (1, 5, 10, 20)}
        configs["default (cov_step=20, rest_step=10)"] = FilterConfig()
    prof = imum.preset("smartphone")
    errs = {k: [] for k in configs}
    for r in range(n_runs):
        rng = np.random.default_rng(seed * 1000 + r)
        size = rng.uniform(0.1, 0.6, size=3)
        m = motion.realistic("box", size=size, rng=rng)
        d = imum.simulate_imu(m, prof, rng)
        rests = np.searchsorted(d.t, m.rests)
        for k, cfg in configs.items():
            sol = run_filter(d, rests, prof, cfg)
            true = m.sample(d.t[sol.corner_index]).p
            est = np.linalg.norm(np.diff(sol.corners, axis=0), axis=1)
            tru = np.linalg.norm(np.diff(true, axis=0), axis=1)
            errs[k].append(np.abs(est - tru))
    out = {}
    for k in configs:
        e = np.concatenate(errs[k])
        out[k] = (float(np.median(e)), float(np.percentile(e, 95)))
    return out


def accuracy_goal(n_runs: int = 100, seed: int = 11):
    """Side |error| (median, p95) of ``n_runs`` seeded realistic boxes with the default config."""
    from phonenav.eskf import FilterConfig

    return accuracy(n_runs, {"default": FilterConfig()}, seed=seed)["default"]


def run() -> dict:
    fs, ss, rss, fw, sw = {}, {}, {}, {}, {}
    print(f"{'N':>9} {'filter samples/s':>18} {'smoother samples/s':>20} {'(wall: filter':>14} "
          f"{'smoother)':>10} {'peak RSS MB':>12}")
    tmp = tempfile.mkdtemp(prefix="bench_filter_")
    for n in SIZES:
        # simulate in a child too: Linux children inherit the parent's peak RSS (ru_maxrss)
        _, _, path = measure_in_subprocess(_save, n, tmp)
        _, _, (tm, nn) = measure_in_subprocess(_timed, path)
        tf, ts = tm["filter_cpu_s"], tm["smoother_cpu_s"]
        _, peak, _ = measure_in_subprocess(_rss, path)
        os.remove(path)
        fs[str(n)] = nn / tf
        ss[str(n)] = nn / ts
        fw[str(n)] = nn / tm["filter_s"]
        sw[str(n)] = nn / tm["smoother_s"]
        rss[str(n)] = peak
        print(f"{nn:>9} {nn / tf:>18,.0f} {nn / ts:>20,.0f} {fw[str(n)]:>14,.0f} {sw[str(n)]:>10,.0f} "
              f"{peak / 1e6:>12.0f}", flush=True)
    os.rmdir(tmp)
    print("peak RSS: the whole child process (interpreter, numba, the run's data, filter + smoother); "
          "times: CPU time of the one process (single-threaded), best of 2 after a warm-up; wall "
          "clock in brackets (differs when the machine is busy)")
    t0 = time.perf_counter()
    acc = accuracy()
    print(f"side |error| over 40 seeded realistic boxes (0.1-0.6 m), per covariance step "
          f"({time.perf_counter() - t0:.0f} s):")
    print(f"{'config':>38} {'median mm':>10} {'p95 mm':>8}")
    for s, (med, p95) in acc.items():
        print(f"{s:>38} {med * 1e3:>10.3f} {p95 * 1e3:>8.3f}")
    med, p95 = accuracy_goal()
    print(f"accuracy goal, 100 realistic boxes, default config: side |error| median {med * 1e3:.3f} mm, "
          f"p95 {p95 * 1e3:.3f} mm (goal <= 1.5 mm / 5 mm)")
    return {
        "filter_side_error_median_m": med,
        "filter_side_error_p95_m": p95,
        "filter_samples_per_s": fs,
        "smoother_samples_per_s": ss,
        "filter_samples_per_s_wall": fw,
        "smoother_samples_per_s_wall": sw,
        "filter_smoother_peak_rss_bytes": rss,
        "filter_side_error_median_m_by_config": {k: v[0] for k, v in acc.items()},
        "filter_side_error_p95_m_by_config": {k: v[1] for k, v in acc.items()},
    }


if __name__ == "__main__":
    run()
