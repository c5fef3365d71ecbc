"""Checks of numeric options and output paths shared by ``characterize`` and ``calibrate``.

Bad values become a :class:`~phonenav.cli.main.UsageError` (one line, exit 2), never a traceback.
"""

from __future__ import annotations

import math


def check_number(value, option: str, lo: float, hi: float, unit: str, *, lo_open: bool = False):
    """``value`` if it is a finite number in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``), else UsageError.

    Args:
        value: the parsed option (None passes through).
        option: its name for the message, e.g. ``"--min-rest"``.
        lo: smallest accepted value.
        hi: largest accepted value.
        unit: unit for the message.
        lo_open: exclude ``lo`` itself.
    """
    from .main import UsageError

    if value is None:
        return None
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
        raise UsageError(f"{option} {value!r}: expected a finite number in {rng} {unit}")
    return value


def gravity_from_args(args) -> tuple[float | None, float]:
    """Local gravity and its 1-sigma (m/s^2) from ``--g`` or ``--latitude``/``--height``.

    ``--g`` is taken as exact; latitude/height use :func:`phonenav.frames.local_gravity` with
    1e-3 m/s^2 for local anomalies (100 mGal, beyond most places). Neither: ``(None, 0)``,
    which the caller resolves (calibrate: latitude unknown; characterize: the record's own ``|f|``).

    Args:
        args: parsed arguments with ``g``, ``latitude``, ``height``.
    """
    from ..frames import local_gravity
    from .main import UsageError

    g = check_number(getattr(args, "g", None), "--g", 9.7, 9.9, "m/s^2")
    lat = check_number(getattr(args, "latitude", None), "--latitude", -90.0, 90.0, "deg")
    h = check_number(getattr(args, "height", None), "--height", -1000.0, 20000.0, "m")
    if g is not None and (lat is not None or h is not None):
        raise UsageError("--g and --latitude/--height both given: pass one of them")
    if g is not None:
        return float(g), 0.0
    if lat is None:
        if h is not None:
            raise UsageError("--height needs --latitude as well")
        return None, 0.0
    return local_gravity(lat, 0.0 if h is None else h), 1e-3

