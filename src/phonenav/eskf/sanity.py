"""A filter whose state stops being finite says why, in one line.

With an absurd sensor profile (``accel_bias_sigma = 1e300`` m/s^2, a gyro noise density of
1 rad/s/sqrt(Hz), ...) the covariance overflows or the linearisation breaks down, the state
becomes NaN and, left alone, a later step fails with an unrelated message. The forward pass
checks the nominal state, the covariance diagonal and the quaternion norm at every epoch and
stops at the first bad one; :class:`FilterDivergedError` then names the profile values outside
the ranges in :data:`PLAUSIBLE_MAX` (generous upper bounds for any MEMS phone or consumer IMU;
typical smartphone values are 10-100x smaller) or, when none is, points at the recording.
"""

from __future__ import annotations

import math

import numpy as np

from ..data import RecordingError
from ..units import G0

#: Generous upper bounds of the profile's noise numbers, SI, with their units. Typical phone
#: values (datasheets of BMI160/BMI270/LSM6DSx/ICM-4x6xx class parts): accel noise
#: 70-300 ug/sqrt(Hz), gyro noise 0.004-0.01 deg/s/sqrt(Hz), accel bias <= 150 mg uncalibrated,
#: gyro bias <= 1-3 deg/s.
PLAUSIBLE_MAX = {
    "accel_noise_density": (0.01 * G0, "(m/s^2)/sqrt(Hz)"),  # 10 mg/sqrt(Hz)
    "gyro_noise_density": (math.radians(1.0), "(rad/s)/sqrt(Hz)"),  # 1 deg/s/sqrt(Hz)
    "accel_bias_sigma": (0.5 * G0, "m/s^2"),
    "gyro_bias_sigma": (math.radians(30.0), "rad/s"),
    "accel_bias_instability": (0.5 * G0, "m/s^2"),
    "gyro_bias_instability": (math.radians(30.0), "rad/s"),
    "accel_rate_random_walk": (0.1 * G0, "(m/s^3)/sqrt(Hz)"),
    "gyro_rate_random_walk": (math.radians(10.0), "(rad/s^2)/sqrt(Hz)"),
    "accel_resolution": (0.1 * G0, "m/s^2"),
    "gyro_resolution": (math.radians(5.0), "rad/s"),
    "accel_scale_sigma": (0.5, "(fraction)"),
    "accel_misalignment_sigma": (0.5, "rad"),
}


class FilterDivergedError(RecordingError):
    """The filter state became non-finite; ``str()`` is one line naming the likely cause.

    A :class:`phonenav.data.RecordingError` (a ValueError): the CLI prints it and exits 2.
    """


def implausible_values(profile) -> list[str]:
    """``name = value unit (plausible <= max)`` for each profile value above :data:`PLAUSIBLE_MAX`.

    Args:
        profile: sensor profile or None.
    """
    out = []
    for name, (hi, unit) in PLAUSIBLE_MAX.items():
        v = getattr(profile, name, None) if profile is not None else None
        if v is None:
            continue
        v = float(v)
        if not math.isfinite(v) or v > hi:
            out.append(f"{name} = {v:.3g} {unit} (plausible <= {hi:.3g})")
    return out


def diverged(profile, t: float, stage: str) -> FilterDivergedError:
    """The error to raise when the state went non-finite at time ``t`` (s).

    Args:
        profile: the sensor profile the filter used.
        t: time of the first bad epoch, s.
        stage: ``"filter"`` or ``"smoother"``.
    """
    name = getattr(profile, "name", None) or "profile"
    bad = implausible_values(profile)
    if bad:
        why = "implausible sensor profile value" + ("s" if len(bad) > 1 else "") + ": " + "; ".join(bad)
    else:
        why = ("no profile value is outside its plausible range: check the recording's samples "
               "and time stamps")
    return FilterDivergedError(f"sensor profile {name!r}",
                               f"the {stage} state became non-finite at t = {t:.3f} s; {why}")


def finite_rows(x: np.ndarray) -> np.ndarray:
    """(E,) True where every entry of the row of ``x`` (E, ...) is finite.

    Args:
        x: per-epoch values.
    """
    return np.all(np.isfinite(x.reshape(x.shape[0], -1)), axis=1)
