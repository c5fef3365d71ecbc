"""Start-up and waiting: ``phonenav --help``, the first ``measure`` after a plain ``pip install``,
a warm ``measure`` of the demo's box, and what numba compiles for ``measure``.

- help: ``phonenav --help`` in a fresh process, best of 5 (wall and CPU seconds, peak memory).
- cold: a fresh venv, ``pip install .`` (not editable), then ``phonenav measure box.zip --shape
  box`` on the demo's box with stderr on a terminal (a pty): wall and CPU seconds of that first
  run, and whether it said it was compiling. Then the same command again (warm, in that venv).
- warm: ``phonenav measure`` of the demo's 24-s box in the development environment, best of 3.
- kernels: each kernel numba compiles for ``measure`` (fresh cache), CPU seconds of its own
  compilation (nested kernels counted once, in themselves) and the total.

CPU seconds are the honest figure on a shared machine (wall time waits for the other sessions).
Usage: ``python benchmarks/bench_startup.py [--no-venv]`` or through ``benchmarks/run.py startup``.
"""

from __future__ import annotations

import json
import os
import pty
import resource
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _timed(argv, env=None, tty_stderr=False, cwd=None):
    """``(wall s, CPU s, peak RSS MB, returncode, stderr text)`` of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    if tty_stderr:
        master, slave = pty.openpty()
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=slave, env=env, cwd=cwd)
        os.close(slave)
        chunks = []
        while True:
            ready, _, _ = select.select([master], [], [], 0.5)
            if ready:
                try:
                    data = os.read(master, 4096)
                except OSError:
                    data = b""
                if not data:
                    break
                chunks.append(data)
            elif proc.poll() is not None:
                break
        proc.wait()
        os.close(master)
        err = b"".join(chunks).decode(errors="replace")
    else:
        proc = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=cwd)
        err = proc.stderr.decode(errors="replace")
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, after.ru_maxrss / 1024, proc.returncode, err


def _dev_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _demo_box(folder: Path) -> Path:
    """The demo's recording (``phonenav demo``: 40 x 30 x 20 cm, seed 1)."""
    out = folder / "demo"
    subprocess.run([sys.executable, "-m", "phonenav.cli.main", "demo", "--out", str(out)], env=_dev_env(),
                   stdout=subprocess.DEVNULL, check=True)
    return out / "box.zip"


def bench_help():
    best = None
    for _ in range(5):
        r = _timed([sys.executable, "-m", "phonenav.cli.main", "--help"], env=_dev_env())
        best = r if best is None or r[1] < best[1] else best
    wall, cpu, rss, _, _ = best
    print(f"phonenav --help: {wall:.2f} s wall, {cpu:.2f} s CPU, {rss:.0f} MB peak (best of 5)")
    return {"help_wall_s": round(wall, 3), "help_cpu_s": round(cpu, 3)}


def bench_warm(box: Path):
    cmd = [sys.executable, "-m", "phonenav.cli.main", "measure", str(box), "--shape", "box"]
    _timed(cmd, env=_dev_env())  # the cache
    runs = [_timed(cmd, env=_dev_env()) for _ in range(3)]
    wall = min(r[0] for r in runs)
    cpu = min(r[1] for r in runs)
    print(f"warm measure of the demo box: {wall:.2f} s wall, {cpu:.2f} s CPU (best of 3)")
    return {"measure_warm_wall_s": round(wall, 2), "measure_warm_cpu_s": round(cpu, 2)}


def bench_cold(box: Path, folder: Path):
    venv = folder / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    src = folder / "src-copy"
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(".venv", "__pycache__", "*.egg-info", "build", ".git",
                                                            "demo-out", "results.json"))
    t0 = time.perf_counter()
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(src)], check=True)
    install = time.perf_counter() - t0
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR")}
    cmd = [str(venv / "bin" / "phonenav"), "measure", str(box), "--shape", "box"]
    wall, cpu, _, rc, err = _timed(cmd, env=env, tty_stderr=True, cwd=folder)
    said = "compiling" in err
    wall2, cpu2, _, rc2, _ = _timed(cmd, env=env, cwd=folder)
    print(f"fresh venv, pip install . ({install:.0f} s), first measure: {wall:.1f} s wall, {cpu:.1f} s CPU, "
          f"{'said it was compiling' if said else 'SAID NOTHING'} (exit {rc}); second: {wall2:.1f} s wall, "
          f"{cpu2:.1f} s CPU")
    return {"measure_cold_wall_s": round(wall, 1), "measure_cold_cpu_s": round(cpu, 1), "measure_cold_says": said,
            "measure_after_install_warm_cpu_s": round(cpu2, 2)}


_KERNELS = r"""
import json, sys, time
from numba.core import event
stack, own = [], {}
class L(event.Listener):
    def on_start(self, ev):
        stack.append([time.process_time(), 0.0])
    def on_end(self, ev):
        t0, child = stack.pop()
        dt = time.process_time() - t0
        if stack:
            stack[-1][1] += dt
        f = ev.data["dispatcher"].py_func
        name = f.__module__ + "." + f.__qualname__ if f.__module__.startswith("phonenav") else "numba's own"
        own[name] = own.get(name, 0.0) + dt - child
event.register("numba:compile", L())
from phonenav.cli.main import main
import io, contextlib
with contextlib.redirect_stdout(io.StringIO()):
    main(["measure", sys.argv[1], "--shape", "box"])
print(json.dumps(own))
"""


def bench_kernels(box: Path, folder: Path):
    env = _dev_env()
    env["NUMBA_CACHE_DIR"] = str(folder / "numba-cache")
    out = subprocess.run([sys.executable, "-c", _KERNELS, str(box)], env=env, capture_output=True, text=True, check=True)
    own = json.loads(out.stdout.strip().splitlines()[-1])
    total = sum(own.values())
    print(f"numba compilation for measure (fresh cache): {total:.1f} s CPU")
    for name, s in sorted(own.items(), key=lambda kv: -kv[1]):
        if s >= 0.1:
            print(f"  {s:5.1f} s  {name}")
    return {"measure_compile_cpu_s": round(total, 1),
            "measure_compile_kernels_cpu_s": {k: round(v, 2) for k, v in own.items() if v >= 0.1}}


def run(venv: bool = True) -> dict:
    """Run every part; returns the metrics for ``benchmarks/results.json``."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        box = _demo_box(folder)
        out.update(bench_help())
        out.update(bench_warm(box))
        out.update(bench_kernels(box, folder))
        if venv:
            out.update(bench_cold(box, folder))
    return {"startup": out}


if __name__ == "__main__":
    print(json.dumps(run(venv="--no-venv" not in sys.argv[1:]), indent=1))
