"""Tests of the IMU error model, presets and profile (de)serialisation.

Statistical tolerances are 5 standard errors of the estimator (stated per test), so a correct
model fails with probability < 1e-6 per check; the seeds are fixed, so the tests are deterministic.
"""

from __future__ import annotations

import dataclasses
import json
import math

import allantools
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phonenav import imu
from phonenav.frames import euler_to_dcm, so3_exp
from phonenav.imu import (
    PRESETS, SOURCES, UNITS, SensorProfile, deg_per_hr, deg_per_rthr, dps, dps_per_rthz, draw_errors,
    gauss_markov, lsb, mg, mps_per_rthr, mrad, percent, preset, random_walk, sample_times,
    simulate, simulate_imu, ug, ug_per_rthz,
)
from phonenav.motion import Truth

G = 9.81
K_SIGMA = 5.0


class Rotating:
    """Phone at a fixed point turning at constant body rate: ``R(t) = R0 exp(S(w t))``, ``a = 0``."""

    def __init__(self, duration, R0=np.eye(3), w=(0.0, 0.0, 0.0)):
        self.duration = float(duration)
        self.R0 = np.asarray(R0, float)
        self.w = np.asarray(w, float)

    def sample(self, t):
        t = np.asarray(t, float)
        n = t.size
        R = self.R0 @ so3_exp(self.w[None, :] * t[:, None])
        z = np.zeros((n, 3))
        return Truth(t, z, z.copy(), z.copy(), R, np.tile(self.w, (n, 1)))


R_TILT = euler_to_dcm(np.array([0.3, -0.5, 1.0]))


def f_static(R, g=G):
    """Independent specific force of a phone at rest: ``R^T [0, 0, g]``."""
    return np.einsum("...ji,j->...i", R, np.array([0.0, 0.0, g]))


def single_clock(profile, **kw):
    return dataclasses.replace(profile, timing_jitter=0.0, gyro_time_offset=0.0, **kw)


# --------------------------------------------------------------------------- unit helpers


def test_unit_helpers_give_the_stated_factors():
    assert ug_per_rthz(150) == pytest.approx(1.4715e-3, rel=1e-12)
    assert ug(1) == pytest.approx(9.81e-6, rel=1e-12)
    assert mg(5) == pytest.approx(0.04905, rel=1e-12)
    assert mps_per_rthr(0.06) == pytest.approx(1e-3, rel=1e-12)
    assert dps(180.0) == pytest.approx(math.pi, rel=1e-12)
    assert dps_per_rthz(0.007) == pytest.approx(0.007 * math.pi / 180, rel=1e-12)
    assert deg_per_rthr(60.0) == pytest.approx(math.pi / 180, rel=1e-12)
    assert deg_per_hr(3600.0) == pytest.approx(math.pi / 180, rel=1e-12)
    assert percent(0.2) == pytest.approx(2e-3, rel=1e-12)
    assert mrad(1.0) == pytest.approx(1e-3, rel=1e-12)
    assert lsb(8 * G, 16) == pytest.approx(16 * G / 65536, rel=1e-12)
    np.testing.assert_allclose(dps(np.array([90.0, -45.0])), [math.pi / 2, -math.pi / 4], rtol=1e-12)
    # 1 deg/sqrt(h) of ARW gives adev(1 s) = 1/60 deg/s
    assert deg_per_rthr(1.0) == pytest.approx(dps(1.0 / 60.0), rel=1e-12)


# --------------------------------------------------------------------------- white noise


@pytest.mark.parametrize("fs", [100.0, 400.0])
def test_white_noise_per_sample_sigma_is_density_times_sqrt_fs(fs):
    prof = single_clock(preset("smartphone").only("white_noise"), accel_rate_hz=fs, gyro_rate_hz=fs,
                        output_rate_hz=fs)
    sim = simulate(Rotating(250.0, R_TILT), prof, np.random.default_rng(1))
    data = sim.imu
    n = len(data)
    assert n == int(250 * fs) + 1
    np.testing.assert_array_equal(data.t, sim.truth.streams.t_accel)  # no resampling
    sa = prof.accel_noise_density * math.sqrt(fs)
    sg = prof.gyro_noise_density * math.sqrt(fs)
    # sample std of n iid normals: relative standard error 1/sqrt(2 (n - 1))
    tol = K_SIGMA / math.sqrt(2 * (n - 1))
    np.testing.assert_allclose((data.accel - f_static(R_TILT)).std(axis=0, ddof=1), sa, rtol=tol)
    np.testing.assert_allclose(data.gyro.std(axis=0, ddof=1), sg, rtol=tol)


def test_allan_deviation_at_one_second_equals_the_density():
    fs = 100.0
    prof = single_clock(preset("smartphone").only("white_noise"))
    data = simulate_imu(Rotating(3600.0), prof, np.random.default_rng(2))
    n = len(data)
    m = int(fs)  # tau = 1 s
    edf = allantools.edf_greenhall(alpha=0, d=2, m=m, N=n, overlapping=True, modified=False)
    tol = K_SIGMA * math.sqrt(1.0 / (2.0 * edf))  # chi^2_edf: relative SE of a deviation
    assert tol < 0.05
    for y, density in ((data.accel, prof.accel_noise_density), (data.gyro, prof.gyro_noise_density)):
        for k in range(3):
            taus, adev, _, _ = allantools.oadev(y[:, k], rate=fs, data_type="freq", taus=[1.0])
            assert taus[0] == pytest.approx(1.0)
            assert adev[0] == pytest.approx(density / math.sqrt(1.0), rel=tol)


# --------------------------------------------------------------------------- biases


def test_mean_of_static_record_recovers_the_bias():
    prof = single_clock(preset("smartphone").only("white_noise", "bias"))
    sim = simulate(Rotating(120.0, R_TILT), prof, np.random.default_rng(3))
    data, e = sim.imu, sim.truth.errors
    n = len(data)
    assert np.all(np.abs(e.accel_bias) > 0) and np.all(np.abs(e.gyro_bias) > 0)
    se_a = prof.accel_noise_density * math.sqrt(100.0) / math.sqrt(n)
    se_g = prof.gyro_noise_density * math.sqrt(100.0) / math.sqrt(n)
    np.testing.assert_allclose((data.accel - f_static(R_TILT)).mean(axis=0), e.accel_bias, atol=K_SIGMA * se_a)
    np.testing.assert_allclose(data.gyro.mean(axis=0), e.gyro_bias, atol=K_SIGMA * se_g)
    # the bias is well resolved: SE is far below the bias sigma
    assert K_SIGMA * se_a < 0.05 * prof.accel_bias_sigma


def test_turn_on_errors_have_the_profile_sigmas():
    prof = preset("smartphone")
    rng = np.random.default_rng(4)
    draws = [draw_errors(prof, rng) for _ in range(400)]
    ba = np.concatenate([d.accel_bias for d in draws])
    bg = np.concatenate([d.gyro_bias for d in draws])
    sa = np.concatenate([d.accel_scale for d in draws])
    Ma = np.stack([d.accel_misalignment for d in draws])
    off = Ma[:, ~np.eye(3, dtype=bool)].ravel()
    assert np.all(np.diagonal(Ma, axis1=1, axis2=2) == 0)
    for x, sigma in ((ba, prof.accel_bias_sigma), (bg, prof.gyro_bias_sigma), (sa, prof.accel_scale_sigma),
                     (off, prof.accel_misalignment_sigma)):
        tol = K_SIGMA / math.sqrt(2 * x.size)  # relative SE of an rms of x.size zero-mean normals
        assert np.sqrt(np.mean(x**2)) == pytest.approx(sigma, rel=tol)


def test_switching_a_source_off_leaves_the_others_realisation_unchanged():
    full = preset("smartphone")
    e1 = simulate(Rotating(5.0), full, np.random.default_rng(5)).truth.errors
    e2 = simulate(Rotating(5.0), full.only("bias"), np.random.default_rng(5)).truth.errors
    np.testing.assert_array_equal(e1.accel_bias, e2.accel_bias)
    np.testing.assert_array_equal(e1.gyro_bias, e2.gyro_bias)
    assert np.all(e2.accel_scale == 0)


def test_errors_argument_reuses_the_same_sensor():
    prof = single_clock(preset("smartphone").only("white_noise", "bias", "scale_misalignment"))
    s1 = simulate(Rotating(5.0), prof, np.random.default_rng(6))
    s2 = simulate(Rotating(5.0), prof, np.random.default_rng(7), errors=s1.truth.errors.static())
    d1, d2 = s1.imu, s2.imu
    e1, e2 = s1.truth.errors, s2.truth.errors
    np.testing.assert_array_equal(e1.accel_bias, e2.accel_bias)
    np.testing.assert_array_equal(e1.gyro_misalignment, e2.gyro_misalignment)
    assert not np.allclose(d1.accel, d2.accel)  # fresh noise


# --------------------------------------------------------------------------- deterministic errors


def test_scale_factor_and_misalignment_applied_exactly():
    prof = SensorProfile(accel_scale_sigma=0.01, gyro_scale_sigma=0.02, accel_misalignment_sigma=0.01,
                         gyro_misalignment_sigma=0.005)
    w = np.array([0.4, -0.3, 0.7])
    mot = Rotating(3.0, R_TILT, w)
    sim = simulate(mot, prof, np.random.default_rng(8))
    data, e = sim.imu, sim.truth.errors
    s, M = e.accel_scale, e.accel_misalignment
    Ta = np.array([[1 + s[0], M[0, 1], M[0, 2]], [M[1, 0], 1 + s[1], M[1, 2]], [M[2, 0], M[2, 1], 1 + s[2]]])
    R = np.stack([R_TILT @ so3_exp(w * t) for t in data.t])
    np.testing.assert_allclose(data.accel, f_static(R) @ Ta.T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(data.gyro, np.tile(e.gyro_matrix() @ w, (len(data), 1)), rtol=0, atol=1e-15)
    assert np.abs(Ta - np.eye(3)).max() > 1e-3  # the errors are not negligible


def test_temperature_dependence_of_bias_and_scale():
    prof = SensorProfile(accel_bias_temp_coeff=mg(1.0), gyro_bias_temp_coeff=dps(0.05),
                         accel_scale_temp_coeff=1e-3, gyro_scale_temp_coeff=2e-3, temperature_ref=20.0)
    w = np.array([0.1, 0.2, -0.3])

    def T(t):
        return 20.0 + 2.0 * np.sin(0.5 * t) + 0.3 * t

    sim = simulate(Rotating(10.0, R_TILT, w), prof, np.random.default_rng(9), temperature=T)
    data, e = sim.imu, sim.truth.errors
    np.testing.assert_allclose(data.temperature, T(data.t), rtol=0, atol=1e-12)
    dT = T(data.t)[:, None] - 20.0
    R = np.stack([R_TILT @ so3_exp(w * t) for t in data.t])
    f = f_static(R)
    np.testing.assert_allclose(data.accel, f * (1 + e.accel_scale_temp_coeff * dT) + e.accel_bias_temp_coeff * dT,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(data.gyro, w * (1 + e.gyro_scale_temp_coeff * dT) + e.gyro_bias_temp_coeff * dT,
                               rtol=0, atol=1e-15)
    # the bias series records the temperature term
    np.testing.assert_allclose(e.accel_bias_series, e.accel_bias_temp_coeff * dT, atol=1e-15)


def test_temperature_forms_and_none():
    prof = preset("ideal")
    d0 = simulate_imu(Rotating(2.0), prof, 0)
    assert d0.temperature is None
    d1 = simulate_imu(Rotating(2.0), prof, 0, temperature=31.5)
    np.testing.assert_array_equal(d1.temperature, 31.5)
    d2 = simulate_imu(Rotating(2.0), prof, 0, temperature=np.array([20.0, 30.0]))  # spread over [0, 2 s]
    np.testing.assert_allclose(d2.temperature, 20.0 + 5.0 * d2.t, atol=1e-12)
    d3 = simulate_imu(Rotating(2.0), prof, 0, temperature=(np.array([0.0, 4.0]), np.array([10.0, 14.0])))
    np.testing.assert_allclose(d3.temperature, 10.0 + d3.t, atol=1e-12)
    with pytest.raises(ValueError, match="temperature"):
        simulate_imu(Rotating(2.0), prof, 0, temperature=np.zeros((3, 3)))


# --------------------------------------------------------------------------- Gauss-Markov, random walk


def test_gauss_markov_variance_and_autocorrelation():
    sigma, tau, dt, n = 2.0, 0.05, 0.01, 1_000_000
    phi = math.exp(-dt / tau)
    x = gauss_markov(np.arange(n) * dt, sigma, tau, np.random.default_rng(10), dim=3)
    # AR(1) with coefficient phi: var(sample variance) = (2 sigma^4 / n) (1 + phi^2) / (1 - phi^2)
    tol_var = K_SIGMA * math.sqrt(2.0 / n * (1 + phi**2) / (1 - phi**2))
    for k in range(3):
        xk = x[:, k]
        assert np.mean(xk**2) == pytest.approx(sigma**2, rel=tol_var)
        for lag in (1, 5, 15):
            r = np.mean(xk[lag:] * xk[:-lag]) / np.mean(xk**2)
            # Bartlett: var(r_lag) = [(1 + phi^2)(1 - phi^(2 lag)) / (1 - phi^2) - 2 lag phi^(2 lag)] / n
            var_r = ((1 + phi**2) * (1 - phi ** (2 * lag)) / (1 - phi**2) - 2 * lag * phi ** (2 * lag)) / n
            assert r == pytest.approx(phi**lag, abs=K_SIGMA * math.sqrt(var_r))
    assert tol_var < 0.02


def test_gauss_markov_exact_on_uneven_times_and_started_stationary():
    sigma, tau = 1.0, 0.3
    rng = np.random.default_rng(11)
    t = np.array([0.0, 0.1, 0.5])  # uneven steps
    x = np.stack([gauss_markov(t, sigma, tau, rng, dim=1)[:, 0] for _ in range(20000)])
    n = x.shape[0]
    # stationary: var x(t_k) = sigma^2; E[x(t_i) x(t_j)] = sigma^2 exp(-|t_i - t_j| / tau)
    for i in range(3):
        assert np.mean(x[:, i] ** 2) == pytest.approx(sigma**2, rel=K_SIGMA * math.sqrt(2 / n))
    for i, j in ((0, 1), (1, 2), (0, 2)):
        rho = math.exp(-(t[j] - t[i]) / tau)
        c = np.mean(x[:, i] * x[:, j])
        assert c == pytest.approx(rho, abs=K_SIGMA * math.sqrt((1 + rho**2) / n))


def test_random_walk_variance_grows_linearly():
    k = 0.2
    t = np.linspace(0.0, 10.0, 101)
    x = random_walk(t, k, np.random.default_rng(12), dim=4000)
    assert np.all(x[0] == 0)
    for idx in (25, 100):
        v = np.mean(x[idx] ** 2)
        assert v == pytest.approx(k**2 * t[idx], rel=K_SIGMA * math.sqrt(2 / 4000))


def test_bias_series_holds_the_drifting_bias_and_endpoints():
    prof = single_clock(dataclasses.replace(preset("smartphone"), accel_rate_random_walk=1e-3,
                                            gyro_rate_random_walk=1e-4)
                        .only("bias", "bias_instability", "rate_random_walk"))
    sim = simulate(Rotating(20.0, R_TILT), prof, np.random.default_rng(13))
    data, e = sim.imu, sim.truth.errors
    np.testing.assert_allclose(data.accel - f_static(R_TILT), e.accel_bias_series, atol=1e-12)
    np.testing.assert_allclose(data.gyro, e.gyro_bias_series, atol=1e-15)
    np.testing.assert_allclose(e.accel_bias_series[0], e.accel_bias + e.accel_gm_start, atol=1e-15)
    np.testing.assert_allclose(e.accel_bias_series[-1], e.accel_bias + e.accel_gm_end + e.accel_rrw_end, atol=1e-15)
    np.testing.assert_allclose(e.gyro_bias_series[-1], e.gyro_bias + e.gyro_gm_end + e.gyro_rrw_end, atol=1e-15)
    assert np.all(e.accel_rrw_end != 0) and np.all(e.gyro_gm_end != e.gyro_gm_start)


# --------------------------------------------------------------------------- quantisation, saturation


def test_quantisation_step_is_the_lsb():
    prof = single_clock(preset("smartphone").only("quantisation"))
    w = np.array([0.9, -1.3, 0.6])
    data = simulate_imu(Rotating(100.0, R_TILT, w), prof, np.random.default_rng(14))
    q = prof.accel_resolution
    assert q == pytest.approx(16 * G / 2**16)
    codes = data.accel / q
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)
    steps = np.diff(np.unique(np.round(codes[:, 0])))
    assert steps.min() == 1.0
    R = np.stack([R_TILT @ so3_exp(w * t) for t in data.t])
    err = data.accel - f_static(R)
    assert np.abs(err).max() <= q / 2 + 1e-12
    # a signal sweeping many LSB per sample gives a ~uniform error of std q/sqrt(12); tolerance 3 %
    # (iid uniform over 3e4 samples would have 5-sigma relative error 0.7 %; the rest covers the
    # deterministic input)
    assert err.std() == pytest.approx(q / math.sqrt(12), rel=0.03)
    gcodes = data.gyro / prof.gyro_resolution
    np.testing.assert_allclose(gcodes, np.round(gcodes), atol=1e-9)


def test_saturation_clips_at_full_scale():
    prof = single_clock(preset("smartphone").only("saturation"))
    w = np.array([0.5, 0.0, dps(2500.0)])  # z beyond +-2000 deg/s
    data = simulate_imu(Rotating(1.0, np.eye(3), w), prof, 0)
    np.testing.assert_array_equal(data.gyro[:, 2], prof.gyro_full_scale)
    np.testing.assert_allclose(data.gyro[:, 0], 0.5, rtol=0, atol=0)
    assert np.abs(data.accel).max() <= prof.accel_full_scale


# --------------------------------------------------------------------------- clocks


def test_jittered_clock_is_increasing_with_the_requested_jitter():
    fs, jitter = 100.0, 0.05
    t = sample_times(2000.0, fs, jitter, np.random.default_rng(15))
    d = np.diff(t) * fs - 1.0
    n = d.size
    assert np.all(np.diff(t) > 0) and t[0] == 0.0 and t[-1] <= 2000.0
    assert t[-1] > 2000.0 - 5.0 / fs
    assert d.std(ddof=1) == pytest.approx(jitter, rel=K_SIGMA / math.sqrt(2 * (n - 1)))
    assert abs(d.mean()) < K_SIGMA * jitter / math.sqrt(n)
    # extreme jitter: intervals floored, never backwards
    t2 = sample_times(100.0, fs, imu.MAX_TIMING_JITTER, np.random.default_rng(16))
    assert np.diff(t2).min() >= imu.MIN_INTERVAL_FRACTION / fs - 1e-12  # cumsum rounding at t ~ 100 s


def test_separate_clocks_are_aligned_onto_one_time_base():
    prof = preset("smartphone").only("jitter")
    w = np.array([0.3, -0.2, 0.5])
    sim = simulate(Rotating(30.0, R_TILT, w), prof, np.random.default_rng(17))
    data, e = sim.imu, sim.truth.errors
    assert e.t_gyro[0] == pytest.approx(prof.gyro_time_offset)
    assert np.all(np.diff(e.t_accel) > 0) and np.all(np.diff(e.t_gyro) > 0)
    assert not np.array_equal(np.diff(e.t_accel), np.diff(e.t_gyro))
    np.testing.assert_allclose(np.diff(data.t), 0.01, rtol=1e-9)
    assert data.meta["rate_hz"] == 100.0 and data.t[0] >= prof.gyro_time_offset
    assert any("interpolated" in n for n in data.meta["notes"])
    # error-free streams, linearly interpolated: |error| <= max|f''| h^2 / 8 with |f''| <= g |w|^2
    R = np.stack([R_TILT @ so3_exp(w * t) for t in data.t])
    h = np.diff(e.t_accel).max()
    bound = G * np.dot(w, w) * h**2 / 8
    assert np.abs(data.accel - f_static(R)).max() <= bound
    np.testing.assert_allclose(data.gyro, np.tile(w, (len(data), 1)), atol=1e-15)


# --------------------------------------------------------------------------- presets, Truth input


def test_ideal_phone_flat_screen_up_reads_plus_g():
    data = simulate_imu(Rotating(3.0), preset("ideal"), 0)
    np.testing.assert_array_equal(data.accel, np.tile([0.0, 0.0, 9.81], (len(data), 1)))
    np.testing.assert_array_equal(data.gyro, 0.0)
    m = data.meta
    assert m["source"] == "simulation" and m["profile"] == "ideal"
    assert m["units"]["accel"] == "m/s^2" and m["units"]["gyro"] == "rad/s"
    assert m["accel_rate_hz"] == 100.0 and m["gyro_rate_hz"] == 100.0
    d2 = simulate_imu(Rotating(1.0), preset("ideal"), 0, g=9.80665)
    np.testing.assert_array_equal(d2.accel[:, 2], 9.80665)


def test_seed2012_per_sample_sigma_and_biases():
    prof = preset("seed2012")
    data = simulate_imu(Rotating(600.0), prof, np.random.default_rng(18))
    n = len(data)
    tol = K_SIGMA / math.sqrt(2 * (n - 1))
    res = data.accel - [0.0, 0.0, G]
    np.testing.assert_allclose(res.std(axis=0, ddof=1), 0.0033, rtol=tol)
    np.testing.assert_allclose(data.gyro.std(axis=0, ddof=1), math.radians(0.0187), rtol=tol)
    np.testing.assert_allclose(res.mean(axis=0), 0.001962, atol=K_SIGMA * 0.0033 / math.sqrt(n))
    np.testing.assert_allclose(data.gyro.mean(axis=0), math.radians(0.01443),
                               atol=K_SIGMA * math.radians(0.0187) / math.sqrt(n))
    assert prof.accel_noise_density == pytest.approx(3.3e-4)
    assert prof.gyro_bias_fixed == pytest.approx((math.radians(0.01443),) * 3)
    assert prof.active_sources() == ("white_noise", "bias")


def test_smartphone_preset_numbers():
    p = preset("smartphone")
    assert p.accel_noise_density == pytest.approx(150 * 9.81e-6)
    assert p.accel_bias_sigma == pytest.approx(5 * 9.81e-3)
    assert p.gyro_noise_density == pytest.approx(math.radians(0.007))
    assert p.gyro_resolution == pytest.approx(math.radians(4000 / 65536))
    assert p.timing_jitter == 0.05 and p.output_rate_hz == 100.0
    assert set(UNITS) <= set(p.sources)
    assert PRESETS == ("ideal", "seed2012", "smartphone", "uncalibrated-phone")
    with pytest.raises(ValueError, match="unknown sensor preset 'nexus'"):
        preset("nexus")


def test_truth_input_uses_truth_times():
    t = np.arange(0, 500.0, 0.02)  # 50 Hz
    n = t.size
    z = np.zeros((n, 3))
    truth = Truth(t, z, z, z, np.tile(np.eye(3), (n, 1, 1)), z)
    prof = preset("smartphone").only("white_noise")
    data = simulate_imu(truth, prof, np.random.default_rng(19), temperature=np.linspace(20, 30, n))
    np.testing.assert_array_equal(data.t, t)
    np.testing.assert_allclose(data.temperature, np.linspace(20, 30, n))
    tol = K_SIGMA / math.sqrt(2 * (n - 1))
    np.testing.assert_allclose(data.gyro.std(axis=0, ddof=1), prof.gyro_noise_density * math.sqrt(50.0), rtol=tol)
    assert data.meta["rate_hz"] == pytest.approx(50.0)


# --------------------------------------------------------------------------- sources, serialisation


def test_with_sources_only_without():
    p = preset("smartphone")
    assert p.only("white_noise").active_sources() == ("white_noise",)
    assert "bias" not in p.without("bias").active_sources()
    q = p.with_sources(bias=False, jitter=False)
    assert q.accel_bias_sigma == 0 and q.timing_jitter == 0 and q.gyro_time_offset == 0
    assert q.accel_noise_density == p.accel_noise_density
    assert p.accel_bias_sigma == mg(5)  # original untouched
    assert q.notes[-1] == "error sources switched off: bias, jitter"
    assert preset("seed2012").without("bias").accel_bias_fixed == (0.0, 0.0, 0.0)
    assert set(SOURCES) == {"white_noise", "bias", "bias_instability", "rate_random_walk", "scale_misalignment",
                            "temperature", "quantisation", "saturation", "jitter"}
    with pytest.raises(ValueError, match="noise"):
        p.with_sources(noise=False)
    with pytest.raises(ValueError, match="whitenoise"):
        p.only("whitenoise")


@pytest.mark.parametrize("name", PRESETS)
def test_to_dict_from_dict_round_trip(name):
    p = preset(name)
    d = json.loads(json.dumps(p.to_dict()))
    assert d["units"]["accel_noise_density"] == "(m/s^2)/sqrt(Hz)"
    assert d["units"]["gyro_bias_sigma"] == "rad/s"
    assert SensorProfile.from_dict(d) == p


@pytest.mark.parametrize(
    "change, field",
    [
        ({"bogus": 1.0}, "bogus"),
        ({"accel_noise_density": -1e-3}, "accel_noise_density"),
        ({"gyro_rate_hz": 0.0}, "gyro_rate_hz"),
        ({"gyro_bias_tau": -5.0}, "gyro_bias_tau"),
        ({"timing_jitter": 0.9}, "timing_jitter"),
        ({"accel_bias_sigma": "5 mg"}, "accel_bias_sigma"),
        ({"accel_resolution": True}, "accel_resolution"),
        ({"accel_bias_fixed": [0.0, 1.0]}, "accel_bias_fixed"),
        ({"gyro_noise_density": float("nan")}, "gyro_noise_density"),
        ({"units": {"accel_bias_sigma": "mg"}}, "accel_bias_sigma"),
        ({"units": {"nope": "s"}}, "nope"),
    ],
)
def test_from_dict_rejects_bad_fields_naming_them(change, field):
    d = preset("smartphone").to_dict()
    if "units" in change:
        d["units"] = {**d["units"], **change["units"]}
    else:
        d.update(change)
    with pytest.raises(ValueError, match=field):
        SensorProfile.from_dict(d)


_nonneg = st.floats(min_value=0.0, max_value=1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=50, deadline=None)
@given(density=_nonneg, bias=_nonneg, rate=st.floats(min_value=1.0, max_value=2000.0),
       jitter=st.floats(min_value=0.0, max_value=0.5), fixed=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       tref=st.floats(-40, 85))
def test_round_trip_property(density, bias, rate, jitter, fixed, tref):
    p = SensorProfile(name="h", accel_noise_density=density, gyro_bias_sigma=bias, gyro_rate_hz=rate,
                      timing_jitter=jitter, accel_bias_fixed=tuple(fixed), temperature_ref=tref,
                      sources={"gyro_rate_hz": "measured"}, notes=["x"])
    assert SensorProfile.from_dict(json.loads(json.dumps(p.to_dict()))) == p


# --------------------------------------------------------------------------- with phonenav.motion


def test_ideal_imu_on_the_seed_square_equals_the_truths_specific_force():
    from phonenav.motion import seed_square

    mot = seed_square()
    truth = mot.truth(100.0)
    for source in (mot, truth):
        sim = simulate(source, preset("ideal"), 0)
        data = sim.imu
        np.testing.assert_array_equal(data.t, truth.t)
        np.testing.assert_allclose(data.accel, truth.specific_force(G), rtol=0, atol=1e-12)
        np.testing.assert_allclose(data.gyro, truth.w_b, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(sim.truth.rests, truth.rests)
        assert "true_rests" not in data.meta and "true_errors" not in data.meta
    # at rest the seed's phone (R = I) reads +g on z
    i = np.searchsorted(truth.t, 3.0)
    np.testing.assert_allclose(data.accel[i], [0.0, 0.0, G], atol=1e-12)


# --------------------------------------------------------------------------- phone artefacts


def _turning(duration=12.0):
    """A motion whose gyro and accelerometer both see a smooth, broadband signal: a hand-held box."""
    from phonenav.motion import realistic

    return realistic("box", (0.3, 0.2, 0.1), np.random.default_rng(40), move_range=(1.0, 1.2),
                     rest_range=(0.6, 0.8), wobble_deg=(5.0, 10.0), heading_deg=20.0)


def _xcorr_lag(t_a, a, t_b, b, max_lag, step=1e-4):
    """The lag d (s) maximising corr(a(t), b(t + d)), both resampled on a fine common grid."""
    lo, hi = max(t_a[0], t_b[0]) + max_lag, min(t_a[-1], t_b[-1]) - max_lag
    grid = np.arange(lo, hi, 1.0 / 400.0)
    x = np.interp(grid, t_a, a)
    lags = np.arange(-max_lag, max_lag + step / 2, step)
    c = [np.corrcoef(x, np.interp(grid + d, t_b, b))[0, 1] for d in lags]
    return float(lags[int(np.argmax(c))])


@pytest.mark.parametrize("delay_ms", [-30.0, 20.0])
def test_gyro_delay_shows_in_cross_correlation_of_the_streams(delay_ms):
    """The delayed gyro stream lags the same run without the delay by the stated value (stamps kept)."""
    mot = _turning()
    prof = preset("ideal")
    prof = dataclasses.replace(prof, accel_rate_hz=100.0, gyro_rate_hz=59.0, output_rate_hz=100.0)
    ref = simulate(mot, prof, 1, artefacts=imu.StreamArtefacts()).truth.streams
    late = simulate(mot, prof, 1, artefacts=imu.StreamArtefacts(gyro_delay=delay_ms * 1e-3)).truth.streams
    np.testing.assert_array_equal(ref.t_gyro, late.t_gyro)  # same stamps, values from earlier instants
    lag = _xcorr_lag(ref.t_gyro, ref.gyro[:, 2], late.t_gyro, late.gyro[:, 2], 0.06)
    assert lag == pytest.approx(delay_ms * 1e-3, abs=0.5e-3)
    # and against the accelerometer: the tilt rate the gyro sees against d/dt of the tilt the
    # accelerometer sees (roll about x); their lag moves by exactly the delay
    def accel_gyro_lag(streams):
        roll_rate = np.gradient(np.unwrap(np.arctan2(streams.accel[:, 1], streams.accel[:, 2])), streams.t_accel)
        return _xcorr_lag(streams.t_accel, roll_rate, streams.t_gyro, streams.gyro[:, 0], 0.06)

    sim = simulate(mot, prof, 1, artefacts=imu.StreamArtefacts(gyro_delay=delay_ms * 1e-3))
    assert accel_gyro_lag(sim.truth.streams) - accel_gyro_lag(ref) == pytest.approx(delay_ms * 1e-3, abs=1e-3)
    assert sim.truth.accel_gyro_offset == pytest.approx(delay_ms * 1e-3)


def test_per_stream_rates():
    sim = simulate(_turning(), preset("smartphone"), 2,
                   artefacts=imu.StreamArtefacts(accel_rate_hz=100.0, gyro_rate_hz=59.0))
    s = sim.truth.streams
    assert 1.0 / np.median(np.diff(s.t_accel)) == pytest.approx(100.0, rel=1e-2)  # 5 % interval jitter
    assert 1.0 / np.median(np.diff(s.t_gyro)) == pytest.approx(59.0, rel=1e-2)
    assert (s.t_accel.size - 1) / s.t_accel[-1] == pytest.approx(100.0, rel=2e-3)
    assert (s.t_gyro.size - 1) / (s.t_gyro[-1] - s.t_gyro[0]) == pytest.approx(59.0, rel=2e-3)
    assert sim.imu.rate_hz == pytest.approx(100.0)


def test_lowpass_group_delay_matches_the_analytic_value():
    from scipy import signal

    fc, fs = 20.0, 100.0
    tau = imu.lowpass_group_delay(fc)
    assert tau == pytest.approx(math.sqrt(2) / (2 * math.pi * 20.0)) and 0.011 < tau < 0.0115
    b, a = imu.butterworth2(fc, fs)
    w, gd = signal.group_delay((b, a), w=[0.5, 1.0, 2.0], fs=fs)  # low frequencies, Hz
    np.testing.assert_allclose(gd / fs, tau, rtol=0.02)
    # DC gain 1, and on a simulated run the filtered accelerometer lags the unfiltered one by tau
    assert np.sum(b) / np.sum(a) == pytest.approx(1.0)
    mot = _turning()
    prof = preset("ideal")
    ref = simulate(mot, prof, 3).truth.streams
    sim = simulate(mot, prof, 3, artefacts=imu.StreamArtefacts(accel_lowpass_hz=fc))
    lag = _xcorr_lag(ref.t_accel, ref.accel[:, 1], sim.truth.streams.t_accel, sim.truth.streams.accel[:, 1], 0.03)
    assert lag == pytest.approx(tau, abs=1e-3)
    assert sim.truth.accel_gyro_offset == pytest.approx(-tau)


def test_clumped_stamps_have_the_stated_pattern():
    n, spacing = 5, 1e-4
    sim = simulate(_turning(), preset("smartphone").without("jitter"), 4,
                   artefacts=imu.StreamArtefacts(clump=n, clump_spacing=spacing))
    s, tr = sim.truth.streams, sim.truth
    for stamps, true in ((s.t_accel, tr.t_accel_true), (s.t_gyro, tr.t_gyro_true)):
        full = (true.size // n) * n
        stamps, true = stamps[:full], true[:full]
        d = np.diff(stamps)
        inside = np.ones(d.size, bool)
        inside[n - 1::n] = False  # the step from the last sample of a batch to the next batch
        np.testing.assert_allclose(d[inside], spacing, rtol=1e-6)
        np.testing.assert_allclose(d[~inside], n * 0.01 - (n - 1) * spacing, rtol=1e-6)
        # each batch is stamped at the arrival of its last sample
        np.testing.assert_allclose(stamps[::n], true[n - 1::n], atol=1e-12)


def test_dropouts_remove_the_stated_number_of_samples():
    k, count = 7, 3
    prof = dataclasses.replace(preset("smartphone").without("jitter"), accel_rate_hz=400.0, gyro_rate_hz=400.0,
                               output_rate_hz=400.0)
    sim = simulate(_turning(), prof, 5, artefacts=imu.StreamArtefacts(dropout=k, dropout_count=count))
    full = simulate(_turning(), prof, 5).truth.streams
    s = sim.truth.streams
    assert full.t_accel.size - s.t_accel.size == k * count
    assert full.t_gyro.size - s.t_gyro.size == k * count
    gaps = np.diff(s.t_accel)
    big = np.sort(gaps)[-count:]
    np.testing.assert_allclose(big, (k + 1) / 400.0, rtol=1e-6)  # 7 missing -> an 8-interval step (20 ms)
    np.testing.assert_allclose(sim.truth.dropouts[:, 1] - sim.truth.dropouts[:, 0], k / 400.0)


def test_uncalibrated_scale_and_misalignment_applied_as_the_model_says():
    """y = (I + diag(s) + M) f + b on a still phone in each of the six poses (no noise)."""
    from phonenav.artefacts import parse_artefacts
    from phonenav.motion import poses

    art = parse_artefacts(["accel_scale=1%", "accel_misalignment=5mrad", "accel_bias=50mg"])
    prof = art.sensor(preset("ideal"))
    assert prof.accel_scale_sigma == 0.01 and prof.accel_misalignment_sigma == 0.005
    assert prof.accel_bias_sigma == pytest.approx(0.05 * 9.80665)
    mot = poses(6)
    sim = simulate(mot, prof, 6)
    e = sim.truth.errors
    T = e.accel_matrix()
    s = sim.truth.streams
    for k, (a, b) in enumerate(mot.rests):
        keep = (s.t_accel > a + 0.1) & (s.t_accel < b - 0.1)
        f_true = mot.attitudes[k].T @ np.array([0.0, 0.0, G])
        np.testing.assert_allclose(s.accel[keep].mean(axis=0), T @ f_true + e.accel_bias, atol=1e-9)
    # drawn per axis with the stated sigmas: over many draws the spread matches
    z = np.array([draw_errors(prof, np.random.default_rng(i)).accel_scale for i in range(400)])
    assert z.std() == pytest.approx(0.01, rel=0.1)
