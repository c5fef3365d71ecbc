"""Fuzz: mutated exports of every format thrown at the readers (seeded, the same cases every run).

Each case must end in an ImuData or a RecordingError whose message is one line; any other exception
is a failure. The loop runs in a fresh process so that its peak memory (ru_maxrss) is its own and can
be held under 1 GB (Linux: /proc/self/status VmHWM). Run by hand: ``python tests/test_io_fuzz.py OUTDIR [N] [SEED]``.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np

FIX = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures")
N_CASES = 300
MAX_RSS_BYTES = 1 << 30


def _bases(tmp: str) -> list[tuple[str, dict[str, bytes]]]:
    """(kind, {relative name: bytes}) of one clean export per format; kind 'zip', 'folder' or 'file'."""
    from phonenav.data import ImuData
    from phonenav.io import write_recording

    def folder(name):
        out = {}
        root = os.path.join(FIX, name)
        for dirpath, _, files in os.walk(root):
            for f in files:
                full = os.path.join(dirpath, f)
                out[os.path.relpath(full, root).replace(os.sep, "/")] = open(full, "rb").read()
        return out

    def one(name):
        return {name: open(os.path.join(FIX, name), "rb").read()}

    rng = np.random.default_rng(0)
    n = 300
    t = np.arange(n) / 100.0
    imu = ImuData(t, [0, 0, 9.81] + 0.01 * rng.standard_normal((n, 3)), 0.001 * rng.standard_normal((n, 3)))
    native = os.path.join(tmp, "native.csv")
    write_recording(native, imu)
    sl = os.path.join(tmp, "sl")
    write_recording(sl, imu, "sensorlogger")
    bases = [("zip", folder("phyphox_ios")), ("folder", folder("phyphox_android_tabcomma")),
             ("zip", folder("sensorlogger_android")), ("folder", folder("sensorlogger_ios")),
             ("folder", folder("matlab")), ("folder", folder("msepoch")), ("file", one("sensorlogger.json")),
             ("file", one("androsensor.csv")), ("file", one("physicstoolbox.csv")), ("file", one("generic_units.csv")),
             ("file", {"native.csv": open(native, "rb").read()}),
             ("folder", {f: open(os.path.join(sl, f), "rb").read() for f in os.listdir(sl)})]
    return bases


_JUNK = [b"nan", b"1e308", b"-1e308", b"abc", b"", b"\x00", b"\xff\xfe", b"1,2", b";", b"\t", b'"', b"[", b"{",
         b"-0", b"9" * 40, b"inf", b"1.700000e+18", b"\n", b"\r\n", b"#", b"0x1F", b"\xe2\x82\xac"]


def _mutate(data: bytes, rng: np.random.Generator) -> bytes:
    """One random damage to a file's bytes."""
    if not data:
        return bytes(rng.integers(0, 256, 50, dtype=np.uint8))
    op = int(rng.integers(0, 10))
    k = int(rng.integers(0, len(data)))
    if op == 0:  # truncate
        return data[:k]
    if op == 1:  # flip a few bytes
        b = bytearray(data)
        for j in rng.integers(0, len(b), int(rng.integers(1, 8))):
            b[int(j)] = int(rng.integers(0, 256))
        return bytes(b)
    if op == 2:  # insert junk
        return data[:k] + _JUNK[int(rng.integers(0, len(_JUNK)))] + data[k:]
    lines = data.split(b"\n")
    j = int(rng.integers(0, len(lines)))
    if op == 3:  # delete lines
        return b"\n".join(lines[:j] + lines[j + int(rng.integers(1, 50)):])
    if op == 4:  # duplicate lines
        return b"\n".join(lines[:j] + [lines[j]] * int(rng.integers(2, 6)) + lines[j:])
    if op == 5:  # replace one cell of a line
        cells = lines[j].split(b",")
        cells[int(rng.integers(0, len(cells)))] = _JUNK[int(rng.integers(0, len(_JUNK)))]
        lines[j] = b",".join(cells)
        return b"\n".join(lines)
    if op == 6:  # shuffle lines (time goes backwards)
        body = lines[1:]
        rng.shuffle(body)
        return b"\n".join(lines[:1] + body)
    if op == 7:  # the header mangled
        lines[0] = bytes(rng.permutation(np.frombuffer(lines[0], dtype=np.uint8)))
        return b"\n".join(lines)
    if op == 8:  # re-encode as UTF-16
        return data.decode("latin-1").encode("utf-16")
    return data * int(rng.integers(2, 4))  # concatenated copies


def _materialise(kind: str, files: dict[str, bytes], path: str, rng: np.random.Generator) -> str:
    if kind == "zip":
        target = path + ".zip"
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for name, data in files.items():
                z.writestr(name, data)
        raw = buf.getvalue()
        if rng.random() < 0.2:  # damage the container itself
            raw = _mutate(raw, rng)
        with open(target, "wb") as fh:
            fh.write(raw)
        return target
    if kind == "file":
        (name, data), = files.items()
        target = path + "_" + name
        with open(target, "wb") as fh:
            fh.write(data)
        return target
    os.makedirs(path)
    for name, data in files.items():
        full = os.path.join(path, name)
        os.makedirs(os.path.dirname(full), exist_ok=True)
        with open(full, "wb") as fh:
            fh.write(data)
    return path


def run_fuzz(out: str, n: int = N_CASES, seed: int = 0) -> dict:
    """Throw ``n`` mutated exports at :func:`read_recording`; counts and the failures (other exceptions)."""
    from phonenav.data import ImuData, RecordingError
    from phonenav.io import FORMATS, read_recording

    rng = np.random.default_rng(seed)
    bases = _bases(out)
    counts = {"read": 0, "refused": 0}
    failures = []
    for case in range(n):
        kind, files = bases[case % len(bases)]
        files = dict(files)
        for _ in range(int(rng.integers(1, 3))):
            name = sorted(files)[int(rng.integers(0, len(files)))]
            files[name] = _mutate(files[name], rng)
        if rng.random() < 0.1 and len(files) > 1:
            files.pop(sorted(files)[int(rng.integers(0, len(files)))])
        path = _materialise(kind, files, os.path.join(out, f"case{case}"), rng)
        fmt = None if rng.random() < 0.7 else sorted(FORMATS)[int(rng.integers(0, len(FORMATS)))]
        try:
            imu = read_recording(path, fmt=fmt)
            assert isinstance(imu, ImuData) and np.isfinite(imu.accel).all() and (np.diff(imu.t) > 0).all()
            counts["read"] += 1
        except RecordingError as exc:
            if "\n" in str(exc) or not str(exc).strip():
                failures.append(f"case {case} ({path}, fmt={fmt}): multi-line message {str(exc)!r}")
            counts["refused"] += 1
        except Exception as exc:  # noqa: BLE001 - the point of the test
            failures.append(f"case {case} ({path}, fmt={fmt}): {type(exc).__name__}: {exc}")
        if os.path.isdir(path):
            shutil.rmtree(path)
        else:
            os.remove(path)
    # VmHWM: this process's own peak RSS (ru_maxrss would include the parent's peak before exec)
    with open("/proc/self/status") as fh:
        counts["maxrss"] = next(int(ln.split()[1]) for ln in fh if ln.startswith("VmHWM")) * 1024
    return {"counts": counts, "failures": failures}


def test_fuzz_every_reader(tmp_path):
    code = (f"import sys, json; sys.path.insert(0, {os.path.dirname(os.path.abspath(__file__))!r})\n"
            "import test_io_fuzz as f\n"
            f"print(json.dumps(f.run_fuzz({str(tmp_path)!r})))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    import json

    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not res["failures"], "\n".join(res["failures"][:20])
    c = res["counts"]
    assert c["read"] + c["refused"] == N_CASES
    assert c["read"] >= 20 and c["refused"] >= 20  # the mutations both break and spare files
    assert c["maxrss"] < MAX_RSS_BYTES, c


if __name__ == "__main__":
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    r = run_fuzz(out_dir, int(sys.argv[2]) if len(sys.argv) > 2 else N_CASES,
                 int(sys.argv[3]) if len(sys.argv) > 3 else 0)
    print(r["counts"])
    print("\n".join(r["failures"]))
