"""What a phone's sensors are, independent of where their data come from: :class:`SensorProfile`
(the error model's parameters, SI), the named presets, the datasheet units they are written in,
and applying a profile's calibration to a recording.

The readers (:mod:`phonenav.io`), the filter, the measurement, the characterisation and the
simulator (:mod:`phonenav.imu`) all import it; it imports only :mod:`phonenav.data`,
:mod:`phonenav.frames` and :mod:`phonenav.units`.
"""

from __future__ import annotations

from .calibration import OFFSET_SESSION_SIGMA_S, RESIDUAL_FLOORS, apply_calibration, calibrated_counterpart
from .datasheet import deg_per_hr, deg_per_rthr, dps, dps_per_rthz, lsb, mg, mps_per_rthr, mrad, percent, ug, ug_per_rthz
from .profiles import CALIBRATION_KEYS, DEFAULT_PROFILE, MAX_TIMING_JITTER, PRESETS, SOURCES, UNITS, SensorProfile, preset

__all__ = [
    "CALIBRATION_KEYS", "DEFAULT_PROFILE", "MAX_TIMING_JITTER", "OFFSET_SESSION_SIGMA_S", "PRESETS", "RESIDUAL_FLOORS",
    "SOURCES", "UNITS", "SensorProfile", "apply_calibration", "calibrated_counterpart", "deg_per_hr", "deg_per_rthr",
    "dps", "dps_per_rthz", "lsb", "mg", "mps_per_rthr", "mrad", "percent", "preset", "ug", "ug_per_rthz",
]
