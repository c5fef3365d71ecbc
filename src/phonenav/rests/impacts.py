"""Impacts (the phone set down with a clack) and accelerometer saturation.

A 10 mm drop onto a corner ends with ``v = sqrt(2 g h)`` ~ 0.44 m/s stopped in a few ms: ~10-15 g
for ~3-5 ms, sampled by one or two samples at 100-400 Hz, and clipped by a +-8 g range. The
recorded ``sum f dt`` over it is then not the velocity change (a sample may read the clipped peak
for its whole interval, or miss the impact), so the velocity across an impact is unknown and no
test or filter may integrate through it; the position during the ~5 ms is known to ~0.1 mm.

- Clipping: an axis whose largest ``|f|`` (at least ``CLIP_MIN_G`` g0) is reached by two or more
  samples (to a relative ``1e-6``): those samples sit at the range.
- Impacts: samples with ``| |f| - g | > IMPACT_G g0`` (``g`` the median ``|f|``), bursts closer
  than ``IMPACT_GAP_S`` joined; each is reported at its peak.
"""

from __future__ import annotations

import numpy as np

from ..data import ImuData
from ..units import G0
from ._windows import _segments

#: A specific force this far (in g0) from gravity is an impact, not a hand's move.
IMPACT_G = 3.0

#: Impact samples closer than this (s) are one impact.
IMPACT_GAP_S = 0.05

#: An axis is only called clipped when its largest |f| is at least this (g0): phones' ranges are 2-16 g.
CLIP_MIN_G = 1.5

#: Two rests of one corner may be this far apart (s) when an impact lies between them (lifted and
#: dropped, or bounced).
IMPACT_MERGE_S = 1.0


def clipped_samples(imu: ImuData) -> np.ndarray:
    """(N,) bool: samples where some accelerometer axis sits at its range.

    Args:
        imu: the recording.
    """
    a = np.abs(imu.accel)
    top = a.max(axis=0)
    out = np.zeros(len(imu), bool)
    for k in range(3):
        if top[k] < CLIP_MIN_G * G0:
            continue
        at = a[:, k] >= top[k] * (1.0 - 1e-6)
        if at.sum() >= 2:
            out |= at
    return out


def find_impacts(imu: ImuData, clipped: np.ndarray | None = None) -> list:
    """The impacts of ``imu`` as ``(i_peak, peak_g, clipped)`` tuples, in time order.

    Args:
        imu: the recording.
        clipped: (N,) bool from :func:`clipped_samples` (computed if None).
    """
    if clipped is None:
        clipped = clipped_samples(imu)
    norm = np.linalg.norm(imu.accel, axis=1)
    g = float(np.median(norm))
    hot = (np.abs(norm - g) > IMPACT_G * G0) | clipped
    if not hot.any():
        return []
    gap = max(1, int(round(IMPACT_GAP_S * imu.rate_hz)))
    seg = _segments(hot)
    groups = [[seg[0, 0], seg[0, 1]]]
    for a, b in seg[1:]:
        if a - groups[-1][1] <= gap:
            groups[-1][1] = b
        else:
            groups.append([a, b])
    out = []
    for a, b in groups:
        k = a + int(np.argmax(norm[a:b]))
        out.append((int(k), float(norm[k] / G0), bool(clipped[a:b].any())))
    return out
