"""Sensor error models, presets and phone artefacts: motion -> :class:`Simulation` (an ImuData + its truth).

- :class:`SensorProfile`, its presets and the datasheet units live in :mod:`phonenav.sensors` (the
  readers, the filter and the measurement need them without the simulator); imported here too.
- :mod:`~phonenav.imu.errors`: the realised errors of a run and the bias processes.
- :mod:`~phonenav.imu.stream`: what phones do to the streams (offsets, low-pass, clumps, drop-outs).
- :mod:`~phonenav.imu.model`: the measurement model, :func:`simulate` and :func:`simulate_imu`.
"""

import importlib

#: Public name -> the module that defines it (imported on first use: a profile needs neither
#: numba nor scipy.signal, which the simulation modules import).
_EXPORTS = {
    **dict.fromkeys(['FRONTENDS', 'StreamArtefacts', 'butterworth', 'butterworth2', 'clump_stamps', 'dropout_windows', 'lowpass', 'lowpass_group_delay'], 'phonenav.imu.stream'),
    **dict.fromkeys(['deg_per_hr', 'deg_per_rthr', 'dps', 'dps_per_rthz', 'lsb', 'mg', 'mps_per_rthr', 'mrad', 'percent', 'ug', 'ug_per_rthz'], 'phonenav.sensors.datasheet'),
    **dict.fromkeys(['TrueErrors', 'draw_errors', 'gauss_markov', 'random_walk'], 'phonenav.imu.errors'),
    **dict.fromkeys(['CALIBRATION_KEYS', 'DEFAULT_PROFILE', 'MAX_TIMING_JITTER', 'PRESETS', 'SOURCES', 'SensorProfile', 'UNITS', 'preset'], 'phonenav.sensors.profiles'),
    **dict.fromkeys(['MIN_INTERVAL_FRACTION', 'RawStreams', 'SimTruth', 'Simulation', 'sample_times', 'simulate', 'simulate_imu'], 'phonenav.imu.model'),
}

__all__ = [
    "CALIBRATION_KEYS", "DEFAULT_PROFILE", "MAX_TIMING_JITTER", "MIN_INTERVAL_FRACTION", "PRESETS", "SOURCES", "UNITS", "RawStreams", "SensorProfile",
    "FRONTENDS", "SimTruth", "Simulation", "StreamArtefacts", "butterworth", "TrueErrors", "butterworth2", "clump_stamps", "deg_per_hr",
    "deg_per_rthr", "dps", "dps_per_rthz", "draw_errors", "dropout_windows", "gauss_markov", "lowpass",
    "lowpass_group_delay", "lsb", "mg", "mps_per_rthr", "mrad", "percent", "preset", "random_walk",
    "sample_times", "simulate", "simulate_imu", "ug", "ug_per_rthz",
]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'phonenav.imu' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
