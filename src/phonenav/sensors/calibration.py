"""Applying a sensor profile's calibration to a recording, and what a calibration typically leaves.

``f = T (f_meas - b_a)``, ``w = w_meas - b_g`` (SI, the phone's axes) with ``T``, ``b_a``, ``b_g``
from the profile's ``calibration`` (estimated by :mod:`phonenav.characterize.calibration`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..data import ImuData
from ..frames import GRAVITY_UNKNOWN_LATITUDE
from ..units import G0
from .profiles import SensorProfile


#: Floors of the residual sigmas a calibrated profile keeps (1 sigma): what one session cannot
#: see - turn-on bias repeatability between power cycles (~1 mg for phone IMUs, assumed) and the
#: scale/misalignment drift with temperature and ageing (assumed 0.05 %, 0.5 mrad).
RESIDUAL_FLOORS = {"accel_bias_sigma": 1e-3 * G0, "accel_scale_sigma": 5e-4, "accel_misalignment_sigma": 5e-4}

OFFSET_SESSION_SIGMA_S = 0.002
"""1-sigma (s) by which a phone's accelerometer-gyro time offset may differ between the calibration
recording and a later one (another app, rate or filter setting moves it): the floor of the offset
sigma a calibrated profile carries. An assumption: no survey of phones' session-to-session offset
was found."""


def calibrated_counterpart(profile: SensorProfile) -> SensorProfile:
    """The sigmas a 12-pose ``phonenav calibrate`` typically leaves on ``profile``'s phone.

    Accelerometer bias, scale and misalignment at :data:`RESIDUAL_FLOORS`, the scale with the 0.27 %
    of unknown local gravity added (latitude not given); the time offset known to
    :data:`OFFSET_SESSION_SIGMA_S`; the gyro's scale and misalignment and the lever arm as they are
    (rests cannot observe them). For the "what calibrating would gain" line of ``measure``.

    Args:
        profile: the profile used (uncalibrated).
    """
    g, g_sigma = GRAVITY_UNKNOWN_LATITUDE
    upd: dict[str, Any] = {
        "accel_bias_sigma": min(profile.accel_bias_sigma, RESIDUAL_FLOORS["accel_bias_sigma"]),
        "accel_scale_sigma": min(profile.accel_scale_sigma, math.hypot(RESIDUAL_FLOORS["accel_scale_sigma"], g_sigma / g)),
        "accel_misalignment_sigma": min(profile.accel_misalignment_sigma, RESIDUAL_FLOORS["accel_misalignment_sigma"]),
        "accel_gyro_offset_sigma": min(profile.accel_gyro_offset_sigma, OFFSET_SESSION_SIGMA_S),
    }
    return dataclasses.replace(profile, name=f"{profile.name}-calibrated (typical)", **upd)


def apply_calibration(imu: ImuData, profile: SensorProfile) -> ImuData:
    """The recording corrected by the profile's calibration: ``f = T (f_meas - b_a)``, ``w = w_meas - b_g``.

    A profile without ``calibration`` (an uncalibrated phone) returns ``imu`` itself: its sigmas
    then have to cover the errors (``uncalibrated-phone``). Raw streams and simulation truth in
    ``meta`` are dropped from the copy (they describe the uncorrected data).

    Args:
        imu: the recording, in the phone's own axes and SI units.
        profile: the sensor profile (``calibration`` as written by :meth:`Calibration.to_profile`).
    """
    c = getattr(profile, "calibration", None)
    if not c:
        return imu
    T = np.asarray(c["accel_matrix"], float)
    f = (imu.accel - np.asarray(c["accel_bias"], float)) @ T.T
    w = imu.gyro - np.asarray(c["gyro_bias"], float)
    meta = {k: v for k, v in imu.meta.items() if k != "streams"}
    meta["notes"] = list(meta.get("notes", [])) + [
        f"calibration of profile '{profile.name}' applied ({c.get('model', '?')} accelerometer model, "
        f"{c.get('n_poses', '?')} poses, against g = {float(c['g']):.5f} m/s^2)"]
    return dataclasses.replace(imu, accel=f, gyro=w, meta=meta)
