"""After detection: which rests are one corner (jolts), and which of their samples a ZUPT may use.

A detector's rest is where the tests cannot tell the phone from still. For zero-velocity updates
the edges next to a move are cut back (:func:`refine_rests`, :func:`trim_rests`): there a phone
that still creeps would be pinned, shortening every side. Two rests separated by a very short
motion are one corner split by a jolt (:func:`group_jolts`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..data import ImuData
from ..quantiles import chi2_ppf
from .config import RestConfig

def group_jolts(rests, max_gap_s: float = RestConfig.jolt_max_s, impacts=(), impact_gap_s: float = 1.0) -> list[list[int]]:
    """Consecutive rests separated by less than ``max_gap_s`` of motion, as groups of indices.

    Each group is one corner of the protocol; a group of two or more means the phone was jolted
    while it lay there (it is still filtered as separate rests, with no ZUPT during the jolt). A
    gap up to ``impact_gap_s`` that holds an impact (lifted and dropped, a bounce) joins too.

    Args:
        rests: rests in time order (anything with ``t_start``/``t_end`` in s).
        max_gap_s: longest motion (s) between two rests of one corner.
        impacts: times (s) of impacts.
        impact_gap_s: longest motion (s) holding an impact between two rests of one corner.
    """
    hits = np.sort(np.asarray(impacts, float))
    groups: list[list[int]] = []
    for k, r in enumerate(rests):
        prev = rests[groups[-1][-1]] if groups else None
        gap = r.t_start - prev.t_end if prev is not None else np.inf
        struck = prev is not None and np.searchsorted(hits, prev.t_end) < np.searchsorted(hits, r.t_start, side="right")
        if gap < max_gap_s or (struck and gap < impact_gap_s):
            groups[-1].append(k)
        else:
            groups.append([k])
    return groups


def with_bounds(r, a: int, b: int, t: np.ndarray):
    """Rest ``r`` moved to samples ``[a, b)`` of ``t`` (clipped to the record, at least one sample).

    Args:
        r: a :class:`~phonenav.rests.Rest`.
        a: first sample index.
        b: end sample index (exclusive).
        t: (N,) the recording's time, s.
    """
    n = len(t)
    a = min(max(a, 0), n - 1)
    b = min(max(b, a + 1), n)
    return replace(r, i_start=a, i_end=b, t_start=float(t[a]), t_end=float(t[b - 1]))


def trim_rests(rests, t: np.ndarray, margin_s: float = RestConfig.margin_s, keep_start=()) -> list:
    """Rests shortened by ``margin_s`` at every edge that touches a move (not the recording's ends).

    A detector's window reaches a few tens of ms into the slow ends of a move; a zero-velocity
    update there pins a phone that still creeps (a minimum-jerk move covers ``~10 eps^3`` of its
    length in the last fraction ``eps`` of its time) and shortens every side. Each rest keeps at
    least its middle half.

    Args:
        rests: rests in time order.
        t: (N,) the recording's time, s.
        margin_s: cut at each inner edge, s.
        keep_start: indices of rests whose start is not cut (it follows an impact: the phone
            stopped there, it does not creep).
    """
    n = len(t)
    ns = int(round(margin_s / np.median(np.diff(t)))) if n > 1 else 0
    out = []
    for k, r in enumerate(rests):
        a, b = int(r.i_start), int(r.i_end)
        keep = max((b - a) // 4, 1)
        if k > 0 and k not in keep_start:
            a += min(ns, keep)
        if k < len(rests) - 1:
            b -= min(ns, keep)
        out.append(with_bounds(r, a, b, t))
    return out


def refine_rests(imu: ImuData, rests, window_s: float = 0.05, p_false: float = 1e-3,
                 edge_s: float = RestConfig.refine_edge_s) -> list:
    """Rests cut back to where the data agree with the still core of each rest next to each edge.

    Each edge is searched over the outer quarter of the rest, at most ``edge_s``; its reference
    (the core) is the next ``2 edge_s`` of the rest inward from that (for rests up to
    ``4 edge_s`` long: the middle half, one core for both edges). Per sample
    ``d_j = |f_j - f_core|^2 / s_f^2 + |w_j - w_core|^2 / s_w^2`` (core means, per-axis noise
    variances from the core), averaged over ``window_s``: chi2(6 m)/m for a still phone. The edge
    moves inward past the last window above the ``1 - p_false`` quantile, so a rest that a detector
    let run into the slow end or start of a move is not used for zero-velocity updates there. The
    core is always kept, an edge at the recording's start or end is not cut (no move there), and
    a long rest (a user who forgot to stop) keeps the part next to the
    move: a core far from the edge would disagree with it only through the slow bias wander.

    Args:
        imu: the recording.
        rests: rests in time order.
        window_s: averaging window of ``d_j``, s.
        p_false: false-alarm probability per window of a still phone.
        edge_s: longest stretch of a rest's edge that may be cut, s.
    """
    t, f, w = imu.t, imu.accel, imu.gyro
    n = len(t)
    m = max(int(round(window_s * imu.rate_hz)), 1)
    qmax = max(int(round(edge_s * imu.rate_hz)), 1)
    thr = chi2_ppf(1.0 - p_false, 6 * m) / m
    out = []
    for r in rests:
        a, b = int(r.i_start), int(r.i_end)
        q = min((b - a) // 4, qmax)
        c0, c1 = a + q, b - q
        if c1 - c0 < 8:
            out.append(r)
            continue
        a2 = a + _edge_cut(f, w, a, c0, c0, min(c1, c0 + 2 * qmax), m, thr, head=True) if a > 0 else a
        b2 = b - _edge_cut(f, w, c1, b, max(c0, c1 - 2 * qmax), c1, m, thr, head=False) if b < n else b
        out.append(with_bounds(r, min(a2, c0), max(b2, c1), t))
    return out


def _edge_cut(f, w, e0, e1, k0, k1, m, thr, head: bool) -> int:
    """Samples to cut from the edge ``[e0, e1)`` of a rest whose adjacent core is ``[k0, k1)``.

    The windowed statistic runs over the edge and the core (head: edge first); the cut reaches
    past the last window (head) / up to the first window (tail) above ``thr`` that starts in the
    edge.
    """
    lo, hi = (e0, k1) if head else (k0, e1)
    sf = np.maximum(f[k0:k1].var(axis=0).mean(), 1e-12)
    sw = np.maximum(w[k0:k1].var(axis=0).mean(), 1e-16)
    d = (((f[lo:hi] - f[k0:k1].mean(axis=0)) ** 2).sum(1) / sf
         + ((w[lo:hi] - w[k0:k1].mean(axis=0)) ** 2).sum(1) / sw)
    cs = np.concatenate([[0.0], np.cumsum(d)])
    bad = (cs[m:] - cs[:-m]) / m > thr  # window starting at each sample
    if head:
        idx = np.flatnonzero(bad[: e1 - e0])
        return int(idx[-1]) + m if idx.size else 0
    start = max(e0 - lo - m + 1, 0)
    idx = np.flatnonzero(bad[start:]) + start
    return (hi - lo) - int(idx[0]) if idx.size else 0
