"""Read speed and peak memory of the recording readers on a 2-hour 400 Hz recording (2.88 million samples).

The same simulated-looking data (a still phone: gravity on z plus white noise) is written in each
supported layout: phonenav's own CSV, a phyphox zip (comma variant, Java-style scientific notation)
and a phyphox folder (semicolon, decimal comma), a Sensor Logger folder and zip (integer ns time,
z,y,x columns), its JSON and its SQLite export, one unit-labelled generic CSV, an AndroSensor CSV (preamble,
semicolons, decimal comma, a date-text column) and ms-epoch files, one per sensor. The files are
written chunk by chunk (generating does not hold the text in memory). Each file is read once in a
fresh process (``measure_in_subprocess``); reported: wall seconds (``io_read_s``), CPU seconds
(``io_read_cpu_s``, robust to other load) and the reading process's own peak RSS
(``io_read_peak_rss_mb``: Linux VmHWM, which starts afresh at exec; ru_maxrss would include the
forking parent's memory).
Usage: ``python benchmarks/run.py io`` (``IO_BENCH_HOURS`` scales the duration, default 2;
``IO_BENCH_FORMATS=phyphox,generic`` picks formats).
"""

from __future__ import annotations

import os
import sys
import tempfile
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import measure_in_subprocess  # noqa: E402

RATE_HZ = 400.0
CHUNK = 200_000
FORMATS = ("phonenav", "phyphox", "phyphox_semicolon", "sensorlogger", "sensorlogger_zip", "sensorlogger_json",
           "sensorlogger_sqlite", "generic", "androsensor", "persensor")
EPOCH_NS = 1_707_663_721_345_109_200


def _chunks(n: int, seed: int):
    """(t s, accel (k, 3) m/s^2, gyro (k, 3) rad/s) in chunks: a still phone, white noise."""
    import numpy as np

    rng = np.random.default_rng(seed)
    for k in range(0, n, CHUNK):
        m = min(CHUNK, n - k)
        t = (k + np.arange(m)) / RATE_HZ
        yield t, np.array([0.0, 0.0, 9.81]) + 0.02 * rng.standard_normal((m, 3)), 0.002 * rng.standard_normal((m, 3))


def _rows(fmt: str, *cols) -> str:
    import numpy as np

    arr = np.column_stack(cols)
    row = fmt + "\n"
    return (row * arr.shape[0]) % tuple(arr.ravel().tolist())


def _write_text(open_fn, head: str, n: int, body) -> None:
    """Write ``head`` then ``body(t, acc, gyr)`` of each chunk through the text handle ``open_fn()``."""
    with open_fn() as fh:
        fh.write(head)
        for t, acc, gyr in _chunks(n, 0):
            fh.write(body(t, acc, gyr))


def _zip_member(zf: zipfile.ZipFile, name: str):
    import io

    return lambda: io.TextIOWrapper(zf.open(name, "w", force_zip64=True), encoding="utf-8", newline="")


def _file(path: str):
    return lambda: open(path, "w", encoding="utf-8", newline="")


def _write_phonenav(path: str, n: int) -> None:
    head = '# phonenav-recording {"source":"bench","rate_hz":400.0}\nt,ax,ay,az,gx,gy,gz\n'
    _write_text(_file(path), head, n, lambda t, a, g: _rows(",".join(["%.17g"] * 7), t, a, g))


def _write_phyphox(path: str, n: int, semicolon: bool) -> None:
    from phonenav.io.writers import _java_sci

    sep = ";" if semicolon else ","

    def body(xyz_of):
        def f(t, a, g):
            text = _java_sci(_rows(sep.join(["%.9E"] * 4), t, xyz_of(a, g)))
            return text.replace(".", ",") if semicolon else text
        return f

    members = (("Accelerometer.csv", "Acceleration", "m/s^2", lambda a, g: a),
               ("Gyroscope.csv", "Gyroscope", "rad/s", lambda a, g: g))
    zf = None if semicolon else zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED)
    if semicolon:
        os.makedirs(os.path.join(path, "meta"))
    for name, label, unit, pick in members:
        head = sep.join(f'"{h}"' for h in ["Time (s)"] + [f"{label} {ax} ({unit})" for ax in "xyz"]) + "\n"
        _write_text(_zip_member(zf, name) if zf else _file(os.path.join(path, name)), head, n, body(pick))
    meta = {"meta/device.csv": '"property","value"\n"deviceModel","Pixel 7"\n"deviceBrand","Google"\n',
            "meta/time.csv": '"event","experiment time","system time","system time text"\n'
                             '"START",0.000000000E0,1.707663721E9,"2024-02-11 15:02:01.000 UTC+00:00"\n'}
    for name, text in meta.items():
        if zf:
            zf.writestr(name, text)
        else:
            Path(path, name).write_text(text)
    if zf:
        zf.close()


def _sl_body(pick, offset_ns: int):
    import numpy as np

    def f(t, a, g):
        ns = EPOCH_NS + offset_ns + np.round(t * 1e9).astype(np.int64)
        xyz = pick(a, g)[:, ::-1]
        rest = _rows("%r,%r,%r,%r", t + offset_ns * 1e-9 + 0.011, xyz).splitlines()
        return "".join(f"{k},{r}\n" for k, r in zip(ns.tolist(), rest))
    return f


_SL_SENSORS = (("TotalAcceleration", lambda a, g: a, 0), ("Gyroscope", lambda a, g: g, 1_000_000))
_SL_META = ("version,device name,recording epoch time,recording time,recording timezone,platform,appVersion,"
            "device id,sensors,sampleRateMs,standardisation\n3,SM-S926U1,1707663721288,2024-02-11_15-02-01,UTC,"
            "android,1.28,bench,TotalAcceleration|Gyroscope,3,false\n")


def _write_sensorlogger(path: str, n: int, as_zip: bool) -> None:
    zf = zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) if as_zip else None
    if not as_zip:
        os.makedirs(path)
    for name, pick, off in _SL_SENSORS:
        target = _zip_member(zf, f"{name}.csv") if zf else _file(os.path.join(path, f"{name}.csv"))
        _write_text(target, "time,seconds_elapsed,z,y,x\n", n, _sl_body(pick, off))
    if zf:
        zf.writestr("Metadata.csv", _SL_META)
        zf.close()
    else:
        Path(path, "Metadata.csv").write_text(_SL_META)


def _write_sensorlogger_json(path: str, n: int) -> None:
    """The JSON export: an array of objects grouped by sensor, every value a string (%.9g: 1 GiB cap)."""
    import numpy as np

    with open(path, "w") as fh:
        fh.write("[")
        first = True
        for name, pick, off in _SL_SENSORS:
            row = '{"sensor": "%s", "time": "%%d", "seconds_elapsed": "%%.9g", "z": "%%.9g", "y": "%%.9g", ' \
                  '"x": "%%.9g"}' % name
            for t, a, g in _chunks(n, 0):
                ns = EPOCH_NS + off + np.round(t * 1e9).astype(np.int64)
                xyz = pick(a, g)[:, ::-1]
                vals = [(k, s, *r) for k, s, r in zip(ns.tolist(), (t + off * 1e-9 + 0.011).tolist(), xyz.tolist())]
                text = ", ".join(row % v for v in vals)
                fh.write(("" if first else ", ") + text)
                first = False
        fh.write("]")


def _write_sensorlogger_sqlite(path: str, n: int) -> None:
    """The SQLite export: one table per sensor (time INTEGER ns, the rest REAL), plus Metadata."""
    import sqlite3

    import numpy as np

    con = sqlite3.connect(path)
    for name, pick, off in _SL_SENSORS:
        con.execute(f"CREATE TABLE {name} (time INTEGER, seconds_elapsed REAL, z REAL, y REAL, x REAL)")
        for t, a, g in _chunks(n, 0):
            ns = EPOCH_NS + off + np.round(t * 1e9).astype(np.int64)
            xyz = pick(a, g)[:, ::-1]
            con.executemany(f"INSERT INTO {name} VALUES (?, ?, ?, ?, ?)",
                            [(k, s, *r) for k, s, r in zip(ns.tolist(), (t + off * 1e-9 + 0.011).tolist(), xyz.tolist())])
    con.execute("CREATE TABLE Metadata (version TEXT, platform TEXT, standardisation TEXT)")
    con.execute("INSERT INTO Metadata VALUES ('3', 'android', 'false')")
    con.commit()
    con.close()


def _write_androsensor(path: str, n: int) -> None:
    import time as _t

    head = ("AndroSensor CSV export;;;;;;;;\n"
            "ACCELEROMETER X (m/s\u00b2);ACCELEROMETER Y (m/s\u00b2);ACCELEROMETER Z (m/s\u00b2);GYROSCOPE X (rad/s);"
            "GYROSCOPE Y (rad/s);GYROSCOPE Z (rad/s);Time since start in ms ;YYYY-MO-DD HH-MI-SS_SSS\n")

    def body(t, a, g):
        ms = (t * 1000).round().astype(int).tolist()
        nums = _rows(";".join(["%.5f"] * 6), a, g).replace(".", ",").splitlines()
        stamp = [_t.strftime("%Y-%m-%d %H:%M:%S", _t.gmtime(1707663721 + m // 1000)) + f":{m % 1000:03d}" for m in ms]
        return "".join(f"{r};{m};{s}\n" for r, m, s in zip(nums, ms, stamp))

    _write_text(_file(path), head, n, body)


def _write_persensor(path: str, n: int) -> None:
    import numpy as np

    os.makedirs(path)
    for name, pick, off in (("accel.csv", lambda a, g: a, 0), ("gyro.csv", lambda a, g: g, 1)):
        def body(t, a, g, pick=pick, off=off):
            ms = 1764071494750 + off + np.round(t * 1000).astype(np.int64)
            rest = _rows("%.6f,%.6f,%.6f", pick(a, g)).splitlines()
            return "".join(f"{k},{r}\n" for k, r in zip(ms.tolist(), rest))
        _write_text(_file(os.path.join(path, name)), "timestamp,X,Y,Z\n", n, body)


def _write(folder: str, fmt: str, hours: float) -> str:
    n = int(hours * 3600 * RATE_HZ)
    path = os.path.join(folder, {"phonenav": "rec.csv", "phyphox": "phyphox.zip", "phyphox_semicolon": "phyphox_sc",
                                 "sensorlogger": "sl", "sensorlogger_zip": "sl.zip", "sensorlogger_json": "sl.json",
                                 "sensorlogger_sqlite": "sl.sqlite",
                                 "generic": "generic.csv", "androsensor": "androsensor.csv",
                                 "persensor": "msepoch"}[fmt])
    if fmt == "phonenav":
        _write_phonenav(path, n)
    elif fmt.startswith("phyphox"):
        _write_phyphox(path, n, fmt == "phyphox_semicolon")
    elif fmt == "sensorlogger_json":
        _write_sensorlogger_json(path, n)
    elif fmt == "sensorlogger_sqlite":
        _write_sensorlogger_sqlite(path, n)
    elif fmt.startswith("sensorlogger"):
        _write_sensorlogger(path, n, fmt.endswith("zip"))
    elif fmt == "androsensor":
        _write_androsensor(path, n)
    elif fmt == "persensor":
        _write_persensor(path, n)
    else:
        head = ("Time (s),Accel X (m/s^2),Accel Y (m/s^2),Accel Z (m/s^2),Gyro X (rad/s),Gyro Y (rad/s),"
                "Gyro Z (rad/s)\n")
        _write_text(_file(path), head, n, lambda t, a, g: _rows(",".join(["%.6f"] + ["%.6g"] * 6), t, a, g))
    return path


def _size_mb(path: str) -> float:
    if os.path.isdir(path):
        return sum(os.path.getsize(os.path.join(path, f)) for f in os.listdir(path)
                   if os.path.isfile(os.path.join(path, f))) / 2**20
    return os.path.getsize(path) / 2**20


def _timed_read(path: str) -> dict:
    """Child process: read ``path`` once; wall and CPU seconds, this process's peak RSS (VmHWM)."""
    import time

    from phonenav.io import RecordingError, read_recording

    c0, w0 = time.process_time(), time.perf_counter()
    try:
        n, error = len(read_recording(path)), None
    except RecordingError as exc:
        n, error = 0, str(exc)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    with open("/proc/self/status") as fh:
        rss = next(int(ln.split()[1]) for ln in fh if ln.startswith("VmHWM")) * 1024
    return {"wall": wall, "cpu": cpu, "rss": rss, "n": n, "error": error}


def run() -> dict:
    hours = float(os.environ.get("IO_BENCH_HOURS", "2"))
    chosen = [f for f in os.environ.get("IO_BENCH_FORMATS", ",".join(FORMATS)).split(",") if f]
    wall, cpu, rss = {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'format':>18} {'file MB':>8} {'samples':>9} {'wall s':>8} {'cpu s':>8} {'peak RSS MB':>12}")
        for fmt in chosen:
            path = _write(tmp, fmt, hours)
            r = measure_in_subprocess(_timed_read, path)[2]
            wall[fmt], cpu[fmt], rss[fmt] = r["wall"], r["cpu"], r["rss"] / 2**20
            print(f"{fmt:>18} {_size_mb(path):>8.0f} {r['n']:>9} {r['wall']:>8.2f} {r['cpu']:>8.2f} {rss[fmt]:>12.0f}"
                  + (f"  refused: {r['error']}" if r["error"] else ""), flush=True)
            if os.path.isdir(path):
                import shutil

                shutil.rmtree(path)
            else:
                os.remove(path)
    return {"io_read_s": wall, "io_read_cpu_s": cpu, "io_read_peak_rss_mb": rss}


if __name__ == "__main__":
    run()
