"""Accelerometer and gyroscope values -> SI, units from the header checked against physics (|f| ~ g at
rest), a guess from the data only as the fallback, and said so."""

from __future__ import annotations

import numpy as np

from ..data import Notice, RecordingError
from ..units import G0
from .columns import _ACCEL_SCALE, _GYRO_SCALE
from .streams import _Stream


def _accel_si(s: _Stream, warnings: list) -> tuple[np.ndarray, str]:
    """Accelerometer in m/s^2, checked against gravity: median |f| must be ~9.8 m/s^2."""
    with np.errstate(over="ignore", invalid="ignore"):
        nm = float(np.median(np.linalg.norm(s.xyz, axis=1)))
    unit = s.unit
    if unit is None:
        if 0.7 <= nm <= 1.3:
            unit = "g"
            warnings.append(Notice("units-guessed", f"{s.where}: no accelerometer unit given; median |a| = {nm:.3g} in the file's units -> read as g "
                                    "(give it with --units accel=g or accel=m/s^2)"))
        elif 7.0 <= nm <= 12.5:
            unit = "m/s^2"
    if unit is not None and unit not in _ACCEL_SCALE:
        raise RecordingError(s.where, f"unknown accelerometer unit {str(unit)!r} (use m/s^2 or g)")
    si = nm * _ACCEL_SCALE.get(unit, 1.0)
    if unit is not None and 7.0 <= si <= 12.5:
        return _scaled(s.xyz, _ACCEL_SCALE[unit]), unit
    if unit == "m/s^2" and 0.7 <= nm <= 1.3 and s.unit_src == "documented":
        warnings.append(Notice("units-corrected", f"{s.where}: median |a| = {nm:.3g} in the file's units: values are in g, not m/s^2; converted"))
        return s.xyz * G0, "g"
    if unit == "m/s^2" and 0.7 <= nm <= 1.3:
        raise RecordingError(s.where, f"median |a| = {nm:.3g} m/s^2, not ~9.81: the values look like g (pass "
                                      "units accel=g), or this is linear acceleration without gravity")
    if si < 3.0 and nm < 3.0:
        raise RecordingError(s.where, f"median |a| = {nm:.3g} {unit or ''}: this is linear acceleration without "
                                      "gravity; record the accelerometer WITH gravity (raw accelerometer) instead")
    if 15.0 <= nm <= 80.0:
        raise RecordingError(s.where, f"median |value| = {nm:.3g}, not ~9.8 m/s^2 or ~1 g: this looks like a "
                                      "magnetometer (uT), not an accelerometer")
    hint = " (looks like g: pass units accel=g)" if 0.7 <= nm <= 1.3 else ""
    raise RecordingError(s.where, f"median |a| = {nm:.4g} {unit or '(no unit)'} is not ~9.81 m/s^2 "
                                  f"at rest{hint}; check the accelerometer units")


def _gyro_si(s: _Stream, warnings: list) -> tuple[np.ndarray, str]:
    """Gyro in rad/s: header unit first; fallback 95th percentile of |w| > 20 => deg/s."""
    p95 = float(np.percentile(np.abs(s.xyz).ravel(), 95, overwrite_input=True))
    unit = s.unit
    if unit is None:
        unit = "deg/s" if p95 > 20 else "rad/s"
        warnings.append(Notice("units-guessed", f"{s.where}: no gyroscope unit given; 95th percentile |w| = {p95:.3g} in the file's units -> read as "
                                    f"{unit} (a guess: give it with --units gyro=deg/s or gyro=rad/s)"))
    elif unit == "rad/s" and p95 > 20:
        warnings.append(Notice("units-doubtful", f"{s.where}: gyro 95th percentile {p95:.3g} rad/s is implausible; is it deg/s? "
                                    "(--units gyro=deg/s)"))
    if unit not in _GYRO_SCALE:
        raise RecordingError(s.where, f"unknown gyroscope unit {str(unit)!r} (use rad/s or deg/s)")
    return _scaled(s.xyz, _GYRO_SCALE[unit]), unit


def _scaled(xyz: np.ndarray, scale: float) -> np.ndarray:
    """``xyz * scale``; ``xyz`` itself when the scale is 1 (SI already: no copy of millions of rows)."""
    return xyz if scale == 1.0 else xyz * scale


TILT_MIN_RAD = 0.5
"""Least tilting (integral of |d(f/|f|)/dt|, rad) for the gyro-unit check from the accelerometer."""


def tilt_rate_ratio(t: np.ndarray, accel: np.ndarray, t_gyro: np.ndarray, gyro: np.ndarray) -> float | None:
    """How fast gravity's direction turns in the accelerometer, over how fast the gyro says it turns.

    With slow motion ``f`` points along gravity, fixed in the n frame, so in the body frame
    ``d(u)/dt = -w x u`` for ``u = f / |f|``. The ratio of the two integrated rates (both in rad) is
    ~1 when the gyro is in rad/s and ~pi/180 when deg/s values were read as rad/s. None when the
    phone tilts less than :data:`TILT_MIN_RAD` (the check cannot tell).

    Args:
        t: (N,) accelerometer time, s.
        accel: (N, 3) specific force, m/s^2.
        t_gyro: (M,) gyro time, s.
        gyro: (M, 3) angular rate as read, rad/s.
    """
    if t.size < 20:
        return None
    dt = float(np.median(np.diff(t)))
    k = max(int(round(0.05 / dt)), 1)  # 50 ms moving average against vibration
    kernel = np.ones(k) / k
    f = np.column_stack([np.convolve(accel[:, j], kernel, mode="same") for j in range(3)])
    norm = np.linalg.norm(f, axis=1)
    u = f / np.maximum(norm, 1e-9)[:, None]
    del f  # (N, 3) temporaries freed as soon as used: a 2-hour 400 Hz recording has 2.9 M rows
    ok = (np.abs(norm - np.median(norm)) < 0.1 * np.median(norm))  # no strong linear acceleration
    ok[: k] = ok[-k:] = False
    seen = np.linalg.norm(np.gradient(u, t, axis=0), axis=1)[ok]
    w = np.column_stack([np.interp(t, t_gyro, gyro[:, j]) for j in range(3)])
    w = np.column_stack([np.convolve(w[:, j], kernel, mode="same") for j in range(3)])
    said = np.linalg.norm(np.cross(w, u), axis=1)[ok]
    del w, u
    step = np.gradient(t)[ok]
    tilt_seen, tilt_said = float(np.sum(seen * step)), float(np.sum(said * step))
    if max(tilt_seen, tilt_said) < TILT_MIN_RAD or tilt_said <= 0:
        return None
    return tilt_seen / tilt_said
