"""The end of every reader: clean and convert both streams, put them on one clock, handle gaps, build
the :class:`ImuData`."""

from __future__ import annotations

import numpy as np

from ..data import ImuData, RecordingError, align_streams
from .sensor_units import _accel_si, _gyro_si
from .streams import _Stream, _clean


def _gap_list(t: np.ndarray, max_gap: float | None) -> tuple[np.ndarray, float]:
    dt = np.diff(t)
    lim = max_gap if max_gap is not None else 5.0 * float(np.median(dt))
    return np.flatnonzero(dt > lim), lim


def _rate(t: np.ndarray) -> float:
    return float(1.0 / np.median(np.diff(t)))


def _offset(origin: tuple, o: int) -> float:
    """Seconds from ``o`` (integer ns) to ``origin``."""
    return (origin[0] - o) * 1e-9 + origin[1]


def _finish(acc: _Stream, gyr: _Stream, meta: dict, opts, temp: _Stream | None = None) -> ImuData:
    """Clean, convert, check, align the two streams and build the ImuData."""
    warnings = meta.setdefault("warnings", [])
    notes = meta.setdefault("notes", [])
    notes[:] = list(dict.fromkeys(notes))
    acc = _clean(acc, "accelerometer", warnings)
    gyr = _clean(gyr, "gyroscope", warnings)
    a, au = _accel_si(acc, warnings)
    w, gu = _gyro_si(gyr, warnings)
    o = min(acc.origin[0], gyr.origin[0])
    if 0 <= o < 60 * 10**9:
        o = 0  # a relative clock starting near 0 (phyphox experiment time): keep the file's times
    ta, tg = acc.t + _offset(acc.origin, o), gyr.t + _offset(gyr.origin, o)
    dated = "date text" in (acc.time_unit, gyr.time_unit)
    meta["time_base"] = "date text (local, no zone)" if dated else "unix epoch" if o > 10**17 else "relative"
    if o > 10**17:
        meta.setdefault("start_time_unix", o / 1e9)
    # gaps: refuse (default) or keep the longest gap-free piece common to both streams
    spans = []
    lo, hi = max(ta[0], tg[0]), min(ta[-1], tg[-1])
    if hi <= lo:
        raise RecordingError(meta.get("source"), f"accelerometer ({ta[0]:.3f}..{ta[-1]:.3f} s) and gyroscope "
                                                 f"({tg[0]:.3f}..{tg[-1]:.3f} s) do not overlap in time")
    for name, s, tt in (("accelerometer", acc, ta), ("gyroscope", gyr, tg)):
        idx, lim = _gap_list(tt, opts.max_gap)
        idx = idx[(tt[idx + 1] > lo) & (tt[idx] < hi)]  # only gaps inside the common span matter
        if idx.size and opts.gaps != "longest":
            k = idx[0]
            raise RecordingError(s.where, f"gap of {tt[k + 1] - tt[k]:.3f} s in the {name} data at t = {tt[k]:.3f} s "
                                          f"(line {s.lines[k + 1]}; {idx.size} gap(s) > {lim:.3g} s); pass "
                                          "gaps='longest' (--gaps longest) to keep the longest gap-free piece")
        spans += [(tt[k], tt[k + 1]) for k in idx]
    if spans:
        edges = sorted([(lo, lo)] + spans + [(hi, hi)])
        ends = np.maximum.accumulate([e[1] for e in edges])  # overlapping gaps of the two streams merge
        pieces = [(max(e0, lo), min(e1[0], hi)) for e0, e1 in zip(ends[:-1], edges[1:])]
        pieces = [p for p in pieces if p[1] > p[0]]
        if not pieces:
            raise RecordingError(meta.get("source"), "no gap-free piece common to accelerometer and gyroscope")
        p0, p1 = max(pieces, key=lambda p: p[1] - p[0])
        warnings.append(f"{len(spans)} gap(s) in the data: kept the longest gap-free piece {p0:.3f}..{p1:.3f} s")
        ka, kg = (ta >= p0) & (ta <= p1), (tg >= p0) & (tg <= p1)
        ta, a, tg, w = ta[ka], a[ka], tg[kg], w[kg]
    meta["rates_hz"] = {"accel": _rate(ta), "gyro": _rate(tg)}
    meta.setdefault("units", {}).update({"accel": au, "gyro": gu, "time": acc.time_unit})
    meta["units_source"] = {"accel": acc.unit_src if acc.unit else "guessed",
                            "gyro": gyr.unit_src if gyr.unit else "guessed"}
    meta.setdefault("device", None)
    meta.setdefault("platform", None)
    for name, tt, other in (("accelerometer", ta, tg), ("gyroscope", tg, ta)):
        lost = max(other[0] - tt[0], 0.0) + max(tt[-1] - other[-1], 0.0)
        if lost > 1.0:
            warnings.append(f"{lost:.2f} s of {name} data outside the common time span dropped")
    temp_pair = None
    if temp is not None:
        temp_pair = (temp.t + _offset(temp.origin, o), temp.xyz[:, 0])
    same = ta.shape == tg.shape and np.array_equal(ta, tg)
    rate = opts.rate_hz if acc.time_unit != "rate" else None
    if same and rate is None:
        meta["rate_hz"] = _rate(ta)
        tt = None if temp_pair is None else np.interp(ta, *temp_pair)
        return ImuData(ta, a, w, tt, meta)
    notes.append("accelerometer and gyroscope resampled onto one time base (linear interpolation)")
    return align_streams(ta, a, tg, w, rate_hz=rate, temperature=temp_pair, meta=meta)
