"""Stance detection: the adaptive threshold, the statistics, and stances of simulated walks."""

import numpy as np
import pytest

from phonenav.data import ImuData, RecordingError
from phonenav.stance import StanceConfig, detect_stances, otsu_split, statistic
from phonenav.track import track
from phonenav.walk import simulate_walk


def test_otsu_split_lies_between_two_modes():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(0.0, 0.3, 4000), rng.normal(4.0, 0.3, 2000)])
    split, lo, hi = otsu_split(x)
    assert 1.0 < split < 3.0
    assert lo == pytest.approx(0.0, abs=0.05) and hi == pytest.approx(4.0, abs=0.05)


def test_rate_energy_statistic_matches_a_direct_window_mean():
    rng = np.random.default_rng(1)
    n = 200
    imu = ImuData(np.arange(n) / 100.0, rng.normal(size=(n, 3)) + [0, 0, 9.81], rng.normal(size=(n, 3)),
                  meta={"source": "test"})
    T = statistic(imu, "are", window_s=0.05)  # 5 samples, centred: k-2 .. k+2
    k = 50
    assert T[k] == pytest.approx(np.mean((imu.gyro[k - 2:k + 3] ** 2).sum(1)))
    shoe = statistic(imu, "shoe", window_s=0.05, g=9.81)
    f = imu.accel[k - 2:k + 3]
    u = f.mean(0) / np.linalg.norm(f.mean(0))
    direct = np.mean(((f - 9.81 * u) ** 2).sum(1) / 0.01**2 + (imu.gyro[k - 2:k + 3] ** 2).sum(1) / np.radians(0.1) ** 2)
    assert shoe[k] == pytest.approx(direct, rel=1e-9)


@pytest.mark.parametrize("rate", [100.0, 400.0])
def test_every_simulated_stance_found_within_30_ms(rate):
    worst = 0.0
    for seed in range(4):
        truth, imu = simulate_walk(seed, n_strides=6, rate_hz=rate)
        stances, st = detect_stances(imu)
        got = np.array([[s.t_start, s.t_end] for s in stances])
        assert len(got) == len(truth.rests), f"seed {seed}: {len(got)} stances for {len(truth.rests)}"
        err = np.abs(got - truth.rests)
        err[0, 0] = 0.0  # the recording's start
        worst = max(worst, float(err.max()))
        assert st.separation > 1.5
    assert worst <= 0.030


def test_still_phone_and_car_ride_are_refused():
    rng = np.random.default_rng(2)
    n = 3000
    t = np.arange(n) / 100.0
    still = ImuData(t, rng.normal(0, 0.01, (n, 3)) + [0, 0, 9.81], rng.normal(0, 0.001, (n, 3)),
                    meta={"source": "still.csv"})
    with pytest.raises(RecordingError, match="not a walk"):
        track(still, "foot")
    # a car: engine and road vibration all the time, never a quiet stance
    vib = np.cumsum(rng.normal(0, 0.3, (n, 3)), axis=0)
    vib -= np.convolve(vib[:, 0], np.ones(25) / 25, "same")[:, None]
    car = ImuData(t, 0.5 * rng.normal(size=(n, 3)) + [0, 0, 9.81], 0.2 * rng.normal(size=(n, 3)),
                  meta={"source": "car.csv"})
    with pytest.raises(RecordingError, match="not a walk"):
        track(car, "foot")
