"""Generated hostile cases for ``tests/test_hostile_*.py``: what a new user (or an attacker) throws at
``phonenav``, seeded so every run tries the same cases.

A case is a command line run through :func:`phonenav.cli.main.main` in this process, with a time
bound (an interval timer raises :class:`Hang`, which ``main`` does not catch). :func:`run_case`
reports what happened: the exit code, whether an exception escaped ``main`` (a traceback for the
user), stderr, the time taken, and whether any input file changed (sha256 before and after).
Run by hand: ``python tests/hostile_cases.py inputs|options|outputs OUTDIR`` prints a JSON summary.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import resource
import signal
import sys
import time
import traceback

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

#: Seconds a single case may take before it counts as a hang.
CASE_BOUND_S = 60.0


class Hang(BaseException):
    """A case ran past its time bound."""


def _sha(path: str) -> str | None:
    if os.path.isdir(path):
        h = hashlib.sha256()
        for root, dirs, files in sorted(os.walk(path)):
            dirs.sort()
            for f in sorted(files):
                full = os.path.join(root, f)
                h.update(os.path.relpath(full, path).encode())
                if os.path.isfile(full) and not os.path.islink(full):
                    with open(full, "rb") as fh:
                        h.update(hashlib.sha256(fh.read()).digest())
        return h.hexdigest()
    if os.path.isfile(path):
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    return None


@contextlib.contextmanager
def _bound(seconds: float):
    def alarm(signum, frame):
        raise Hang(f"over {seconds:g} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run_case(argv: list[str], inputs=(), bound_s: float = CASE_BOUND_S) -> dict:
    """Run ``phonenav ARGV`` in this process; what happened.

    Args:
        argv: the command line (without ``phonenav``).
        inputs: files or folders that must not change.
        bound_s: the time bound, s.

    Returns:
        ``{"argv", "code", "escaped" (the exception's traceback text, or None), "hang", "stderr",
        "seconds", "changed" (inputs whose sha256 changed)}``.
    """
    from phonenav.cli.main import main

    before = {p: _sha(p) for p in inputs}
    out, err = io.StringIO(), io.StringIO()
    code, escaped, hang = None, None, False
    t0 = time.monotonic()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _bound(bound_s):
            try:
                code = main([str(a) for a in argv])
            except SystemExit as exc:  # argparse's own one-line usage errors
                code = exc.code if isinstance(exc.code, int) else 2
    except Hang:
        hang = True
    except Exception:  # noqa: BLE001 - an exception that escapes main is a traceback for the user
        escaped = traceback.format_exc(limit=-4)
    seconds = time.monotonic() - t0
    changed = [p for p in inputs if _sha(p) != before[p]]
    return {"argv": [str(a) for a in argv], "code": code, "escaped": escaped, "hang": hang,
            "stderr": err.getvalue()[-2000:], "seconds": seconds, "changed": changed}


def problems(result: dict, codes=(0, 1, 2, 3)) -> list[str]:
    """What is wrong with a case's result: a traceback, a hang, a changed input, an unexpected
    exit code, an error message that is not one line."""
    bad = []
    what = " ".join(result["argv"])[:300]
    if result["escaped"]:
        bad.append(f"traceback: {what}\n{result['escaped']}")
    if result["hang"]:
        bad.append(f"hang: {what}")
    if result["changed"]:
        bad.append(f"input changed: {what}: {result['changed']}")
    if not result["escaped"] and not result["hang"] and result["code"] not in codes:
        bad.append(f"exit code {result['code']}: {what}: {result['stderr'][-300:]}")
    err = result["stderr"]
    if "Traceback" in err:
        bad.append(f"traceback printed: {what}: {err[-500:]}")
    if result["code"] in (2, 3) and not result["escaped"]:
        lines = [ln for ln in err.splitlines() if ln.startswith("phonenav: ")]
        if result["argv"] and not err.startswith("usage:") and (len(lines) != 1 or len(lines[0]) > 1500):
            bad.append(f"not one error line: {what}: {err[-300:]}")
    return bad


def warm_up() -> None:
    """Import every sub-command once (seconds on a loaded machine), so that no case's time bound pays for it."""
    from phonenav.cli.main import build_parser

    build_parser()


def peak_rss_bytes() -> int:
    """This process's peak resident memory, bytes (Linux VmHWM; else ru_maxrss)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


# -- fixtures: small recordings ------------------------------------------------------------------

def small_recordings(root: str) -> dict:
    """A 3 s phone lying still (phyphox zip and folder, phonenav CSV) and a 6-pose calibration zip."""
    from phonenav.data import ImuData
    from phonenav.io import write_recording

    os.makedirs(root, exist_ok=True)
    rng = np.random.default_rng(0)
    n = 300
    t = np.arange(n) / 100.0
    imu = ImuData(t, [0.0, 0.0, 9.81] + 0.01 * rng.standard_normal((n, 3)), 0.001 * rng.standard_normal((n, 3)),
                  meta={"source": "still"})
    paths = {"zip": os.path.join(root, "still.zip"), "folder": os.path.join(root, "still_dir"),
             "csv": os.path.join(root, "still.csv")}
    write_recording(paths["zip"], imu, "phyphox")
    write_recording(paths["folder"], imu, "phyphox")
    write_recording(paths["csv"], imu, "phonenav")
    return paths


# -- generators -----------------------------------------------------------------------------------

#: Hostile numbers for numeric options.
BAD_NUMBERS = ["0", "-1", "nan", "inf", "-inf", "1e308", "1e9"]

#: Numeric options per command: (option, how many numbers it takes, extra arguments that make the
#: command fast once the options pass).
NUMERIC_OPTIONS = {
    "measure": [("--rate", 1), ("--lever-arm", 3), ("--placement-sigma", 1), ("--latitude", 1), ("--height", 1),
                ("--g", 1)],
    "track": [("--rate", 1), ("--zupt-speed", 1)],
    "characterize": [("--window", 1), ("--latitude", 1), ("--height", 1), ("--g", 1)],
    "calibrate": [("--min-rest", 1), ("--latitude", 1), ("--height", 1), ("--g", 1)],
    "simulate": [("--size", 3), ("--size", 1), ("--seed", 1), ("--lever-arm", 3), ("--still", 1), ("--poses", 1),
                 ("--walk", 1), ("--walk-rate", 1)],
    "accuracy": [("--runs", 1), ("--size", 3), ("--size-range", 2), ("--move-time", 2), ("--rest-time", 2),
                 ("--wobble", 2), ("--tilt", 1), ("--seed", 1), ("--workers", 1)],
    "record": [("--poll", 1), ("--timeout", 1), ("--give-up", 1), ("--rests", 1)],
    "demo": [("--size", 3), ("--seed", 1)],
    "seed": [("--seed", 1)],
    "phyphox-experiment": [("--rate", 1), ("--port", 1)],
}


def option_cases(rec: dict, tmp: str, rng: np.random.Generator) -> list[tuple[list[str], list[str]]]:
    """(argv, inputs) for every numeric option at 0, negative, nan, inf and huge values, alone or
    mixed with sane ones. Commands that would do long work once the options pass are pointed at an
    output they refuse (a file where a folder is needed), so only the checks run."""
    blocked = os.path.join(tmp, "a-file")
    with open(blocked, "w") as fh:
        fh.write("x")
    nowhere = os.path.join(blocked, "out")
    base = {
        "measure": ["measure", rec["zip"], "--shape", "box"],
        "track": ["track", rec["zip"], "--mount", "foot"],
        "characterize": ["characterize", rec["zip"], "--json", nowhere + ".json"],
        "calibrate": ["calibrate", rec["zip"], "--json", nowhere + ".json"],
        "simulate": ["simulate", rec["zip"]],  # an existing recording: refused once the options pass
        "accuracy": ["accuracy", "--json", nowhere + ".json"],
        "record": ["record", "--phyphox", "127.0.0.1:9", "--out", os.path.join(tmp, "missing", "r.zip")],
        "demo": ["demo", "--out", nowhere],
        "seed": ["seed", "--out", nowhere],
        "phyphox-experiment": ["phyphox-experiment", nowhere + ".phyphox"],
    }
    cases = []
    for cmd, opts in NUMERIC_OPTIONS.items():
        for opt, n in opts:
            for value in BAD_NUMBERS:
                vals = [value] * n
                cases.append((base[cmd] + [opt] + vals, [rec["zip"]]))
                if n > 1:  # one bad number among sane ones
                    mixed = [f"{x:.2f}" for x in rng.uniform(0.05, 0.5, n)]
                    mixed[int(rng.integers(0, n))] = value
                    cases.append((base[cmd] + [opt] + mixed, [rec["zip"]]))
    return cases


#: Output options per command, and the arguments that make the command read one small recording.
OUTPUTS = {
    "measure": (["measure", "{rec}", "--shape", "box"], ["--json", "--report"]),
    "track": (["track", "{rec}", "--mount", "foot"], ["--json", "--csv", "--report"]),
    "characterize": (["characterize", "{rec}"], ["--json", "--profile-out", "--report"]),
    "calibrate": (["calibrate", "{cal}"], ["--json", "--profile-out", "--corrected"]),
    "simulate": (["simulate"], ["OUT", "--truth"]),
    "record": (["record", "--phyphox", "127.0.0.1:9"], ["--out", "--json"]),
    "phyphox-experiment": (["phyphox-experiment"], ["OUT", "--html"]),
}


def output_cases(rec: dict, cal: str, tmp: str) -> list[tuple[list[str], list[str], str]]:
    """(argv, inputs, kind) for every output option of every command at a hostile path: the input
    itself, a hard link to it, a symlink to it, inside the input zip or folder, a folder holding the
    input, a missing folder, a read-only folder, the same path given twice, a file where a folder
    goes, a folder where a file goes, a FIFO nobody reads, /dev/null."""
    link = os.path.join(tmp, "hard.zip")
    if not os.path.exists(link):
        os.link(rec["zip"], link)
    sym = os.path.join(tmp, "sym.zip")
    if not os.path.lexists(sym):
        os.symlink(rec["zip"], sym)
    afile = os.path.join(tmp, "afile.txt")
    with open(afile, "w") as fh:
        fh.write("x")
    adir = os.path.join(tmp, "adir")
    os.makedirs(adir, exist_ok=True)
    ro = os.path.join(tmp, "readonly")
    os.makedirs(ro, exist_ok=True)
    os.chmod(ro, 0o500)
    fifo = os.path.join(tmp, "fifo")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    kinds = {
        "the input": rec["zip"], "a hard link to the input": link, "a symlink to the input": sym,
        "inside the input zip": os.path.join(rec["zip"], "x.json"),
        "inside the input folder": os.path.join(rec["folder"], "Accelerometer.csv"),
        "the folder holding the input": os.path.dirname(rec["zip"]),
        "a missing folder": os.path.join(tmp, "new", "deeper", "out.json"),
        "a read-only folder": os.path.join(ro, "out.json"), "a file where a folder goes": os.path.join(afile, "x"),
        "a folder where a file goes": adir, "a FIFO nobody reads": fifo, "/dev/null": os.devnull,
    }
    cases = []
    for cmd, (head, options) in OUTPUTS.items():
        for opt in options:
            for kind, path in kinds.items():
                argv = [a.format(rec=rec["zip"], cal=cal) for a in head]
                if opt == "OUT":
                    argv = argv + [path] + (["--still", "0.05"] if cmd == "simulate" else [])
                else:
                    first = {"simulate": [os.path.join(tmp, "sim-new.zip"), "--still", "0.05"],
                             "phyphox-experiment": [os.path.join(tmp, "exp.phyphox")],
                             "record": ["--out", os.path.join(tmp, "live.zip")] if opt != "--out" else []}.get(cmd, [])
                    argv = argv + first + [opt, path]
                cases.append((argv, [rec["zip"], rec["folder"], cal], kind))
            # the same path for two outputs of the command
            if len(options) > 1:
                same = os.path.join(tmp, "same.json")
                argv = [a.format(rec=rec["zip"], cal=cal) for a in head]
                pos = [same] if options[0] == "OUT" else [options[0], same]
                cases.append((argv + pos + [options[1], same], [rec["zip"], rec["folder"], cal], "the same path twice"))
    return cases


#: Commands a mutated export is thrown at (the reader options ride along).
INPUT_COMMANDS = (["measure", "--shape", "box"], ["measure", "--shape", "path"], ["track", "--mount", "foot"],
                  ["track", "--mount", "hand"], ["characterize"], ["calibrate"], ["measure", "--gaps", "longest"])


def run_inputs(out: str, n: int, seed: int) -> dict:
    """``n`` mutated exports of every format (test_io_fuzz's generator) through the sub-commands,
    in this process; the problems, and this process's peak memory."""
    import shutil

    import test_io_fuzz as fz

    from phonenav.io import FORMATS

    rng = np.random.default_rng(seed)
    bases = fz._bases(out)
    bad, codes = [], {}
    for case in range(n):
        kind, files = bases[case % len(bases)]
        files = dict(files)
        for _ in range(int(rng.integers(1, 3))):
            name = sorted(files)[int(rng.integers(0, len(files)))]
            files[name] = fz._mutate(files[name], rng)
        if rng.random() < 0.1 and len(files) > 1:
            files.pop(sorted(files)[int(rng.integers(0, len(files)))])
        path = fz._materialise(kind, files, os.path.join(out, f"case{case}"), rng)
        cmd = list(INPUT_COMMANDS[int(rng.integers(0, len(INPUT_COMMANDS)))])
        argv = cmd[:1] + [path] + cmd[1:]
        if rng.random() < 0.3:
            argv += ["--format", sorted(FORMATS)[int(rng.integers(0, len(FORMATS)))]]
        res = run_case(argv, [path])
        bad += problems(res)
        codes[str(res["code"])] = codes.get(str(res["code"]), 0) + 1
        if os.path.isdir(path):
            shutil.rmtree(path)
        else:
            os.remove(path)
        leftovers = [f for f in os.listdir(out) if f.startswith("case")]
        if leftovers:
            bad.append(f"files left beside the input: {argv}: {leftovers}")
            for f in leftovers:
                full = os.path.join(out, f)
                shutil.rmtree(full) if os.path.isdir(full) else os.remove(full)
    return {"cases": n, "codes": codes, "problems": bad, "peak_rss": peak_rss_bytes()}


def still_streams(T: float = 1.5, rate: float = 100.0, seed: int = 0, nan_rows=()) -> dict:
    """A phone lying still as the fake phone holds it: two clocks from t = 0."""
    rng = np.random.default_rng(seed)
    n = int(T * rate)
    ta = np.arange(n) / rate + 0.001 + rng.uniform(0, 1e-4, n)
    a = [0.0, 0.0, 9.81] + 0.02 * rng.standard_normal((n, 3))
    a[list(nan_rows)] = np.nan
    return {"accel": (ta, a), "gyro": (np.arange(n) / rate + 0.004, 0.002 * rng.standard_normal((n, 3)))}


_DEEP = "[" * 100000 + "]" * 100000

#: name -> (FakePhone keyword arguments, platforms): the ways a phone misbehaves.
LIVE_FAULTS = {
    "a byte at a time on /get": ({"trickle": {"/get": 200}}, ("android",)),
    "a byte at a time on /config": ({"trickle": {"/config": 200}}, ("android",)),
    "a byte at a time on /meta": ({"trickle": {"/meta": 200}}, ("ios",)),
    "silence on /get": ({"trickle": {"/get": 0.01}}, ("android",)),
    "100 MB on /get, announced": ({"huge": {"/get": 100_000_000}}, ("android",)),
    "100 MB on /get, unannounced": ({"huge": {"/get": 100_000_000}, "unannounced": {"/get"}}, ("ios",)),
    "100 MB on /config": ({"huge": {"/config": 100_000_000}}, ("android",)),
    "100 MB on /meta": ({"huge": {"/meta": 100_000_000}, "unannounced": {"/meta"}}, ("android",)),
    "HTML on /get": ({"invalid": {"/get": "<html>busy</html>"}}, ("android",)),
    "/get a list": ({"invalid": {"/get": "[1, 2, 3]"}}, ("ios",)),
    "/get with the wrong types": ({"invalid": {"/get": '{"buffer": {"acc_time": {"buffer": "x"}, "accX": 3}, '
                                                       '"status": [1]}'}}, ("android",)),
    "/get with numbers out of range": ({"invalid": {"/get": '{"buffer": {' + ",".join(
        f'"{b}": {{"updateMode": "full", "buffer": [1e999, "a", null, {"9" * 400}, true]}}'
        for b in ("acc_time", "accX", "accY", "accZ", "gyr_time", "gyrX", "gyrY", "gyrZ")) +
        '}, "status": {"session": {"a": 1}, "measuring": "yes"}}'}}, ("android",)),
    "/get nested 100000 deep": ({"invalid": {"/get": _DEEP}}, ("android",)),
    "/config a list": ({"invalid": {"/config": "[]"}}, ("android",)),
    "/config nested 100000 deep": ({"invalid": {"/config": _DEEP}}, ("ios",)),
    "/config with the wrong types": ({"invalid": {"/config": '{"title": [1], "buffers": 5, "inputs": "x"}'}},
                                     ("android",)),
    "/config inputs of the wrong types": ({"invalid": {"/config": '{"buffers": [{"name": 1}, 2], "inputs": '
                                                                  '[{"source": "accelerometer", "outputs": [{"x": 1}, 3]},'
                                                                  ' 7]}'}}, ("android",)),
    "/meta a list": ({"meta": [1, 2, 3]}, ("android", "ios")),
    "/meta nested": ({"invalid": {"/meta": _DEEP}}, ("android",)),
    "/meta huge strings": ({"meta": {"deviceModel": "x" * 100000, "deviceBrand": "\n\"A\",\"B\"\n" * 10,
                                     "nested": {"a": [1]}}}, ("ios",)),
    "/time garbage": ({"invalid": {"/time": '{"event": "START"}'}}, ("android",)),
    "/control garbage": ({"invalid": {"/control": "null"}}, ("android",)),
    "full answers that lag": ({"shrink": 2}, ("android", "ios")),
    "time going back 5 s": ({"clock_back": (0.7, 5.0)}, ("android", "ios")),
    "time going back 20 ms": ({"clock_back": (0.7, 0.02)}, ("android",)),
    "dropped connections": ({"drop": set(range(3, 200, 3))}, ("android",)),
    "stalls past the timeout": ({"stall": {4, 8}, "stall_s": 0.5}, ("ios",)),
    "a reload": ({"restart_at": 8}, ("android", "ios")),
    "a clear": ({"clear_at": 8}, ("android", "ios")),
    "never measuring": ({"start_delay_s": 1e9}, ("android",)),
    "null values": ({"nan_rows": (3, 4, 50, 100)}, ("android", "ios")),
}


def live_cases() -> list[tuple[str, str, dict]]:
    """(fault, platform, FakePhone kwargs) of every live case."""
    out = []
    for name, (kw, platforms) in LIVE_FAULTS.items():
        for platform in platforms:
            out.append((name, platform, dict(kw)))
    return out


def run_live_case(name: str, platform: str, kw: dict, tmp: str) -> dict:
    """One ``phonenav record`` session against a misbehaving fake phone, in this process."""
    from phyphox_fakeserver import FakePhone, FakePhyphoxServer

    kw = dict(kw)
    streams = still_streams(nan_rows=kw.pop("nan_rows", ()))
    for k in ("restart_at", "clear_at"):
        if k in kw:
            kw["after_restart"] = still_streams(1.0, seed=5)
    phone = FakePhone(streams, platform=platform, step_s=0.1, **kw)
    out = os.path.join(tmp, f"{name.replace(' ', '_').replace('/', '')}-{platform}.zip")
    with FakePhyphoxServer(phone) as srv:
        res = run_case(["record", "--phyphox", srv.address, "--out", out, "--poll", "0.02", "--timeout", "0.3",
                        "--give-up", "0.4", "--shape", "path", "--no-measure"], bound_s=CASE_BOUND_S)
    res["out"] = out
    return res


def main(argv=None) -> int:  # pragma: no cover - by hand
    import tempfile

    what = (argv or sys.argv[1:])[0]
    tmp = (argv or sys.argv[1:])[1] if len(argv or sys.argv[1:]) > 1 else tempfile.mkdtemp()
    rec = small_recordings(os.path.join(tmp, "rec"))
    rng = np.random.default_rng(0)
    cases = option_cases(rec, tmp, rng) if what == "options" else \
        [(a, i) for a, i, _ in output_cases(rec, rec["zip"], tmp)]
    bad = []
    for a, i in cases:
        bad += problems(run_case(a, i))
    print(json.dumps({"cases": len(cases), "problems": bad}, indent=1))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
