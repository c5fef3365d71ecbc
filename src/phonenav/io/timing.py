"""Time-stamp repairs: clumped stamps re-timed from the sample count, short drop-outs bridged.

Apps that log the *arrival* time of sensor events write them in clumps: batches of a few samples
stamped ~0.1 ms apart, then a jump to the next batch. The sampling itself was uniform, so the
sample count is the better clock between clumps. A clump is delivered when its last sample has
been taken, so the clump's first (earliest) stamp is the least delayed one: it is the instant of
the clump's last sample (plus the delivery latency, common to the streams). The re-timed clock
runs through these anchors and spaces the samples between consecutive anchors evenly by count
(piecewise linear in the sample index). A least-squares line through all stamps instead would be
late by the mean in-clump delay (~(N-1)/2 periods) and, worse, blind to the sensor clock's
wander (interval jitter accumulates: the simulator's 5 % jitter at 100 Hz leaves the count
clock 6-11 ms rms off the true instants over a 25 s recording), which differs between the
accelerometer and the gyro and acts as a changing inter-stream time offset.

A short drop-out (a few samples lost) is bridged by linear interpolation at the stream's median
interval; the bridged interval is reported so that the filter can treat those samples as
unmeasured.
"""

from __future__ import annotations

import numpy as np

from ..data import Notice

CLUMP_MEDIAN_RATIO = 0.3
"""Stamps are clumped when the median interval is below this fraction of the mean interval."""
CLUMP_MAX_RESIDUAL_S = 0.05
"""Largest |stamp - uniform clock| accepted when re-timing, s, or :data:`CLUMP_RESIDUAL_JUMPS`
median jumps when that is more (more: not clumps of one clock)."""
CLUMP_RESIDUAL_JUMPS = 1.5
"""The re-timing moves a clump's first sample by up to its clump's duration (about one jump
between clumps: 10 samples at 50 Hz is 180 ms), so the residual limit grows with the jump."""
CLUMP_MIN_SAMPLES = 20


def retime_clumps(t: np.ndarray, where: str, name: str) -> tuple[np.ndarray, Notice | None]:
    """Uniform time stamps for a stream whose stamps arrive in clumps, else ``t`` unchanged.

    The clumps are the runs between "jumps" (steps over half the mean interval). A jump much longer
    than the typical one (1.5x the median jump) is a drop-out: the stream is cut there, each piece
    is re-timed on its own (:func:`_anchored_clock`), and the drop-out stays a gap for
    :func:`bridge` or the gap check. The common period ``T`` (the pieces' least-squares slopes
    weighted by length^3) extends the clock before a piece's first anchor.

    Args:
        t: (N,) non-decreasing time stamps, s.
        where: the file named in the notice.
        name: the sensor ('accelerometer', 'gyroscope').

    Returns:
        (time stamps, a ``timestamps-clumped`` notice or None).
    """
    n = t.size
    if n < CLUMP_MIN_SAMPLES:
        return t, None
    dt = np.diff(t)
    mean = (t[-1] - t[0]) / (n - 1)
    med = float(np.median(dt))
    if not (mean > 0 and med < CLUMP_MEDIAN_RATIO * mean):
        return t, None
    jump = dt > 0.5 * mean
    if jump.sum() < 2:
        return t, None
    jm = float(np.median(dt[jump]))
    cuts = np.flatnonzero(dt > 1.5 * jm)
    bounds = np.concatenate([[0], cuts + 1, [n]])
    pieces = [(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b - a >= 2]
    if sum(b - a for a, b in pieces) < CLUMP_MIN_SAMPLES:
        return t, None
    slopes, weights = [], []
    for a, b in pieces:  # least-squares slope per piece: the clumps' sawtooth averages out
        k = np.arange(b - a, dtype=float) - (b - a - 1) / 2.0
        slopes.append(float(np.dot(k, t[a:b] - t[a:b].mean()) / np.dot(k, k)))
        weights.append(float(b - a) ** 3)  # var(slope) ~ 1 / n^3
    period = float(np.average(slopes, weights=weights))
    if period <= 0:
        return t, None
    out = t.copy()
    for a, b in zip(bounds[:-1], bounds[1:]):
        out[a:b] = _anchored_clock(t[a:b], jump[a:b - 1], period)
    resid = float(np.max(np.abs(out - t)))
    if resid > max(CLUMP_MAX_RESIDUAL_S, CLUMP_RESIDUAL_JUMPS * jm) or (np.diff(out) <= 0).any():
        return t, None
    per = (n - 1) / max(int(jump.sum()), 1)
    return out, Notice("timestamps-clumped",
                       f"{where}: {name} time stamps arrive in clumps (~{per:.1f} samples per clump, median step "
                       f"{med * 1e3:.2f} ms, mean {mean * 1e3:.2f} ms): re-timed on the sample count ({1.0 / period:.4g} Hz) "
                       f"anchored at each clump's earliest stamp (largest shift {resid * 1e3:.1f} ms"
                       + (f"; {cuts.size} drop-out(s) kept as gaps)" if cuts.size else ")"))


def _anchored_clock(t: np.ndarray, jump: np.ndarray, period: float) -> np.ndarray:
    """Sample instants of one gap-free piece of clumped stamps.

    Clump ``c`` starts at sample ``s_c`` and ends at ``e_c = s_{c+1} - 1``; its earliest stamp
    ``t[s_c]`` is taken as the instant of its last sample, ``T(e_c) = t[s_c]``. Between anchors
    ``T(i)`` is linear in the sample index ``i``; before the first anchor it runs back at ``period``.

    Args:
        t: (n,) clumped stamps of the piece, s.
        jump: (n - 1,) True where ``t[i + 1] - t[i]`` is a jump between clumps.
        period: the stream's sample period, s.
    """
    n = t.size
    starts = np.concatenate([[0], np.flatnonzero(jump) + 1])
    ends = np.concatenate([starts[1:] - 1, [n - 1]])
    idx = np.arange(n, dtype=float)
    out = np.interp(idx, ends.astype(float), t[starts])
    head = idx < ends[0]
    out[head] = t[starts[0]] - (ends[0] - idx[head]) * period
    return out


def bridge(t: np.ndarray, xyz: np.ndarray, gaps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fill the gaps after samples ``gaps`` with linearly interpolated samples at the median interval.

    A gap of length L gets ``round(L / dt) - 1`` evenly spaced samples, dt = the median interval.

    Args:
        t: (N,) strictly increasing time, s.
        xyz: (N, 3) values.
        gaps: indices k of the gaps between samples k and k + 1.
    """
    if gaps.size == 0:
        return t, xyz
    dt = float(np.median(np.diff(t)))
    pieces_t, pieces_x, start = [], [], 0
    for k in np.sort(gaps):
        m = max(int(round((t[k + 1] - t[k]) / dt)) - 1, 1)
        frac = np.arange(1, m + 1) / (m + 1)
        pieces_t += [t[start:k + 1], t[k] + frac * (t[k + 1] - t[k])]
        pieces_x += [xyz[start:k + 1], xyz[k] + frac[:, None] * (xyz[k + 1] - xyz[k])]
        start = k + 1
    pieces_t.append(t[start:])
    pieces_x.append(xyz[start:])
    return np.concatenate(pieces_t), np.concatenate(pieces_x)
