"""Datasheet units to SI: the converters presets and profiles are written with.

Each takes a number or an array in the datasheet unit its name says and returns SI (m/s^2,
(m/s^2)/sqrt(Hz), rad/s, (rad/s)/sqrt(Hz), rad, or a fraction). The g-based ones take
1 g = 9.81 m/s^2 (:data:`phonenav.frames.GRAVITY`), not the unit g0 = 9.80665
(:data:`phonenav.units.G0`): the presets were written with it and the seeded studies reproduce
with it; the 0.035 % difference is far below any noise figure's datasheet tolerance. Readers
and reports convert with g0.
"""

from __future__ import annotations

import math

import numpy as np

from ..frames import GRAVITY


_DEG = math.pi / 180.0


def _times(x, k: float):
    return np.asarray(x, float) * k if np.ndim(x) else float(x) * k


def ug(x):
    """Micro-g to m/s^2: ``x * 9.81e-6`` (1 g = :data:`phonenav.frames.GRAVITY` = 9.81 m/s^2).

    Args:
        x: value in ug (micro-g), a scalar or an array (the result has its shape).
    """
    return _times(x, 1e-6 * GRAVITY)


def mg(x):
    """Milli-g to m/s^2: ``x * 9.81e-3`` (1 g = 9.81 m/s^2).

    Args:
        x: value in mg (milli-g), a scalar or an array (the result has its shape).
    """
    return _times(x, 1e-3 * GRAVITY)


def ug_per_rthz(x):
    """Accelerometer noise density ug/sqrt(Hz) to (m/s^2)/sqrt(Hz): ``x * 9.81e-6``.

    Args:
        x: value in ug/sqrt(Hz), a scalar or an array (the result has its shape).
    """
    return _times(x, 1e-6 * GRAVITY)


def mps_per_rthr(x):
    """Velocity random walk m/s/sqrt(h) to (m/s^2)/sqrt(Hz): ``x / 60`` (sqrt(3600 s) = 60 sqrt(s)).

    Args:
        x: value in m/s/sqrt(h), a scalar or an array (the result has its shape).
    """
    return _times(x, 1.0 / 60.0)


def dps(x):
    """deg/s to rad/s: ``x * pi / 180``.

    Args:
        x: value in deg/s, a scalar or an array (the result has its shape).
    """
    return _times(x, _DEG)


def dps_per_rthz(x):
    """Gyro noise density (deg/s)/sqrt(Hz) to (rad/s)/sqrt(Hz): ``x * pi / 180``.

    Args:
        x: value in (deg/s)/sqrt(Hz), a scalar or an array (the result has its shape).
    """
    return _times(x, _DEG)


def deg_per_rthr(x):
    """Angular random walk deg/sqrt(h) to (rad/s)/sqrt(Hz): ``x * pi / 180 / 60``.

    Args:
        x: value in deg/sqrt(h), a scalar or an array (the result has its shape).
    """
    return _times(x, _DEG / 60.0)


def deg_per_hr(x):
    """deg/h to rad/s: ``x * pi / 180 / 3600``.

    Args:
        x: value in deg/h, a scalar or an array (the result has its shape).
    """
    return _times(x, _DEG / 3600.0)


def percent(x):
    """Percent to a fraction: ``x / 100`` (scale-factor errors).

    Args:
        x: value in percent, a scalar or an array (the result has its shape).
    """
    return _times(x, 1e-2)


def mrad(x):
    """Milliradian to rad: ``x * 1e-3``.

    Args:
        x: value in mrad, a scalar or an array (the result has its shape).
    """
    return _times(x, 1e-3)


def lsb(full_scale: float, bits: int) -> float:
    """Resolution of a signed ``bits``-bit converter spanning +-``full_scale``: ``2 FS / 2^bits``.

    Args:
        full_scale: range limit, the converter spans -full_scale..+full_scale (any unit).
        bits: converter word length.

    Returns:
        One LSB in the unit of ``full_scale``.
    """
    return 2.0 * float(full_scale) / 2.0**bits
