"""Helpers shared by the benchmarks: run a function in a fresh process and read its peak RSS."""

from __future__ import annotations

import multiprocessing as mp
import resource
import time


def _child(fn, args, queue):
    t0 = time.perf_counter()
    extra = fn(*args)
    elapsed = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    queue.put((elapsed, peak, extra))


def measure_in_subprocess(fn, *args):
    """Run ``fn(*args)`` in a fresh process; return ``(seconds, peak_rss_bytes, fn's return value)``.

    ``fn`` should do its own warm-up (e.g. JIT compilation) and return the seconds of the timed part
    as its first element if it wants those used instead of the whole call.
    """
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(fn, args, queue))
    proc.start()
    result = queue.get()
    proc.join()
    return result
