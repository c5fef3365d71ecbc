"""Sensor characterisation of a phone lying still, and multi-position calibration (seed ch. 8).

Static analysis (one recording, phone at rest):

- what was detected is left out first (:mod:`.clean`): spike samples replaced by the running
  median, each sensor's record split at its bias steps, disturbed seconds cut; the estimates below
  run per piece (means) or pooled over the pieces (Allan deviation), and the same estimates of the
  record as it is are kept beside them;
- bias = mean of each axis, with an honest standard error (batch means and the Allan deviation
  at the longest usable averaging time; the larger is reported, never ``sigma / sqrt(N)`` alone);
- overlapping Allan deviation (allantools, octave-spaced ``tau``) with confidence intervals from
  Greenhall's equivalent degrees of freedom;
- noise terms read from it (IEEE Std 952/1431 conventions, per axis, ``y`` = rate or specific
  force): white noise ``N`` from the ``-1/2`` slope, ``sigma(tau) = N / sqrt(tau)`` (N = value at
  tau = 1 s; ARW / VRW, units ``[y]/sqrt(Hz)``); bias instability ``B = min sigma / 0.664``
  (flat part, ``0.664 = sqrt(2 ln 2 / pi)``); rate random walk ``K`` from the ``+1/2`` slope,
  ``sigma(tau) = K sqrt(tau / 3)`` (units ``[y]/s/sqrt(Hz)``). A first-order Gauss-Markov
  process (1-sigma ``s``, correlation time ``T``) is also fitted to the whole curve, because
  that is the form the filter and :class:`~phonenav.imu.SensorProfile` use;
- the seed's experiment: integrals of the resting signal over many windows, whose spread grows
  as ``N sqrt(t)`` (random-walk law);
- bias against temperature (least squares, per axis, with an autocorrelation-corrected sigma).

Calibration: from rests in >= 6 orientations, ``f_true = T (f_meas - b)`` with ``T`` upper
triangular (scale on the diagonal, misalignment above it) fitted so that ``|f_true| = g``.

Conventions as in :mod:`phonenav.frames` (SI, ``f = a - g``, lying still screen up reads
``[0, 0, +g]``). No file IO, no plotting here.

Modules: :mod:`.allan` (Allan deviation, pooled over pieces, noise terms), :mod:`.stillness`
(means, motion check, spikes and steps, integrated spread), :mod:`.clean` (what is left out,
:class:`CharacterizeConfig`), :mod:`.temperature`, :mod:`.static` (:func:`characterize`),
:mod:`.result` (:class:`Characterization`: JSON with units in its keys, datasheet units, the
profile), :mod:`.calibration` (multi-position calibration; applying one is
:func:`phonenav.sensors.apply_calibration`, re-exported here).
"""

from __future__ import annotations

import importlib

#: Public name -> the module that defines it (imported on first use: allantools and scipy load only
#: when the Allan deviation is asked for, not when a measurement needs a calibrated counterpart).
_EXPORTS = {
    **dict.fromkeys(['G0'], 'phonenav.units'),
    **dict.fromkeys(['AllanResult', 'BI_FACTOR', 'GM_PEAK', 'GM_PEAK_X', 'NoiseFit', 'allan_deviation', 'allan_deviation_pieces', 'allan_fit', 'gm_adev', 'model_adev', 'octave_taus'], 'phonenav.characterize.allan'),
    **dict.fromkeys(['Calibration', 'StaticSegment', 'calibrate_multiposition', 'find_static_segments', 'group_poses'], 'phonenav.characterize.calibration'),
    **dict.fromkeys(['OFFSET_SESSION_SIGMA_S', 'RESIDUAL_FLOORS', 'apply_calibration', 'calibrated_counterpart'], 'phonenav.sensors.calibration'),
    **dict.fromkeys(['CharacterizeConfig', 'Cleaning', 'clean_record', 'locate_step'], 'phonenav.characterize.clean'),
    **dict.fromkeys(['CleaningSummary', 'Piece'], 'phonenav.characterize.result'),
    **dict.fromkeys(['AXES', 'Characterization', 'DEG', 'SensorStats', 'characterize'], 'phonenav.characterize.static'),
    **dict.fromkeys(['check_static', 'disturbed_samples', 'find_spikes', 'find_steps', 'integrated_spread', 'predicted_spread', 'standard_error_of_mean', 'trim_handling', 'window_stats'], 'phonenav.characterize.stillness'),
    **dict.fromkeys(['TemperatureFit', 'temperature_regression'], 'phonenav.characterize.temperature'),
}

__all__ = [
    "AXES", "BI_FACTOR", "CharacterizeConfig", "Cleaning", "CleaningSummary", "Piece", "allan_deviation_pieces",
    "clean_record", "disturbed_samples", "locate_step", "OFFSET_SESSION_SIGMA_S", "RESIDUAL_FLOORS", "calibrated_counterpart", "apply_calibration", "DEG", "G0", "GM_PEAK", "GM_PEAK_X", "AllanResult", "Calibration", "Characterization",
    "NoiseFit", "SensorStats", "StaticSegment", "TemperatureFit", "allan_deviation", "allan_fit",
    "calibrate_multiposition", "characterize", "check_static", "find_spikes", "find_steps", "find_static_segments", "gm_adev", "group_poses",
    "integrated_spread", "model_adev", "octave_taus", "predicted_spread", "standard_error_of_mean",
    "temperature_regression", "trim_handling", "window_stats",
]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'phonenav.characterize' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
