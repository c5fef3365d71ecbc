"""Test-suite settings: property tests draw from a fixed seed so every run is the same run."""

import os

import matplotlib

matplotlib.use("Agg")

from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile(
    "phonenav",
    derandomize=True,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "phonenav"))


def static_phone_imu(n, rng, rate_hz=100.0, accel_sigma=0.0, gyro_sigma=0.0, accel_bias=(0.0, 0.0, 0.0),
                     gyro_bias=(0.0, 0.0, 0.0), g=9.81, temperature=None, accel_x_temp_coeff=0.0, source="test"):
    """A phone lying flat, screen up: ``f = [0, 0, g] + b_a + s_a n``, ``w = b_g + s_g n`` (white, per sample).

    ``n`` samples at ``rate_hz``; ``accel_sigma``/``gyro_sigma`` per-sample 1-sigma (m/s^2, rad/s);
    ``temperature`` (n,) deg C adds ``accel_x_temp_coeff * (T - 25)`` to f_x. The accelerometer
    noise is drawn before the gyro's, from ``rng``.
    """
    import numpy as np

    from phonenav.data import ImuData

    t = np.arange(n) / rate_hz
    a = np.array([0.0, 0.0, g]) + np.asarray(accel_bias, float) + accel_sigma * rng.standard_normal((n, 3))
    if temperature is not None:
        a[:, 0] += accel_x_temp_coeff * (np.asarray(temperature) - 25.0)
    w = np.asarray(gyro_bias, float) + gyro_sigma * rng.standard_normal((n, 3))
    return ImuData(t, a, w, temperature, {"source": source})


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def static_phone():
    """The factory :func:`static_phone_imu` (a still phone with white noise and biases)."""
    return static_phone_imu
