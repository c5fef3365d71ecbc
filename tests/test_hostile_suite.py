"""The hostile-input suite: seeded, generated cases (``hostile_cases.py``) thrown at the command line.

- mutated exports of every format (the reader fuzz's generator) through measure, track,
  characterize and calibrate, in a fresh process whose peak memory is its own;
- every numeric option at 0, negative, nan, inf and huge, alone and among sane values;
- every output option at a hostile path: the input, a hard link or symlink to it, inside it, the
  folder holding it, a missing or read-only folder, the same path twice, a file where a folder
  goes, a folder where a file goes, a FIFO nobody reads, /dev/null;
- the live client against Android and iOS fake phones that misbehave (slow, silent, huge, invalid,
  shrinking, time going back, dropping, stalling, reloading, clearing, never measuring, nulls);
- signals (SIGINT, SIGTERM, SIGKILL) to simulate, track and record at seeded moments.

Every case: no traceback, no changed input (sha256 before and after), no hang (a bound per case),
an error is one line; after a signal no half-written file under a final name; peak memory < 1 GB.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tracemalloc
import zipfile

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import hostile_cases as hc  # noqa: E402

MAX_RSS_BYTES = 1 << 30
N_INPUT_CASES = 100  # per batch; two batches


@pytest.fixture(scope="module")
def recs(tmp_path_factory):
    hc.warm_up()
    return hc.small_recordings(str(tmp_path_factory.mktemp("rec")))


def _check(results):
    bad = [p for r in results for p in hc.problems(r)]
    assert not bad, "\n".join(bad[:20]) + (f"\n... {len(bad)} problems" if len(bad) > 20 else "")


@pytest.mark.parametrize("batch", [0, 1])
def test_mutated_exports_of_every_format(tmp_path, batch):
    code = (f"import sys, json; sys.path.insert(0, {HERE!r})\n"
            "import hostile_cases as hc\n"
            f"print(json.dumps(hc.run_inputs({str(tmp_path)!r}, {N_INPUT_CASES}, {100 + batch})))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["cases"] == N_INPUT_CASES
    assert not res["problems"], "\n".join(res["problems"][:10])
    assert res["peak_rss"] < MAX_RSS_BYTES, res["peak_rss"]
    assert res["codes"].get("2", 0) > N_INPUT_CASES // 2  # most mutations are refused, in one line


@pytest.mark.parametrize("half", [0, 1])
def test_numeric_options_at_zero_negative_nan_inf_and_huge(recs, tmp_path, half):
    cases = hc.option_cases(recs, str(tmp_path), np.random.default_rng(0))
    assert len(cases) > 300
    mine = cases[half::2]
    results = [hc.run_case(argv, inputs, bound_s=60.0) for argv, inputs in mine]
    _check(results)
    nan_cases = [r for r in results if any(v in ("nan", "inf", "-inf") for v in r["argv"])]
    assert all(r["code"] == 2 for r in nan_cases), [r["argv"] for r in nan_cases if r["code"] != 2][:5]


def test_output_paths_that_would_lose_data(recs, tmp_path):
    cases = hc.output_cases(recs, recs["zip"], str(tmp_path))
    assert len(cases) > 150
    results = []
    for argv, inputs, kind in cases:
        r = hc.run_case(argv, inputs, bound_s=60.0)
        r["kind"] = kind
        results.append(r)
    _check(results)
    must_refuse = {"the input", "a hard link to the input", "a symlink to the input", "inside the input zip",
                   "inside the input folder", "the folder holding the input", "the same path twice",
                   "a file where a folder goes", "a folder where a file goes", "a FIFO nobody reads"}
    wrong = [(r["kind"], " ".join(r["argv"])) for r in results if r["kind"] in must_refuse and r["code"] != 2]
    assert not wrong, wrong[:5]
    os.chmod(os.path.join(tmp_path, "readonly"), 0o700)


@pytest.mark.slow
@pytest.mark.parametrize("part", [0, 1])
def test_live_client_against_misbehaving_android_and_ios_phones(tmp_path, part):
    hc.warm_up()
    cases = hc.live_cases()
    assert len(cases) >= 36
    results = []
    tracemalloc.start()
    try:
        for name, platform, kw in cases[part::2]:
            r = hc.run_live_case(name, platform, kw, str(tmp_path))
            r["case"] = f"{name} ({platform})"
            results.append(r)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    _check(results)
    assert peak < MAX_RSS_BYTES, peak
    for r in results:
        assert r["code"] in (0, 2), (r["case"], r["code"], r["stderr"][-300:])
        out = r["out"]
        assert not os.path.exists(out + ".part"), r["case"]  # the journal was finished into the zip
        if os.path.exists(out):
            with zipfile.ZipFile(out) as z:
                assert z.testzip() is None and "Accelerometer.csv" in z.namelist(), r["case"]
        if "100 MB" in r["case"]:  # the size is said, not the answer quoted
            assert len(r["stderr"]) < 400, r["stderr"]
            if "/get" in r["case"] or "/config" in r["case"]:
                assert "MB" in r["stderr"] or "no complete answer" in r["stderr"], (r["case"], r["stderr"])


# -- signals ----------------------------------------------------------------------------------

def _complete(path: str) -> str | None:
    """Why a file under a final name is not whole (None: it is)."""
    if path.endswith(".zip"):
        try:
            with zipfile.ZipFile(path) as z:
                return None if z.testzip() is None else "a bad member"
        except zipfile.BadZipFile:
            return "not a zip"
    if path.endswith(".json"):
        try:
            json.load(open(path))
            return None
        except ValueError:
            return "not JSON"
    if path.endswith(".csv"):
        rows = open(path).read().split("\n")
        return None if rows[-1] == "" and len(rows) > 2 and len(set(r.count(",") for r in rows[:-1])) == 1 else \
            "rows cut"
    return None


def _spawn(argv, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.join(os.path.dirname(HERE), "src"),
                                                      os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-m", "phonenav.cli.main", *argv], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("cmd", ["simulate", "track"])
def test_signals_leave_no_half_written_file_under_a_final_name(tmp_path, cmd):
    rng = np.random.default_rng({"simulate": 1, "track": 2}[cmd])
    src = None
    if cmd == "track":
        src = str(tmp_path / "walk.zip")
        assert subprocess.run([sys.executable, "-m", "phonenav.cli.main", "simulate", src, "--shape", "box"],
                              env=dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(HERE), "src")),
                              capture_output=True, timeout=300).returncode == 0
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        work = tmp_path / sig.name
        work.mkdir()
        if cmd == "simulate":
            finals = [str(work / "s.zip"), str(work / "s.truth.json")]
            argv = ["simulate", finals[0], "--still", "5"]
        else:
            finals = [str(work / "t.csv"), str(work / "t.json")]
            argv = ["track", src, "--mount", "hand", "--csv", finals[0], "--json", finals[1]]
        proc = _spawn(argv, str(work))
        time.sleep(float(rng.uniform(1.0, 3.0)))
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=120)
        assert "Traceback" not in err, err[-2000:]
        if sig != signal.SIGKILL and proc.returncode != 0:  # before phonenav's handlers are in: the signal's own
            assert proc.returncode in ((130, -2) if sig == signal.SIGINT else (143, -15)), (proc.returncode, err[-500:])
        for f in finals:
            if os.path.exists(f):
                assert _complete(f) is None, (sig.name, f, _complete(f))
        visible = [n for n in os.listdir(work) if not n.startswith(".")]
        assert set(visible) <= {os.path.basename(f) for f in finals}, visible  # temporaries are hidden
        if sig != signal.SIGKILL:  # Ctrl-C and SIGTERM clean up: no temporary file, no lock left
            assert not [n for n in os.listdir(work) if n.startswith(".")], os.listdir(work)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_record_keeps_what_it_received_after_a_signal(tmp_path, sig):
    from phyphox_fakeserver import FakePhone, FakePhyphoxServer

    from phonenav.io import read_recording

    out = str(tmp_path / "live.zip")
    streams = hc.still_streams(60.0)
    with FakePhyphoxServer(FakePhone(streams)) as srv:
        proc = _spawn(["record", "--phyphox", srv.address, "--out", out, "--shape", "path"], str(tmp_path))
        t0 = time.monotonic()
        while not os.path.exists(out + ".part/Accelerometer.csv") and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        time.sleep(1.0)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err
    if sig == signal.SIGTERM:
        assert proc.returncode == 143 and not os.path.exists(out + ".part")
        imu = read_recording(out)
    else:
        assert not os.path.exists(out)
        imu = read_recording(out + ".part")  # the journal is a phyphox export folder
    t = streams["accel"][0]
    assert imu.duration > 0.5 and abs(imu.t[0] - t[0]) < 0.02
