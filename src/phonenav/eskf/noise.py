"""Noise of the error model from a sensor profile (densities, bias drive, initial bias sigma).

White-noise densities include the quantisation (``LSB^2/12`` per sample = density
``LSB^2/(12 fs)``). Bias errors: ``d db/dt = -db/tau + w_b`` (Gauss-Markov) or ``d db/dt = w_b``
(random walk); driving density ``q_b^2 = 2 sigma_inst^2 / tau + RRW^2``; initial variance
``sigma_turnon^2 + sigma_inst^2 + fixed^2``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: Floors of the densities (SI per sqrt(Hz)): keep P positive definite for an error-free profile.
ACCEL_WHITE_FLOOR = 1e-7
GYRO_WHITE_FLOOR = 1e-9
ACCEL_BIAS_DRIVE_FLOOR = 1e-9
GYRO_BIAS_DRIVE_FLOOR = 1e-11
ACCEL_BIAS_SIGMA_FLOOR = 1e-7
GYRO_BIAS_SIGMA_FLOOR = 1e-9
#: Correlation time of the motion for :func:`unmodelled_density`, s (one move).
MOVE_CORRELATION_S = 2.0


def profile_value(profile, name: str, default: float = 0.0):
    """``profile.name``, or ``default`` when the profile is None or lacks it.

    Args:
        profile: a :class:`phonenav.imu.SensorProfile` or None.
        name: attribute name.
        default: value when missing.
    """
    return getattr(profile, name, default) if profile is not None else default


def sample_rate(profile, which: str) -> float:
    """The profile's ``{which}_rate_hz`` (Hz), 100 when missing or 0.

    Args:
        profile: sensor profile or None.
        which: ``"accel"`` or ``"gyro"``.
    """
    return float(profile_value(profile, f"{which}_rate_hz", 100.0) or 100.0)


def white_density(profile, which: str) -> float:
    """White-noise density of ``which`` incl. quantisation, SI per sqrt(Hz).

    ``q^2 = density^2 + LSB^2 / (12 fs)``: rounding to the LSB adds a per-sample variance
    ``LSB^2/12``, i.e. a density ``LSB^2/(12 fs)`` for a white sequence at ``fs``.

    Args:
        profile: sensor profile or None (0).
        which: ``"accel"`` (m/s^2/sqrt(Hz)) or ``"gyro"`` (rad/s/sqrt(Hz)).
    """
    d = float(profile_value(profile, f"{which}_noise_density"))
    lsb = float(profile_value(profile, f"{which}_resolution"))
    return math.sqrt(d * d + lsb * lsb / (12.0 * sample_rate(profile, which)))


def bias_driving_density(profile, which: str) -> float:
    """Bias driving density ``sqrt(2 sigma_inst^2 / tau + RRW^2)`` (SI per sqrt(Hz)).

    Args:
        profile: sensor profile or None (0).
        which: ``"accel"`` or ``"gyro"``.
    """
    s = float(profile_value(profile, f"{which}_bias_instability"))
    tau = float(profile_value(profile, f"{which}_bias_tau", 100.0) or 100.0)
    rrw = float(profile_value(profile, f"{which}_rate_random_walk"))
    return math.sqrt(2.0 * s * s / tau + rrw * rrw)


def bias_initial_sigma(profile, which: str) -> float:
    """Initial bias 1-sigma: turn-on, instability and the (unknown to the filter) fixed part.

    Args:
        profile: sensor profile or None (0).
        which: ``"accel"`` or ``"gyro"``.
    """
    s0 = float(profile_value(profile, f"{which}_bias_sigma"))
    si = float(profile_value(profile, f"{which}_bias_instability"))
    fixed = np.asarray(profile_value(profile, f"{which}_bias_fixed", (0.0, 0.0, 0.0)), float)
    return math.sqrt(s0 * s0 + si * si + float(np.max(fixed**2)) if fixed.size else 0.0)


def unmodelled_density(profile, which: str) -> float:
    """Relative density for scale + misalignment errors, 1/sqrt(Hz).

    The error ``(dS + dM) f`` of a dynamic specific force ``f_dyn`` has variance per axis
    ``(sigma_s^2 + 2 sigma_m^2) |f_dyn|^2``. It is modelled as white noise of density
    ``sqrt(sigma_s^2 + 2 sigma_m^2) |f_dyn| sqrt(T_c)`` with ``T_c`` the correlation time of the
    motion (one move, ``T_c`` = :data:`MOVE_CORRELATION_S`): same variance of the velocity
    error accumulated over a move.

    Args:
        profile: sensor profile or None (0).
        which: ``"accel"`` or ``"gyro"``.
    """
    s = float(profile_value(profile, f"{which}_scale_sigma"))
    m = float(profile_value(profile, f"{which}_misalignment_sigma"))
    return math.sqrt(s * s + 2.0 * m * m) * math.sqrt(MOVE_CORRELATION_S)


class NoiseModel(NamedTuple):
    """The filter's noise numbers (SI), floors applied.

    Attributes:
        accel_white: accelerometer white density ``q_a``, m/s^2/sqrt(Hz).
        gyro_white: gyro white density ``q_g``, rad/s/sqrt(Hz).
        accel_bias_drive: accelerometer bias driving density, m/s^3/sqrt(Hz).
        gyro_bias_drive: gyro bias driving density, rad/s^2/sqrt(Hz).
        accel_bias_sigma: initial accelerometer bias 1-sigma, m/s^2.
        gyro_bias_sigma: initial gyro bias 1-sigma, rad/s.
        accel_bias_decay: ``1/tau`` of the accelerometer bias (0: random walk), 1/s.
        gyro_bias_decay: ``1/tau`` of the gyro bias (0: random walk), 1/s.
        unmodelled2: squared relative density of :func:`unmodelled_density` (0: off), 1/Hz.
    """

    accel_white: float
    gyro_white: float
    accel_bias_drive: float
    gyro_bias_drive: float
    accel_bias_sigma: float
    gyro_bias_sigma: float
    accel_bias_decay: float
    gyro_bias_decay: float
    unmodelled2: float


def noise_model(profile, gauss_markov: bool, unmodelled: bool) -> NoiseModel:
    """The :class:`NoiseModel` of ``profile``.

    Args:
        profile: sensor profile or None.
        gauss_markov: first-order Gauss-Markov biases (decay ``1/tau``) instead of random walks.
        unmodelled: cover scale/misalignment by acceleration-proportional white noise.
    """
    decay_a = 1.0 / float(profile_value(profile, "accel_bias_tau", 100.0)) if gauss_markov else 0.0
    decay_g = 1.0 / float(profile_value(profile, "gyro_bias_tau", 100.0)) if gauss_markov else 0.0
    return NoiseModel(
        accel_white=max(white_density(profile, "accel"), ACCEL_WHITE_FLOOR),
        gyro_white=max(white_density(profile, "gyro"), GYRO_WHITE_FLOOR),
        accel_bias_drive=max(bias_driving_density(profile, "accel"), ACCEL_BIAS_DRIVE_FLOOR),
        gyro_bias_drive=max(bias_driving_density(profile, "gyro"), GYRO_BIAS_DRIVE_FLOOR),
        accel_bias_sigma=max(bias_initial_sigma(profile, "accel"), ACCEL_BIAS_SIGMA_FLOOR),
        gyro_bias_sigma=max(bias_initial_sigma(profile, "gyro"), GYRO_BIAS_SIGMA_FLOOR),
        accel_bias_decay=decay_a,
        gyro_bias_decay=decay_g,
        unmodelled2=unmodelled_density(profile, "accel") ** 2 if unmodelled else 0.0,
    )
