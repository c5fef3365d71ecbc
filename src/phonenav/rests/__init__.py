"""Rest (zero-velocity) detection and everything about rests.

:func:`find_rests` is the one call: it estimates the noise once, detects the rests
(:mod:`.detector`: gyro-compensated GLRT, local-reference test, velocity check, boundary
refinement), retries without the velocity check when the rests do not fit the protocol, merges
rests split by jolts, gives the intervals a zero-velocity update may use, and returns a typed
:class:`RestResult` with its notices. The parts:

- :mod:`.config`: :class:`RestConfig`, :class:`Rest`;
- :mod:`.noise`: noise levels from a profile or the data, adapting a profile to the data;
- :mod:`.detector`: the tests (:func:`detect_rests`, :func:`rest_statistic`);
- :mod:`.post`: jolt grouping, ZUPT intervals (:func:`refine_rests`, :func:`trim_rests`);
- :mod:`.result`: :func:`find_rests`, :class:`RestResult`;
- :mod:`.report`: counts and problems for messages.
"""

from ._windows import _csum, _moving_sum, _window_bounds
from .config import Rest, RestConfig
from .detector import RestStatistic, detect_rests, gyro_compensated_accel, rest_statistic, rests_of
from .noise import (MAX_ACCEL_DENSITY, MAX_GYRO_DENSITY, NoiseLevels, adapt_profile,
                    estimate_noise, noise_from_data, noise_from_profile)
from .post import group_jolts, refine_rests, trim_rests
from .report import RestSummary, rest_problems, summarize
from .result import Impact, Jolt, RejectedRest, RestResult, ZuptWindow, count_fits, find_rests

__all__ = [
    "Impact", "Jolt", "MAX_ACCEL_DENSITY", "MAX_GYRO_DENSITY",
    "NoiseLevels", "RejectedRest", "Rest", "RestConfig",
    "RestResult", "RestStatistic", "RestSummary", "adapt_profile", "count_fits", "detect_rests",
    "estimate_noise", "find_rests", "group_jolts", "gyro_compensated_accel", "noise_from_data",
    "noise_from_profile", "refine_rests", "rest_problems", "rest_statistic", "rests_of", "summarize",
    "trim_rests", "ZuptWindow",
]
