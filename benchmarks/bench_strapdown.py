"""Strapdown mechanisation throughput and memory, N = 1e4, 1e5, 1e6 samples at 100 Hz, one core.

Each (N, method) runs in a fresh process (``measure_in_subprocess``): JIT warm-up on a short
record, then the process's RSS high-water mark is read as the *baseline* (interpreter, numpy,
scipy, numba and the compiled kernels), then the input is built and ``mechanise`` timed (best
of a few runs). Reported: samples/s by wall clock (``*_samples_per_s``) and by the process's
CPU time (``*_cpu_samples_per_s``, robust to other load on the machine), the process's peak
RSS (bytes, absolute), and
``(peak - baseline) / N`` bytes per sample (input ImuData 56 B + output 80 B for ``high``,
+72 B DCM for ``euler``, plus whatever else the call holds at its peak).
Targets: high order >= 3e6 samples/s at N = 1e6, < 300 bytes per sample.
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import measure_in_subprocess  # noqa: E402

SIZES = (10_000, 100_000, 1_000_000)
RATE_HZ = 100.0
TARGET_SPS = 3e6
TARGET_BYTES = 300


def _timed(n: int, method: str) -> tuple[float, int]:
    """Child process: warm up, read the baseline RSS, build N samples, time ``mechanise``."""
    import resource
    import time

    import numpy as np

    from phonenav.data import ImuData
    from phonenav.strapdown import mechanise

    rng = np.random.default_rng(12345)

    def make(m):
        t = np.arange(m, dtype=float)
        t /= RATE_HZ
        accel = rng.standard_normal((m, 3))
        accel *= 0.2
        accel[:, 2] += 9.81
        gyro = rng.standard_normal((m, 3))
        gyro *= 0.05
        return ImuData(t, accel, gyro)

    small = make(64)
    mechanise(small, method=method)
    mechanise(small, method=method, latitude=1.0)
    baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    imu = make(n)
    repeats = max(5, int(2e6 // n))
    best = best_cpu = np.inf
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        sol = mechanise(imu, method=method)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
        del sol
    return best, best_cpu, baseline


def run() -> dict:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    # Pickle the child function from a normally imported copy of this module: run.py loads bench
    # files without registering them in sys.modules, which spawn's pickling needs.
    timed = importlib.import_module(Path(__file__).stem)._timed
    out: dict = {}
    rows = []
    for method, prefix in (("high", "strapdown"), ("euler", "strapdown_euler")):
        sps, cps, peak, per = {}, {}, {}, {}
        for n in SIZES:
            _, peak_rss, (seconds, cpu, baseline) = measure_in_subprocess(timed, n, method)
            sps[str(n)] = n / seconds
            cps[str(n)] = n / cpu
            peak[str(n)] = int(peak_rss)
            per[str(n)] = (peak_rss - baseline) / n
            rows.append((method, n, n / seconds, n / cpu, peak_rss, baseline, (peak_rss - baseline) / n))
        out[f"{prefix}_samples_per_s"] = sps
        out[f"{prefix}_cpu_samples_per_s"] = cps
        out[f"{prefix}_peak_rss_bytes"] = peak
        out[f"{prefix}_bytes_per_sample"] = per
    print(f"{'method':>6} {'N':>9} {'samples/s':>12} {'(CPU time)':>12} {'peak RSS MB':>12} {'baseline MB':>12} {'B/sample':>9}")
    for method, n, s, c, p, b, bps in rows:
        print(f"{method:>6} {n:>9d} {s:>12.3e} {c:>12.3e} {p / 2**20:>12.1f} {b / 2**20:>12.1f} {bps:>9.1f}")
    hi = out["strapdown_samples_per_s"]["1000000"]
    hc = out["strapdown_cpu_samples_per_s"]["1000000"]
    bps = out["strapdown_bytes_per_sample"]["1000000"]
    print(f"high order at N=1e6: {hi:.3e} samples/s wall, {hc:.3e} by CPU time (target >= {TARGET_SPS:.0e}: "
          f"{'ok' if hi >= TARGET_SPS else 'MISSED'}), {bps:.0f} B/sample above baseline "
          f"(target < {TARGET_BYTES}: {'ok' if bps < TARGET_BYTES else 'MISSED'})")
    return out


if __name__ == "__main__":
    run()
