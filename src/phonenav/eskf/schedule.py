"""The epoch schedule: at which samples the covariance is propagated and what is measured there.

The mechanisation runs at every sample; the covariance every ``cov_step`` samples and, inside
rests, every ``rest_step`` samples (where the updates happen), plus each rest's last and
middle (corner) sample and every aiding sample.
"""

from __future__ import annotations

import numpy as np

from .state import HEADING_REFERENCE, NX, EpochFlag


def rest_pairs(rests, n: int, values=None):
    """Rests as sorted (K, 2) ``[i_start, i_end)`` sample ranges clipped to ``0..n``.

    Args:
        rests: :class:`phonenav.rests.Rest` objects or ``(i_start, i_end)`` pairs.
        n: number of samples.
        values: optional per-rest values aligned with ``rests``: then ``(pairs, values)`` is
            returned with the values in the pairs' order (empty rests dropped from both).
    """
    out = []
    for m, r in enumerate(rests if rests is not None else []):
        if hasattr(r, "i_start"):
            a, b = int(r.i_start), int(r.i_end)
        else:
            a, b = int(r[0]), int(r[1])
        a, b = max(a, 0), min(b, n)
        if b - a >= 1:
            out.append((a, b, m))
    out.sort()
    pairs = np.array([(a, b) for a, b, _ in out], dtype=np.int64).reshape(-1, 2)
    if values is None:
        return pairs
    return pairs, [values[m] for _, _, m in out]


def aiding_rows(aiding, n: int):
    """Whiten aiding measurements ``(k, H, z, R)`` into scalar rows ``(k, h, z, r = 1)``.

    ``L^-1 z = L^-1 H dx + L^-1 w`` with ``R = L L'`` has unit, uncorrelated noise.

    Args:
        aiding: list of ``(sample_index, H (m,15), z (m,), R (m,m))``.
        n: number of samples.

    Returns:
        ``(k (M,), h (M,15), z (M,), r (M,))`` sorted by sample.
    """
    ks, hs, zs, rs = [], [], [], []
    for item in aiding or []:
        k, H, z, Rm = item
        H = np.atleast_2d(np.asarray(H, float))
        z = np.atleast_1d(np.asarray(z, float))
        Rm = np.atleast_2d(np.asarray(Rm, float))
        if H.shape[1] != NX or z.shape[0] != H.shape[0] or Rm.shape != (H.shape[0], H.shape[0]):
            raise ValueError("aiding: need H (m,15), z (m,), R (m,m)")
        if not 0 < int(k) < n:
            raise ValueError(f"aiding: sample index {k} outside 1..{n - 1}")
        Linv = np.linalg.inv(np.linalg.cholesky(Rm))
        Hw, zw = Linv @ H, Linv @ z
        for a in range(H.shape[0]):
            ks.append(int(k))
            hs.append(Hw[a])
            zs.append(zw[a])
            rs.append(1.0)
    order = np.argsort(ks, kind="stable")
    return (np.array(ks, np.int64)[order], np.array(hs, float).reshape(-1, NX)[order],
            np.array(zs, float)[order], np.array(rs, float)[order])


def rest_flags(zupt: bool, zaru: bool, heading_hold: bool) -> int:
    """The :class:`EpochFlag` bits of an updating rest epoch.

    Args:
        zupt: zero-velocity updates.
        zaru: zero-rate updates.
        heading_hold: heading-hold updates.
    """
    f = EpochFlag(0)
    if zupt:
        f |= EpochFlag.ZUPT
    if zaru:
        f |= EpochFlag.ZARU
    if heading_hold:
        f |= EpochFlag.HEADING_HOLD
    return int(f)


def epochs(n: int, rests: np.ndarray, cov_step: int, rest_step: int, flags: int,
           start_only: bool, extra: np.ndarray):
    """Epoch sample indices and flags, corner (middle-of-rest) indices, rest of each epoch.

    Args:
        n: number of samples.
        rests: (K, 2) rest ranges (:func:`rest_pairs`).
        cov_step: covariance epochs every this many samples outside rests.
        rest_step: update epochs every this many samples inside rests.
        flags: :class:`EpochFlag` bits of an updating rest epoch (:func:`rest_flags`).
        start_only: update only at each rest's first epoch (the seed's pseudocode).
        extra: (M,) further sample indices that must be epochs (aiding).

    Returns:
        ``(index (E,), flag (E,), corners (K,), rest_of (E,) (-1 outside rests))``.
    """
    parts = [np.arange(0, n, int(cov_step)), [n - 1], extra]
    mids = (rests[:, 0] + rests[:, 1] - 1) // 2 if len(rests) else np.zeros(0, np.int64)
    for a, b in rests:
        parts.append(np.arange(a, b, int(rest_step)))
        parts.append([b - 1])
    parts.append(mids)
    base = np.asarray(parts[0], np.int64)
    if len(rests):  # inside a rest the rest grid replaces the covariance grid
        r = np.searchsorted(rests[:, 0], base, side="right") - 1
        inside = (r >= 0) & (base < rests[np.maximum(r, 0), 1])
        parts[0] = base[~inside | (base == 0)]
    idx = np.unique(np.concatenate([np.asarray(x, np.int64) for x in parts]))
    flag = np.zeros(idx.size, np.int64)
    rest_of = np.full(idx.size, -1, np.int64)
    hold = bool(flags & EpochFlag.HEADING_HOLD)
    for r, (a, b) in enumerate(rests):
        lo, hi = np.searchsorted(idx, a), np.searchsorted(idx, b)
        rest_of[lo:hi] = r
        sel = np.arange(lo, hi)
        if start_only:
            sel = sel[:1]
        flag[sel] |= flags
        if hold and hi > lo:
            flag[lo] |= HEADING_REFERENCE
    flag[0] = 0
    return idx, flag, mids.astype(np.int64), rest_of
