"""Impacts (the phone set down with a clack) and accelerometer saturation.

A 10 mm drop onto a corner ends with ``v = sqrt(2 g h)`` ~ 0.44 m/s stopped in a few ms: ~10-15 g
for ~3-5 ms, sampled by one or two samples at 100-400 Hz, and clipped by a +-8 g range. The
recorded ``sum f dt`` over it is then not the velocity change (a sample may read the clipped peak
for its whole interval, or miss the impact), so the velocity across an impact is unknown and no
test or filter may integrate through it; the position during the ~5 ms is known to ~0.1 mm.

- Clipping: an axis whose largest ``|f|`` (at least ``clip_min_g`` g0) is reached by two or more
  samples (to a relative ``1e-6``): those samples sit at the range.
- Impacts: samples with ``|f| > (1 + impact_g) g0`` (a hand's moves and tremor stay well below),
  clipped samples, and free fall before a drop (``|f| < free_fall_g g0`` for ``free_fall_s``: a
  sampled 5 ms impact may read little or nothing, the ~45 ms fall before it cannot hide); bursts
  closer than ``impact_gap_s`` joined. Each is reported at its largest ``|f|`` if that is an
  impact sample, else just after the burst (where the fall ended), with the sample where the
  phone has settled again (:func:`settled`) and the direction of its impulse
  (:func:`impulse_direction`): a filter lets the velocity jump along it, and only along it.

The thresholds are :class:`~.config.RestConfig`'s.
"""

from __future__ import annotations

import numpy as np

from ..data import ImuData
from .config import RestConfig
from ..units import G0
from ._windows import _segments

def clipped_samples(imu: ImuData, config: RestConfig | None = None) -> np.ndarray:
    """(N,) bool: samples where some accelerometer axis sits at its range.

    Args:
        imu: the recording.
        config: ``clip_min_g`` (defaults if None).
    """
    cfg = config or RestConfig()
    a = np.abs(imu.accel)
    top = a.max(axis=0)
    out = np.zeros(len(imu), bool)
    for k in range(3):
        if top[k] < cfg.clip_min_g * G0:
            continue
        at = a[:, k] >= top[k] * (1.0 - 1e-6)
        if at.sum() >= 2:
            out |= at
    return out


def find_impacts(imu: ImuData, clipped: np.ndarray | None = None, config: RestConfig | None = None) -> list:
    """The impacts of ``imu`` as ``(i_peak, peak_g, clipped, i_settled, direction)`` tuples, in
    time order (:func:`settled`, :func:`impulse_direction`).

    Args:
        imu: the recording.
        clipped: (N,) bool from :func:`clipped_samples` (computed if None).
        config: the impact thresholds (defaults if None).
    """
    cfg = config or RestConfig()
    if clipped is None:
        clipped = clipped_samples(imu, cfg)
    norm = np.linalg.norm(imu.accel, axis=1)
    strike = (norm > (1.0 + cfg.impact_g) * G0) | clipped
    low = norm < cfg.free_fall_g * G0
    falls = _segments(low)
    fall_n = max(2, int(round(cfg.free_fall_s * imu.rate_hz)))
    falling = np.zeros(len(norm), bool)
    for a, b in falls:
        if b - a >= fall_n:
            falling[a:b] = True
    hot = strike | falling
    if not hot.any():
        return []
    gap = max(1, int(round(cfg.impact_gap_s * imu.rate_hz)))
    seg = _segments(hot)
    groups = [[seg[0, 0], seg[0, 1]]]
    for a, b in seg[1:]:
        if a - groups[-1][1] <= gap:
            groups[-1][1] = b
        else:
            groups.append([a, b])
    out = []
    n = len(norm)
    for a, b in groups:
        k = a + int(np.argmax(norm[a:b]))
        if not strike[k]:
            k = min(b, n - 1)  # the fall ended there
        fell = np.flatnonzero(falling[a:b])
        first = a + int(fell[-1]) + 1 if fell.size else a  # the first sample after the fall
        end = settled(norm, max(k, first), cfg)
        out.append((int(k), float(norm[a:min(b + 1, n)].max() / G0), bool(clipped[a:b].any()), int(end),
                    impulse_direction(imu, min(first, k), end, cfg)))
    return out


def settled(norm: np.ndarray, k: int, config: RestConfig | None = None) -> int:
    """The first sample at or after ``k`` that starts ``settle_samples`` samples with
    ``| |f| - g0 | < settle_g g0`` (the phone at rest again; the recording's length if none).

    Args:
        norm: (N,) ``|f|``, m/s^2.
        k: a sample of the impact.
        config: ``settle_samples``, ``settle_g`` (defaults if None).
    """
    cfg = config or RestConfig()
    m = int(cfg.settle_samples)
    ok = np.abs(norm[k:] - G0) < cfg.settle_g * G0
    if ok.size < m:
        return len(norm)
    run = np.convolve(ok.astype(int), np.ones(m, int), mode="valid") == m
    hit = np.flatnonzero(run)
    return int(k + hit[0]) if hit.size else len(norm)


def impulse_direction(imu: ImuData, a: int, b: int, config: RestConfig | None = None) -> tuple:
    """Unit vector (body frame) of the impulse over samples ``[a, b)``:
    ``J = sum_k (f_k - f_after) dt_k`` with ``f_after`` the mean specific force over
    ``settle_ref_s`` after ``b`` (the rest it ended in). What a clipped or barely sampled
    impact loses of its velocity change lies along the impulse; when the samples show none of it
    (it fell between them) the direction is ``f_after``'s: the surface stopped a fall.

    Args:
        imu: the recording.
        a: first sample of the impact (after any free fall).
        b: first settled sample (:func:`settled`).
        config: ``settle_ref_s`` (defaults if None).
    """
    n = len(imu)
    m = max(2, int(round((config or RestConfig()).settle_ref_s * imu.rate_hz)))
    after = imu.accel[min(b, n - 1):min(b + m, n)].mean(axis=0)
    dt = np.diff(imu.t, append=imu.t[-1] + (imu.t[-1] - imu.t[-2]) if n > 1 else 0.01)
    J = ((imu.accel[a:b] - after) * dt[a:b, None]).sum(axis=0)
    up = after / max(float(np.linalg.norm(after)), 1e-12)
    # the impulse must beat the noise of its own sum (~ 0.02 m/s for tens of samples of a phone)
    if not np.linalg.norm(J) > 0.02:
        return tuple(float(x) for x in up)
    d = J / np.linalg.norm(J)
    return tuple(float(x) for x in d)
