"""Sensor error models and presets: :class:`Truth` -> :class:`ImuData`.

(Interface stub: the simulator and presets are being written; the `SensorProfile` fields are final.)

All fields are SI, continuous-time where that applies:
noise densities in (m/s^2)/sqrt(Hz) and (rad/s)/sqrt(Hz) (one-sided; a white sequence sampled
at ``fs`` has per-sample sigma ``density * sqrt(fs)``), biases in m/s^2 and rad/s, bias
instability as the 1-sigma of a first-order Gauss-Markov process with correlation time ``tau``,
rate random walk in (m/s^3)/sqrt(Hz) and (rad/s^2)/sqrt(Hz).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class SensorProfile:
    """A sensor's error model in SI units. ``sources`` tells, per field, where the number came from
    ('datasheet', 'measured', 'default', 'seed')."""

    name: str = "custom"
    accel_noise_density: float = 0.0  # (m/s^2)/sqrt(Hz)
    gyro_noise_density: float = 0.0  # (rad/s)/sqrt(Hz)
    accel_bias_sigma: float = 0.0  # m/s^2, turn-on bias 1-sigma per axis
    gyro_bias_sigma: float = 0.0  # rad/s
    accel_bias_instability: float = 0.0  # m/s^2, Gauss-Markov 1-sigma
    gyro_bias_instability: float = 0.0  # rad/s
    accel_bias_tau: float = 100.0  # s, Gauss-Markov correlation time
    gyro_bias_tau: float = 100.0  # s
    accel_rate_random_walk: float = 0.0  # (m/s^3)/sqrt(Hz)
    gyro_rate_random_walk: float = 0.0  # (rad/s^2)/sqrt(Hz)
    accel_scale_sigma: float = 0.0  # dimensionless, 1-sigma per axis
    gyro_scale_sigma: float = 0.0
    accel_misalignment_sigma: float = 0.0  # rad, 1-sigma per off-diagonal element
    gyro_misalignment_sigma: float = 0.0
    accel_resolution: float = 0.0  # m/s^2 per LSB (0: no quantisation)
    gyro_resolution: float = 0.0  # rad/s per LSB
    accel_rate_hz: float = 100.0
    gyro_rate_hz: float = 100.0
    timing_jitter: float = 0.0  # 1-sigma of the sample interval, as a fraction of it
    accel_bias_temp_coeff: float = 0.0  # (m/s^2)/K, 1-sigma per axis
    gyro_bias_temp_coeff: float = 0.0  # (rad/s)/K
    accel_scale_temp_coeff: float = 0.0  # 1/K
    gyro_scale_temp_coeff: float = 0.0
    sources: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
