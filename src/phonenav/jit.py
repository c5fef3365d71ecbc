"""The numba kernels a command needs, whether numba's cache already holds them, and a line while they compile.

numba compiles a kernel on its first call and keeps the machine code in its cache (``__pycache__``
beside the source, or ``NUMBA_CACHE_DIR``), so only the first run after installing pays for it: about
20 s of CPU for the measuring chain. :func:`compiling` says so while it happens, with the seconds
counting, on a terminal, instead of a silent wait.
"""

from __future__ import annotations

import contextlib
import importlib
import sys
import threading
import time

#: What each chain calls from Python: (module, kernel).
MEASURE = (("phonenav.timealign", "_propagate"), ("phonenav.rests.detector", "_rotate_to_first"),
           ("phonenav.eskf.forward", "forward"), ("phonenav.eskf.smoother", "backward"),
           ("phonenav.eskf.smoother", "apply_errors"), ("phonenav.eskf.smoother", "corner_position_cov"))
TRACK = (("phonenav.rests.detector", "_rotate_to_first"), ("phonenav.eskf.forward", "forward"),
         ("phonenav.eskf.smoother", "backward"), ("phonenav.eskf.smoother", "apply_errors"))


def _cached(dispatcher) -> bool:
    """Whether numba's cache holds machine code of ``dispatcher`` for this machine (True when that
    cannot be told: then nothing is said)."""
    try:
        cache = dispatcher._cache
        index = cache._cache_file._load_index()
        if not index:
            return False
        magic = dispatcher.targetctx.codegen().magic_tuple()
        return any(key[1] == magic for key in index)
    except Exception:  # noqa: BLE001 - numba internals; when in doubt, stay quiet
        return True


def uncompiled(kernels) -> list[str]:
    """The ``module.kernel`` names of ``kernels`` not in numba's cache yet.

    Args:
        kernels: ``(module, name)`` pairs, e.g. :data:`MEASURE`.
    """
    out = []
    for module, name in kernels:
        if not _cached(getattr(importlib.import_module(module), name)):
            out.append(f"{module}.{name}")
    return out


@contextlib.contextmanager
def compiling(kernels, stream=None, what: str = "the filter's numba kernels", force: bool = False):
    """Around the first calls of ``kernels``: when some are not compiled yet and ``stream`` is a
    terminal, a line saying so with the seconds counting, then how long it took.

    Args:
        kernels: ``(module, name)`` pairs, e.g. :data:`MEASURE`.
        stream: where to write (default ``sys.stderr``).
        what: the words for what is compiled.
        force: say it on a stream that is no terminal too (one line before, one after).
    """
    stream = sys.stderr if stream is None else stream
    tty = getattr(stream, "isatty", lambda: False)()
    if not (tty or force) or not uncompiled(kernels):
        yield False
        return
    head = f"compiling {what} (first run after installing; kept in numba's cache for the next runs)"
    t0 = time.perf_counter()
    stop = threading.Event()

    def tick():
        while not stop.wait(1.0):
            stream.write(f"\r{head}: {time.perf_counter() - t0:.0f} s")
            stream.flush()

    stream.write(head + ("" if tty else " ...\n"))
    stream.flush()
    ticker = threading.Thread(target=tick, daemon=True) if tty else None
    if ticker:
        ticker.start()
    try:
        yield True
    finally:
        stop.set()
        if ticker:
            ticker.join()
            stream.write(f"\r{head}: done in {time.perf_counter() - t0:.0f} s\n")
        else:
            stream.write(f"compiled in {time.perf_counter() - t0:.0f} s\n")
        stream.flush()
