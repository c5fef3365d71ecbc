"""The end of every reader: clean and convert both streams, put them on one clock, handle gaps, build
the :class:`ImuData`."""

from __future__ import annotations

import numpy as np

from ..data import ImuData, Notice, RecordingError, align_streams, fmt_time, unique_notices
from .consistency import SCALES, axis_fit, time_unit_factor
from .sensor_units import _accel_si, _gyro_si, tilt_rate_ratio
from .streams import _Stream, _clean
from .timing import bridge

MAX_ACCEL_SI = 5000.0
"""Largest |specific force| accepted, m/s^2 (~500 g; phone accelerometers clip at 8-32 g)."""
MAX_BRIDGED_GAPS = 50
"""Most drop-outs bridged per stream (more, and above MAX_BRIDGED_FRACTION of the samples: refused)."""
MAX_BRIDGED_FRACTION = 0.01
MAX_GYRO_SI = 200.0
"""Largest |angular rate| accepted, rad/s (~11 500 deg/s; gyroscopes clip at 35-70 rad/s)."""


def _gap_list(t: np.ndarray, max_gap: float | None) -> tuple[np.ndarray, float]:
    dt = np.diff(t)
    lim = max_gap if max_gap is not None else 5.0 * float(np.median(dt))
    return np.flatnonzero(dt > lim * (1.0 + 1e-9)), lim  # a step of exactly the limit is not a gap


def _missing_samples_notice(t: np.ndarray, name: str, where: str) -> Notice | None:
    """Steps of 1.5 to 5 sample intervals (too short to be gaps): samples the device skipped.

    They are kept as longer steps, which the mechanisation integrates over their true length; the
    notice says how many samples went missing, ``round(dt / median) - 1`` per step.
    """
    if t.size < 3:
        return None
    dt = np.diff(t)
    med = float(np.median(dt))
    steps = dt[(dt > 1.5 * med) & (dt <= 5.0 * med)]
    if not steps.size:
        return None
    lost = np.maximum(np.rint(steps / med) - 1.0, 1.0)
    return Notice("samples-missing", f"{where}: {steps.size} step(s) of the {name} data skip 1-{int(lost.max())} "
                                     f"sample(s) ({int(lost.sum())} samples, {100 * lost.sum() / t.size:.2g} % of "
                                     f"{t.size}; longest {steps.max() * 1e3:.1f} ms at a {med * 1e3:.2f} ms interval): "
                                     "integrated over their true length", "info")


def _rate(t: np.ndarray) -> float:
    return float(1.0 / np.median(np.diff(t)))


def _offset(origin: tuple, o: int) -> float:
    """Seconds from ``o`` (integer ns) to ``origin``."""
    return (origin[0] - o) * 1e-9 + origin[1]


def _finish(acc: _Stream, gyr: _Stream, meta: dict, opts, found: list, temp: _Stream | None = None) -> ImuData:
    """Clean, convert, check, align the two streams and build the ImuData; ``found``: the reader's
    notices so far (the ImuData's ``notices`` are these and the ones found here, each once)."""
    warnings = list(found)
    notes = meta.setdefault("notes", [])
    notes[:] = list(dict.fromkeys(notes))
    acc = _clean(acc, "accelerometer", warnings)
    gyr = _clean(gyr, "gyroscope", warnings)
    acc, gyr = _check_time_units(acc, gyr, warnings)
    with np.errstate(over="ignore", invalid="ignore"):  # a corrupt 1e308 cell is refused just below
        a, au = _accel_si(acc, warnings)
        w, gu = _gyro_si(gyr, warnings)
    if gyr.unit is None:
        w, gu = _check_gyro_guess(acc, a, gyr, w, gu, warnings)
    o = min(acc.origin[0], gyr.origin[0])
    if 0 <= o < 60 * 10**9:
        o = 0  # a relative clock starting near 0 (phyphox experiment time): keep the file's times
    ta, tg = acc.t + _offset(acc.origin, o), gyr.t + _offset(gyr.origin, o)
    dated = "date text" in (acc.time_unit, gyr.time_unit)
    meta["time_base"] = "date text (local, no zone)" if dated else "unix epoch" if o > 10**17 else "relative"
    if o > 10**17:
        meta.setdefault("start_time_unix", o / 1e9)
    a, w = _check_range(acc, a, "accelerometer", MAX_ACCEL_SI, "m/s^2"), _check_range(gyr, w, "gyroscope", MAX_GYRO_SI, "rad/s")
    lo, hi = max(ta[0], tg[0]), min(ta[-1], tg[-1])
    if hi <= lo:
        raise RecordingError(meta.get("source"), f"accelerometer ({fmt_time(ta[0], 3)}..{fmt_time(ta[-1], 3)} s) "
                                                 f"and gyroscope ({fmt_time(tg[0], 3)}..{fmt_time(tg[-1], 3)} s) do not "
                                                 "overlap in time")
    ta, a, tg, w, short = _longest_piece(acc, gyr, ta, a, tg, w, lo, hi, opts, meta, warnings)
    ta, a, tg, w, bridged = _bridge_short_gaps(acc, gyr, ta, a, tg, w, short, warnings)
    w, gu = _check_axes(acc, gyr, ta, a, tg, w, gu, warnings)
    one_clock = ta.shape == tg.shape and np.array_equal(ta, tg)
    for name, tt, src in ([("accelerometer and gyroscope", ta, acc.where)] if one_clock else
                          [("accelerometer", ta, acc.where), ("gyroscope", tg, gyr.where)]):
        note = _missing_samples_notice(tt, name, src)
        if note is not None:
            warnings.append(note)
    meta["rates_hz"] = {"accel": _rate(ta), "gyro": _rate(tg)}
    meta.setdefault("units", {}).update({"accel": au, "gyro": gu, "time": acc.time_unit})
    meta["units_source"] = {"accel": acc.unit_src if acc.unit else "guessed",
                            "gyro": gyr.unit_src if gyr.unit else "guessed"}
    meta.setdefault("device", None)
    meta.setdefault("platform", None)
    for name, tt, other in (("accelerometer", ta, tg), ("gyroscope", tg, ta)):
        lost = max(other[0] - tt[0], 0.0) + max(tt[-1] - other[-1], 0.0)
        if lost > 1.0:
            warnings.append(Notice("stream-trimmed", f"{lost:.2f} s of {name} data outside the common time span dropped"))
    temp_pair = None
    if temp is not None:
        temp_pair = (temp.t + _offset(temp.origin, o), temp.xyz[:, 0])
    same = ta.shape == tg.shape and np.array_equal(ta, tg)
    rate = opts.rate_hz if acc.time_unit not in ("rate", "counter") else None
    notices = _notices(warnings)
    merged = _merge(bridged)
    if same and rate is None:
        meta["rate_hz"] = _rate(ta)
        tt = None if temp_pair is None else np.interp(ta, *temp_pair)
        return ImuData(ta, a, w, tt, meta, notices, merged)
    notes.append("accelerometer and gyroscope resampled onto one time base (linear interpolation)")
    imu = align_streams(ta, a, tg, w, rate_hz=rate, temperature=temp_pair, meta=meta)
    imu.notices, imu.bridged = notices, merged
    return imu


def _longest_piece(acc: _Stream, gyr: _Stream, ta, a, tg, w, lo: float, hi: float, opts, meta: dict, warnings: list):
    """The gaps inside the streams' common span ``[lo, hi]`` (s): those up to ``opts.bridge_gap_s``
    are listed to bridge, longer ones refused, or (``gaps='longest'``) the longest piece without
    one kept (notice ``gaps-longest-piece``). Returns ``(ta, a, tg, w, short)``: the streams kept
    and, per stream name, the sample indices of the short gaps to bridge."""
    bridge_s = opts.bridge_gap_s if opts.bridge_gap_s is not None else 0.0
    spans, short = [], {}
    for name, s, tt in (("accelerometer", acc, ta), ("gyroscope", gyr, tg)):
        idx, lim = _gap_list(tt, opts.max_gap)
        idx = idx[(tt[idx + 1] > lo) & (tt[idx] < hi)]  # only gaps inside the common span matter
        length = tt[idx + 1] - tt[idx]
        long_ = idx[length > bridge_s]
        short[name] = idx[length <= bridge_s]
        if short[name].size > max(MAX_BRIDGED_GAPS, MAX_BRIDGED_FRACTION * tt.size):
            raise RecordingError(s.where, f"{short[name].size} drop-outs (steps > {lim:.3g} s) in {tt.size} {name} "
                                          "samples: the time stamps are irregular, not a few lost samples; re-export "
                                          "with the sensor's own time stamps, or give --rate HZ without a time column")
        if long_.size and opts.gaps != "longest":
            k = long_[0]
            raise RecordingError(s.where, f"gap of {fmt_time(tt[k + 1] - tt[k], 3)} s in the {name} data at t = "
                                          f"{fmt_time(tt[k], 3)} s "
                                          f"(line {s.lines[k + 1]}; {long_.size} gap(s) > {max(lim, bridge_s):.3g} s, "
                                          f"the longest bridged is {bridge_s:g} s); pass gaps='longest' "
                                          "(--gaps longest) to keep the longest piece without such a gap")
        spans += [(tt[k], tt[k + 1]) for k in long_]
    if spans:
        edges = sorted([(lo, lo)] + spans + [(hi, hi)])
        ends = np.maximum.accumulate([e[1] for e in edges])  # overlapping gaps of the two streams merge
        pieces = [(max(e0, lo), min(e1[0], hi)) for e0, e1 in zip(ends[:-1], edges[1:])]
        pieces = [p for p in pieces if p[1] > p[0]]
        if not pieces:
            raise RecordingError(meta.get("source"), "no gap-free piece common to accelerometer and gyroscope")
        p0, p1 = max(pieces, key=lambda p: p[1] - p[0])
        warnings.append(Notice("gaps-longest-piece", f"{len(spans)} gap(s) longer than {bridge_s:g} s in the data: "
                                                     f"kept the longest piece without one, {fmt_time(p0, 3)}..{fmt_time(p1, 3)} s"))
        ka, kg = (ta >= p0) & (ta <= p1), (tg >= p0) & (tg <= p1)
        short = {"accelerometer": _reindex(short["accelerometer"], ka), "gyroscope": _reindex(short["gyroscope"], kg)}
        ta, a, tg, w = ta[ka], a[ka], tg[kg], w[kg]
        if ta.size < 2 or tg.size < 2:
            raise RecordingError(meta.get("source"), "the longest piece without a gap has fewer than 2 samples")
    return ta, a, tg, w, short


def _bridge_short_gaps(acc: _Stream, gyr: _Stream, ta, a, tg, w, short: dict, warnings: list):
    """Bridge the short gaps ``short`` (per stream, sample indices) by linear interpolation, with
    a ``gap-bridged`` notice per stream (one when both have the same gaps). Returns ``(ta, a, tg,
    w, bridged)``, ``bridged`` the ``(t0, t1)`` intervals bridged, s."""
    bridged, found = [], {}
    for name in ("accelerometer", "gyroscope"):
        idx = short[name]
        if idx.size:
            tt = ta if name == "accelerometer" else tg
            found[name] = [(float(tt[k]), float(tt[k + 1])) for k in idx]
            bridged += found[name]
    if found:
        same_gaps = len(found) == 2 and found["accelerometer"] == found["gyroscope"]
        groups = [("accelerometer and gyroscope", found["accelerometer"])] if same_gaps else list(found.items())
        for name, spans_b in groups:
            at = ", ".join(f"{b0:.3f} s ({(b1 - b0) * 1e3:.0f} ms)" for b0, b1 in spans_b[:5])
            more = f" and {len(spans_b) - 5} more" if len(spans_b) > 5 else ""
            src = acc.where if name.startswith("acc") else gyr.where
            warnings.append(Notice("gap-bridged", f"{src}: bridged {len(spans_b)} short drop-out(s) in the {name} "
                                                  f"data by linear interpolation, at {at}{more}"))
        if "accelerometer" in found:
            ta, a = bridge(ta, a, short["accelerometer"])
        if "gyroscope" in found:
            tg, w = bridge(tg, w, short["gyroscope"])
    return ta, a, tg, w, bridged


def _check_gyro_guess(acc, a, gyr, w, gu, warnings):
    """A guessed gyro unit checked against the tilting the accelerometer sees (see tilt_rate_ratio)."""
    ratio = tilt_rate_ratio(acc.t + _offset(acc.origin, 0), a, gyr.t + _offset(gyr.origin, 0), w)
    if ratio is None:
        return w, gu
    other = "deg/s" if gu == "rad/s" else "rad/s"
    factor = np.pi / 180.0 if gu == "rad/s" else 180.0 / np.pi
    if abs(np.log(ratio / factor)) < abs(np.log(ratio)) and abs(np.log(ratio / factor)) < np.log(3.0):
        for k, n in enumerate(warnings):
            if isinstance(n, Notice) and n.code == "units-guessed" and "gyroscope" in n.message:
                warnings[k] = Notice("units-guessed", f"{gyr.where}: no gyroscope unit given; the tilting the "
                                     f"accelerometer sees is {ratio:.3g} x the gyro's read as {gu}: read as {other} "
                                     f"(a guess: give it with --units gyro={other})")
        return w * factor, other
    return w, gu


def _check_time_units(acc: _Stream, gyr: _Stream, warnings: list) -> tuple[_Stream, _Stream]:
    """Streams whose time spans differ by ~1e3, 1e6 or 1e9: the one in the wrong unit rescaled, with
    a ``units-corrected`` notice (see :func:`~phonenav.io.consistency.time_unit_factor`)."""
    spans = [float(s.t[-1] - s.t[0]) for s in (acc, gyr)]
    rates = [(s.t.size - 1) / d if d > 0 else 0.0 for s, d in zip((acc, gyr), spans)]
    hit = time_unit_factor(spans[0], rates[0], spans[1], rates[1])
    if hit is None:
        return acc, gyr
    name, factor = hit
    s = acc if name == "accelerometer" else gyr
    start = (s.origin[0] * 1e-9 + s.origin[1]) * factor
    ns = int(np.floor(start * 1e9))
    fixed = _Stream(s.t * factor, s.xyz, s.where, s.unit, s.unit_src, s.lines, (ns, start - ns * 1e-9), s.time_unit)
    other = "gyroscope" if name == "accelerometer" else "accelerometer"
    unit = {1e-3: "ms", 1e-6: "us", 1e-9: "ns", 1e3: "ks", 1e6: "Ms", 1e9: "Gs"}.get(factor, f"{factor:g} s")
    warnings.append(Notice("units-corrected", f"{s.where}: the {name} time spans {fmt_time(spans[name == 'gyroscope'], 3)} s, "
                                              f"the {other}'s {fmt_time(spans[name != 'gyroscope'], 3)} s ({1 / factor:g} "
                                              f"times as long): its time is in {unit}, not {s.time_unit}; converted"))
    return (fixed, gyr) if name == "accelerometer" else (acc, fixed)


def _check_axes(acc: _Stream, gyr: _Stream, ta, a, tg, w, gu: str, warnings: list):
    """The gyro against the accelerometer's rests (:func:`~phonenav.io.consistency.axis_fit`): a
    gyro unit the rests contradict is corrected (``units-corrected``); axes they contradict are
    refused, naming the permutation that fits."""
    fit = axis_fit(ta, a, tg, w)
    if fit is None or not fit.inconsistent:
        return w, gu
    if fit.unit_inconsistent:
        new = {"deg/s read as rad/s": "deg/s", "rad/s read as deg/s": "rad/s"}[fit.unit]
        warnings.append(Notice("units-corrected", f"{gyr.where}: the gyroscope reads as {gu}, but {fit.describe()}: "
                                                  f"read as {new}"))
        return w * SCALES[fit.unit], new
    raise RecordingError(acc.where if acc.where == gyr.where else f"{acc.where} + {gyr.where}",
                         f"the accelerometer and the gyroscope disagree: {fit.describe()}; a swapped, relabelled or "
                         "sign-flipped axis column? (check the headers, or name the columns with --columns)")


def _notices(items: list) -> list[Notice]:
    """Warnings (Notices or plain strings) as Notices, each message once."""
    return unique_notices(items, "reader-warning")


def _merge(spans: list) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for a, b in sorted(spans):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def _reindex(idx: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Gap indices (gap after sample k) into the kept samples ``keep`` (a boolean mask)."""
    pos = np.cumsum(keep) - 1
    ok = keep[idx] & keep[np.minimum(idx + 1, keep.size - 1)]
    return pos[idx[ok]]


def _check_range(s: _Stream, si: np.ndarray, name: str, limit: float, unit: str) -> np.ndarray:
    """Refuse values beyond any sensor's range (a corrupt cell such as 1e308), naming the line."""
    big = (si > limit) | (si < -limit)
    if big.any():
        k, j = np.argwhere(big)[0]
        raise RecordingError(s.where, f"{name} value {float(s.xyz[k, j]):.6g} at line {s.lines[k]} is beyond any "
                                      f"sensor's range (|value| > {limit:g} {unit} in SI): a corrupt cell?")
    return si
