"""phonenav: inertial navigation with a smartphone's accelerometer and gyroscope.

    import phonenav
    result = phonenav.measure("box.zip", shape="box")
    print(result.summary())

Conventions (frames, signs, units) are written once, in :mod:`phonenav.frames`; the map of the
package is ARCHITECTURE.md. The names below are imported on first use, so ``import phonenav``
stays fast (numba and scipy load only when needed). ``phonenav.measure``, ``phonenav.characterize``
and ``phonenav.track`` are the functions even though modules of the same names exist (import
those as ``from phonenav.measure import ...`` or ``importlib.import_module``). ``measure``,
``characterize``, ``calibrate`` and ``track`` take an :class:`ImuData` or a path (``str``, ``bytes``
or ``os.PathLike``); their results have ``to_dict()``, ``to_json()`` (a string) and a ``repr``
with the numbers.
"""

from __future__ import annotations

import importlib
import sys
import types

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS = {
    "ImuData": "phonenav.data",
    "Notice": "phonenav.data",
    "RecordingError": "phonenav.data",
    "read_recording": "phonenav.io",
    "ReadOptions": "phonenav.io",
    "SensorProfile": "phonenav.imu",
    "preset": "phonenav.imu",
    "simulate": "phonenav.imu",
    "detect_rests": "phonenav.rests",
    "find_rests": "phonenav.rests",
    "RestResult": "phonenav.rests",
    "run_filter": "phonenav.eskf",
    "FilterConfig": "phonenav.eskf",
    "Solution": "phonenav.eskf",
    "measure": "phonenav.measure",
    "MeasureConfig": "phonenav.measure",
    "MeasureResult": "phonenav.measure",
    "Shape": "phonenav.shapes",
    "SHAPES": "phonenav.shapes",
    "characterize": "phonenav.api",
    "calibrate": "phonenav.api",
    "Characterization": "phonenav.characterize",
    "Calibration": "phonenav.characterize",
    "track": "phonenav.api",
    "TrackResult": "phonenav.track",
    "TrackConfig": "phonenav.track",
    "StudyConfig": "phonenav.accuracy",
    "run_study": "phonenav.accuracy",
    "run_budget": "phonenav.accuracy",
    "measure_known": "phonenav.accuracy",
}

#: Public names whose object has another name in its module.
_ALIASES = {"simulate": "simulate_imu"}

__all__ = sorted(_EXPORTS) + ["__version__"]

#: Public functions whose module has the same name: the package attribute stays the function.
_FUNCTION_OVER_MODULE = ("measure", "characterize", "track")


class _Package(types.ModuleType):
    def __setattr__(self, name, value):
        # the import system sets phonenav.<submodule> = module after loading it; keep the function
        if name in _FUNCTION_OVER_MODULE and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'phonenav' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), _ALIASES.get(name, name))
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
