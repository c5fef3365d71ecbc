"""Read speed of the recording readers on a 2-hour 400 Hz recording (2.88 million samples).

The same simulated-looking data (a still phone: gravity on z plus white noise) is written as
phonenav's own CSV, a phyphox zip (two CSVs, Java-style scientific notation), a Sensor Logger
folder (integer ns time, z,y,x columns) and one unit-labelled generic CSV. Each file is read once
in a fresh process (``measure_in_subprocess``); reported: wall seconds (``io_read_s``), CPU seconds
(``io_read_cpu_s``, robust to other load) and the process's peak RSS (``io_read_peak_rss_mb``).
Usage: ``python benchmarks/run.py io`` (``IO_BENCH_HOURS`` scales the duration, default 2).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import measure_in_subprocess  # noqa: E402

RATE_HZ = 400.0
FORMATS = ("phonenav", "phyphox", "sensorlogger", "generic")


def _api():
    from phonenav.io import read_recording, write_recording

    return read_recording, write_recording


def _write_all(folder: str, hours: float) -> dict:
    import numpy as np

    from phonenav.data import ImuData

    _, write_recording = _api()
    n = int(hours * 3600 * RATE_HZ)
    rng = np.random.default_rng(0)
    t = np.arange(n) / RATE_HZ
    acc = np.array([0.0, 0.0, 9.81]) + 0.02 * rng.standard_normal((n, 3))
    gyr = 0.002 * rng.standard_normal((n, 3))
    imu = ImuData(t, acc, gyr, None, {"source": "bench"})
    paths = {"phonenav": os.path.join(folder, "rec.csv"), "phyphox": os.path.join(folder, "phyphox.zip"),
             "sensorlogger": os.path.join(folder, "sl"), "generic": os.path.join(folder, "generic.csv")}
    write_recording(paths["phonenav"], imu)
    write_recording(paths["phyphox"], imu, "phyphox")
    write_recording(paths["sensorlogger"], imu, "sensorlogger")
    head = "Time (s),Accel X (m/s^2),Accel Y (m/s^2),Accel Z (m/s^2),Gyro X (rad/s),Gyro Y (rad/s),Gyro Z (rad/s)\n"
    arr = np.column_stack([t, acc, gyr])
    row = ",".join(["%.6f"] + ["%.6g"] * 6) + "\n"
    with open(paths["generic"], "w") as fh:
        fh.write(head)
        for k in range(0, n, 200_000):
            chunk = arr[k:k + 200_000]
            fh.write((row * len(chunk)) % tuple(chunk.ravel().tolist()))
    return paths


def _timed_read(path: str) -> dict:
    """Child process: read ``path`` once; wall and CPU seconds, peak RSS."""
    import resource
    import time

    read_recording, _ = _api()
    c0, w0 = time.process_time(), time.perf_counter()
    imu = read_recording(path)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"wall": wall, "cpu": cpu, "rss": rss, "n": len(imu)}


def run() -> dict:
    hours = float(os.environ.get("IO_BENCH_HOURS", "2"))
    wall, cpu, rss = {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        paths = _write_all(tmp, hours)
        print(f"{'format':>14} {'samples':>9} {'wall s':>8} {'cpu s':>8} {'peak RSS MB':>12}")
        for fmt in FORMATS:
            r = measure_in_subprocess(_timed_read, paths[fmt])[2]
            wall[fmt], cpu[fmt], rss[fmt] = r["wall"], r["cpu"], r["rss"] / 2**20
            print(f"{fmt:>14} {r['n']:>9} {r['wall']:>8.2f} {r['cpu']:>8.2f} {rss[fmt]:>12.0f}", flush=True)
    return {"io_read_s": wall, "io_read_cpu_s": cpu, "io_read_peak_rss_mb": rss}


if __name__ == "__main__":
    run()
