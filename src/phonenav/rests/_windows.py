"""Moving-window sums and run (segment) bookkeeping for boolean masks: O(N) numpy, no Python loops."""

from __future__ import annotations

import numpy as np

from ..quantiles import chi2_isf


def _window_bounds(n: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Start (inclusive) and end (exclusive) of the centred ``w``-sample window at each sample."""
    k = np.arange(n)
    lo = np.clip(k - w // 2, 0, n)
    hi = np.clip(k - w // 2 + w, 0, n)
    return lo, hi


def _csum(x: np.ndarray) -> np.ndarray:
    c = np.zeros((x.shape[0] + 1,) + x.shape[1:])
    np.cumsum(x, axis=0, out=c[1:])
    return c


def _moving_sum(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``c[hi] - c[lo]`` for centred windows: slices inside, index arrays only at the two ends."""
    n = lo.shape[0]
    w = int(hi[n // 2] - lo[n // 2])
    h = int(n // 2 - lo[n // 2])
    k0, k1 = h, n - w + h + 1  # samples whose window is whole
    if k1 <= k0 or w <= 0:
        return c[hi] - c[lo]
    out = np.empty((n,) + c.shape[1:])
    out[k0:k1] = c[w:w + k1 - k0] - c[: k1 - k0]
    out[:k0] = c[hi[:k0]] - c[lo[:k0]]
    out[k1:] = c[hi[k1:]] - c[lo[k1:]]
    return out


def _samples(seconds: float, rate: float, minimum: int = 1) -> int:
    return max(minimum, int(round(seconds * rate)))



def _chi2_isf(p: float, dof: np.ndarray) -> np.ndarray:
    """``chi2.isf(p, dof)`` for integer ``dof`` (a table lookup)."""
    d = np.rint(dof).astype(np.int64)
    return chi2_isf(p, np.arange(1, d.max() + 1))[d - 1]


def _segments(mask: np.ndarray) -> np.ndarray:
    """(K, 2) ``[start, end)`` of the runs of True in ``mask``."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.column_stack([np.flatnonzero(d == 1), np.flatnonzero(d == -1)])


def _mask_from(seg: np.ndarray, n: int) -> np.ndarray:
    d = np.zeros(n + 1, int)
    np.add.at(d, seg[:, 0], 1)
    np.add.at(d, seg[:, 1], -1)
    return np.cumsum(d[:-1]) > 0


def _drop_short(mask: np.ndarray, t: np.ndarray, min_s: float) -> np.ndarray:
    seg = _segments(mask)
    if len(seg) == 0:
        return mask
    tt = np.append(t, t[-1] + (t[-1] - t[-2]))
    keep = (tt[seg[:, 1]] - tt[seg[:, 0]]) >= min_s
    return _mask_from(seg[keep], len(mask))



def _segment_reduce(ufunc, x, seg):
    """``ufunc.reduce(x[a:b])`` for each ``[a, b)`` row of ``seg`` (non-empty, ordered, disjoint)."""
    if len(seg) == 0:
        return np.zeros(0)
    xx = np.append(x, x[-1])
    return ufunc.reduceat(xx, seg.reshape(-1))[::2]
