"""Static characterisation of a phone lying still: bias, noise terms, temperature, the profile.

The pipeline of :func:`characterize`: trim the handling at the ends, replace spikes, refuse a
record where the phone moved, split each sensor's record at its bias steps and cut the bumps
(:mod:`.clean`), then per piece the means and pooled over the pieces the Allan deviation and the
noise terms (:mod:`.allan`), and the bias against temperature (:mod:`.temperature`). The same
figures of the record as it is (nothing left out) are kept beside them when cleaning changed anything.
"""

from __future__ import annotations

import numpy as np

from ..data import ImuData, Notice, RecordingError, unique_notices
from ..frames import GRAVITY_UNKNOWN_LATITUDE
from ..units import EARTH_RATE, G0
from .allan import allan_deviation_pieces, allan_fit, octave_taus
from .clean import CharacterizeConfig, Cleaning, clean_record
from .result import AXES, DEG, Characterization, CleaningSummary, Piece, SensorStats
from .stillness import check_static, disturbed_samples, standard_error_of_mean, trim_handling
from .temperature import temperature_regression

__all__ = ["AXES", "DEG", "Characterization", "CharacterizeConfig", "CleaningSummary", "Piece", "SensorStats", "characterize"]

DISPLAY = {"accel": (1e6 / G0, "ug"), "gyro": (DEG * 3600, "deg/h")}
"""Unit the messages show each sensor's values in: (factor from SI, name)."""
SENSOR_NAME = {"accel": "accelerometer", "gyro": "gyro"}


def _nominal_gravity(mean_f: np.ndarray, g: float) -> tuple[np.ndarray, str]:
    """``+-g`` on the axis closest to the measured gravity direction (phone assumed lying level on
    that face), and that axis's name, e.g. '+z'."""
    k = int(np.argmax(np.abs(mean_f)))
    s = 1.0 if mean_f[k] >= 0 else -1.0
    nom = np.zeros(3)
    nom[k] = s * g
    return nom, ("+" if s > 0 else "-") + AXES[k]


_TEMPERATURE_CODES = {"barely changed": "temperature-flat", "cannot be told apart": "temperature-like-drift"}


def _reader_notices(imu: ImuData) -> list[Notice]:
    """What the reader did, as Notices: its own (``imu.notices``: which file it took, rows dropped,
    units guessed, ...), then its notes (``recording-note``, info) that do not repeat them."""
    notes = [m if isinstance(m, Notice) else Notice("recording-note", str(m), "info")
             for m in imu.meta.get("notes", []) or []]
    return unique_notices(list(imu.notices) + notes)


def _merge_axes(notices: list[Notice]) -> list[Notice]:
    """Per-axis fit notices ('accel x: ...') that say the same for several axes, said once ('accel x, y, z: ...')."""
    groups: dict = {}
    order = []
    for n in notices:
        pre, _, text = n.message.partition(": ")
        sensor, _, axis = pre.rpartition(" ")
        key = (n.code, n.severity, sensor, text)
        if key not in groups:
            groups[key] = []
            order.append(key)
        groups[key].append(axis)
    return [Notice(code, f"{SENSOR_NAME.get(sensor, sensor)} {', '.join(axes)}: {text}", sev)
            for (code, sev, sensor, text) in order for axes in [groups[(code, sev, sensor, text)]]]


def _stats(y: np.ndarray, y_mean: np.ndarray, labels: np.ndarray, t: np.ndarray, rate: float, taus, name: str,
           messages: list | None) -> SensorStats:
    """Means per piece (of ``y_mean``, not temperature-compensated), their standard errors, the
    pooled std, Allan deviation and noise fits (of ``y``) over the pieces of ``labels``."""
    idx = [np.flatnonzero(labels == k) for k in range(int(labels.max()) + 1)]
    P = [y[i] for i in idx]
    pieces = []
    for i, p in zip(idx, P):
        se = np.array([standard_error_of_mean(p[:, k], rate)[0] for k in range(3)])
        pieces.append(Piece(float(t[i[0]] - t[0]), float(t[i[-1]] - t[0]), int(i.size), y_mean[i].mean(axis=0), se))
    n = np.array([pc.n_samples for pc in pieces], float)
    wts = n / n.sum()
    mean = np.sum([w_ * pc.mean for w_, pc in zip(wts, pieces)], axis=0)
    se = np.sqrt(np.sum([w_**2 * pc.mean_se**2 for w_, pc in zip(wts, pieces)], axis=0))
    dof = np.maximum(n - 1, 0)
    std = np.sqrt(np.sum([d * p.var(axis=0, ddof=1) if d > 0 else np.zeros(3) for d, p in zip(dof, P)], axis=0) / max(dof.sum(), 1))
    if taus is None:
        taus = octave_taus(int(n.max()), rate)
    al = [allan_deviation_pieces([p[:, k] for p in P], rate, taus) for k in range(3)]
    if min(len(r.tau) for r in al) < 3:
        raise RecordingError("", f"the longest clean piece of the {SENSOR_NAME[name]} record is {n.max() / rate:.1f} s: "
                                 "too short for an Allan analysis")
    fits = [allan_fit(r.tau, r.adev, r.edf, name=f"{name} {AXES[k]}", display=DISPLAY[name]) for k, r in enumerate(al)]
    if messages is not None:
        messages += [m for f in fits for m in f.messages]
    return SensorStats(mean, mean.copy(), se, std, al, fits, pieces)


def _event_notices(imu: ImuData, y_raw: dict, cl: dict, cfg: CharacterizeConfig) -> list[Notice]:
    """Spikes and steps in both sensors, with times and sizes, and what was done about them."""
    out = []
    t0 = float(imu.t[0])
    for key in ("accel", "gyro"):
        name, (scale, unit) = SENSOR_NAME[key], ((1e3 / G0, "mg") if key == "accel" else DISPLAY[key])
        c, y = cl[key], y_raw[key]
        sp = c.spikes
        if sp.size:
            dev = np.abs(y[sp] - np.median(y, axis=0)).max() * scale
            when = ", ".join(f"{imu.t[i] - t0:.1f}" for i in sp[:5])
            out.append(Notice("spikes", f"{sp.size} spike sample(s) in the {name} (beyond {cfg.spike_sigma:g} times the robust sigma, up to "
                              f"{dev:.3g} {unit} off) at t = {when}{', ...' if sp.size > 5 else ''} s: a glitch or a knock; "
                              f"each replaced by the median of the {cfg.spike_window_s:g} s around it"))
        for i, size in c.steps:
            d = ", ".join(f"{AXES[k]} {size[k] * scale:+.3g}" for k in range(3))
            why = " (an OS re-calibration of the gyro bias looks like this)" if key == "gyro" else ""
            out.append(Notice("bias-step", f"the {name} mean steps at t = {imu.t[i] - t0:.1f} s by {d} {unit}{why}; "
                              f"the pieces before and after it are analysed separately ({cfg.step_guard_s:g} s left out "
                              "on each side; the bias of each piece is reported)"))
    return out


def _differences(char: Characterization) -> list[Notice]:
    """One notice per sensor whose noise density or bias instability moved by more than the
    stated fraction when the detected events were left out."""
    out = []
    for key in ("accel", "gyro"):
        parts = []
        for attr, what in (("white", "noise density"), ("bias_instability", "bias instability")):
            if char.raw_differs(key, attr):
                new = np.array(getattr(char, key).arr(attr))
                old = np.array(char.before_cleaning[key].arr(attr))
                k = int(np.argmax(np.abs(old / new - 1)))
                parts.append(f"the {what} {old[k] / new[k]:.2f} times the cleaned value ({AXES[k]})")
        if parts:
            out.append(Notice("cleaning-changed-figures", f"left in, the {SENSOR_NAME[key]}'s spikes, steps and bumps would make "
                              f"{' and '.join(parts)}, more than {100 * char.show_raw_above:.0f} % off: the cleaned figures "
                              "are reported, those of the record as it is shown beside them", "info"))
    return out


def characterize(imu: ImuData, g: float | None = None, taus: np.ndarray | None = None, check: bool = True,
                 config: CharacterizeConfig | None = None) -> Characterization:
    """Static characterisation of ``imu`` (the phone lying still). See the package docstring.

    With ``check``, handling at the ends is trimmed (:func:`trim_handling`) and the rest must be
    still (:func:`check_static`, after spikes are replaced). With ``config.clean`` (the default)
    spikes are replaced by the running median, each sensor's record is split at its bias steps
    and the disturbed windows are cut out (:mod:`.clean`); the bias is estimated per piece and the
    Allan deviation pooled over the pieces, and the figures of the record as it is are kept in
    ``before_cleaning``. Warnings are :class:`~phonenav.data.Notice` s: what the reader did
    (``recording``, ``recording-note``, ``gyro-file``), spikes (``spikes``) and steps
    (``bias-step``), short or uneven records, fits that could not be made
    (``gauss-markov-not-estimated``).

    Args:
        imu: the record (an :class:`~phonenav.data.ImuData`, or a recording's path: str, bytes or PathLike).
        g: local gravity, m/s^2 (:func:`phonenav.frames.local_gravity`); None: the mid value of
            normal gravity, 9.8062 +- 0.026 m/s^2, which leaves the accelerometer bias on the
            gravity axis uncertain by that much (a note says so).
        taus: averaging times, s (default octave-spaced up to a quarter of the longest piece).
        check: trim handling and refuse a record where the phone moved.
        config: the policy numbers (:class:`CharacterizeConfig`).

    Raises:
        RecordingError: the phone moved or the record is too short for any Allan analysis
            (< 8 s or fewer than 4 octaves of tau).
    """
    cfg = config or CharacterizeConfig()
    if not isinstance(imu, ImuData):
        from ..io import read_recording

        imu = read_recording(imu)
    src = imu.source
    warnings: list[Notice] = _reader_notices(imu)
    notes: list[str] = []
    if g is None:
        g, g_sigma = GRAVITY_UNKNOWN_LATITUDE
        notes.append(f"local gravity not given: {g} m/s^2 assumed (latitude unknown): the accelerometer bias on the "
                     f"gravity axis is uncertain by {g_sigma / G0 * 1e3:.2g} mg; pass the latitude and height")
    if check:
        imu, msg = trim_handling(imu)
        warnings += [Notice("handling-trimmed", m, "info") for m in msg]
    rate = imu.rate_hz
    N = len(imu)
    dts = np.diff(imu.t)
    if np.std(dts) > 0.05 * np.median(dts):
        warnings.append(Notice("uneven-sampling", f"uneven sampling (interval std {100 * np.std(dts) / np.median(dts):.0f} % "
                               "of median); Allan deviation assumes a uniform rate"))
    if len(octave_taus(N, rate) if taus is None else taus) < 4 or imu.duration < 8.0:
        raise RecordingError(src, f"record too short for characterisation ({imu.duration:.1f} s); lie the phone still for at least 10 minutes, ideally 1-2 hours")
    nothing = np.zeros(N, bool)
    cl = clean_record(imu.accel, imu.gyro, rate, nothing, cfg)
    despiked = ImuData(imu.t, cl["accel"].y, cl["gyro"].y, imu.temperature, dict(imu.meta), list(imu.notices), list(imu.bridged))
    if check:
        # the motion check sees the gyro without its bias steps (a step is not a rotation: the rate
        # stays); the accelerometer keeps its steps (a tilt is one)
        level = despiked.gyro.copy()
        for i, size in cl["gyro"].steps:
            level[i:] -= size
        still = ImuData(imu.t, despiked.accel, level, None, dict(imu.meta))
        try:
            warnings += [Notice("brief-disturbance", m) for m in check_static(still, g)]
        except RecordingError as exc:
            raise RecordingError(src, exc.problem) from None
        if cfg.clean:
            disturbed = disturbed_samples(still)
            if disturbed.any():
                cl = clean_record(imu.accel, imu.gyro, rate, disturbed, cfg)
    for key in ("accel", "gyro"):
        if cl[key].n_pieces == 0:
            warnings.append(Notice("cleaning-left-nothing", f"no piece of the {SENSOR_NAME[key]} record between its steps "
                                   f"and bumps is {cfg.min_piece_s:g} s long: the whole record is analysed as it is"))
            cl[key] = Cleaning(getattr(imu, key), np.zeros(N, np.int32), np.zeros(0, int), [], 0.0)
    warnings += _event_notices(imu, {"accel": imu.accel, "gyro": imu.gyro}, cl, cfg)
    if N / rate < 600.0:
        warnings.append(Notice("short-record", f"short record ({N / rate:.0f} s): bias instability needs >= 10 min, "
                               "rate random walk >= 1 h"))
    labels = {k: cl[k].labels for k in ("accel", "gyro")}
    temp = temperature_regression(imu, labels=labels if cfg.clean else None, accel=cl["accel"].y, gyro=cl["gyro"].y)
    comp = {"accel": np.zeros(3), "gyro": np.zeros(3)}
    if temp is not None and np.isfinite(temp.accel_coeff).all() and np.isfinite(temp.gyro_coeff).all():
        comp["accel"] = np.where(temp.accel_significant, temp.accel_coeff, 0.0)
        comp["gyro"] = np.where(temp.gyro_significant, temp.gyro_coeff, 0.0)
        if temp.accel_significant.any() or temp.gyro_significant.any():
            notes.append("the significant temperature terms were removed before the Allan analysis (noise terms are temperature-compensated)")

    def compensated(key, y):
        return y - np.outer(imu.temperature - imu.temperature.mean(), comp[key]) if comp[key].any() else y

    fit_msgs: list[Notice] = []
    sensors, raw = {}, {}
    changed = any(cl[k].changed for k in ("accel", "gyro"))
    whole = np.zeros(N, np.int32)
    for key in ("accel", "gyro"):
        y = cl[key].y
        try:
            sensors[key] = _stats(compensated(key, y), y, cl[key].labels, imu.t, rate, taus, key, fit_msgs)
            if changed:
                yr = getattr(imu, key)
                raw[key] = _stats(compensated(key, yr), yr, whole, imu.t, rate, taus, key, None)
        except RecordingError as exc:
            raise RecordingError(src, exc.problem) from None
    for m in _merge_axes(fit_msgs):
        if m.code == "no-rate-random-walk":
            notes.append(m.message)
        else:
            warnings.append(m)
    accel, gyro = sensors["accel"], sensors["gyro"]
    nom, gax = _nominal_gravity(accel.mean, g)
    notes.append(
        f"accelerometer bias = mean - {g:g} m/s^2 on {gax}, assuming the phone lies level on that face; "
        "a tilt of 1 mrad reads as ~0.01 m/s^2 on the other axes (use `phonenav calibrate` to separate them)"
    )
    accel.bias = accel.mean - nom
    if raw:
        raw["accel"].bias = raw["accel"].mean - nom
    if np.min(gyro.bias_se) < EARTH_RATE:
        notes.append("the gyro bias includes the earth-rate component (up to 7.3e-5 rad/s = 15 deg/h), which is above its standard error here")
    if temp is None:
        notes.append("no temperature channel: temperature dependence not analysed")
    else:
        for m in temp.messages:
            code = next((c for key, c in _TEMPERATURE_CODES.items() if key in m), "temperature")
            warnings.append(Notice(code, m))
    tc = {k: v.copy() for k, v in comp.items()} if any(v.any() for v in comp.values()) else None
    summary = None
    if cfg.clean:
        summary = {k: CleaningSummary(int(cl[k].spikes.size), [(float(imu.t[i] - imu.t[0]), np.asarray(d, float)) for i, d in cl[k].steps],
                                      float((cl[k].labels < 0).sum() / rate), cl[k].labels) for k in ("accel", "gyro")}
    char = Characterization(imu.duration, rate, N, gax, accel, gyro, temp, [], notes, tc, summary, raw or None,
                            imu.meta.get("gyro_file"), imu.meta.get("gyro_kind"), cfg.show_raw_above, despiked)
    char.warnings = unique_notices(warnings + _differences(char))
    return char
