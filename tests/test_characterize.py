"""Tests for phonenav.characterize: Allan analysis, noise terms, bias SE, stillness, temperature,
integrated spread, multi-position calibration. Synthetic sequences are generated here directly
(white, flicker by FFT shaping, Gauss-Markov by AR(1), random walk) with known parameters."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation

from phonenav.data import ImuData, RecordingError

C = importlib.import_module("phonenav.characterize")  # phonenav.characterize is the function

FS = 100.0
G = 9.81


def white(rng, n, density, dim=3):
    return density * math.sqrt(FS) * rng.standard_normal((n, dim))


def flicker(rng, n, B, dim=3):
    """1/f noise with one-sided PSD h/f, 2 ln2 h = (0.664 B)^2: the Allan floor is 0.664 B."""
    h = (C.BI_FACTOR * B) ** 2 / (2 * math.log(2))
    f = np.fft.rfftfreq(n, 1 / FS)
    amp = np.zeros_like(f)
    amp[1:] = np.sqrt(h / f[1:] * FS * n / 2)
    z = (rng.standard_normal((dim, f.size)) + 1j * rng.standard_normal((dim, f.size))) / math.sqrt(2)
    return np.fft.irfft(z * amp, n).T


def gauss_markov(rng, n, sigma, T, dim=3):
    phi = math.exp(-1 / (FS * T))
    e = rng.standard_normal((n, dim)) * sigma * math.sqrt(1 - phi**2)
    x0 = rng.standard_normal((1, dim)) * sigma
    return lfilter([1], [1, -phi], e, axis=0) + x0 * phi ** np.arange(1, n + 1)[:, None]


def static_imu(accel_noise, gyro_noise, ba=(0.0, 0.0, 0.0), bg=(0.0, 0.0, 0.0), temperature=None, f0=(0, 0, G)):
    n = accel_noise.shape[0]
    t = np.arange(n) / FS
    return ImuData(t, np.asarray(f0) + np.asarray(ba) + accel_noise, np.asarray(bg) + gyro_noise, temperature, {"source": "sim"})


# phone-like parameters (smartphone preset order): 150 ug/rtHz, 0.5 mg; 0.0057 deg/s/rtHz, 0.01 deg/s
NA, BA = 1.5e-3, 5e-4
NG, BG = 1e-4, 1.7e-4
BIAS_A = np.array([0.02, -0.015, 0.03])
BIAS_G = np.array([1e-3, -2e-3, 5e-4])


JSON_KEYS = [
    "duration_s", "rate_hz", "gyro_file", "gyro_kind", "accel_bias_mps2", "gyro_bias_radps", "accel_noise_density_mps2_rthz",
    "gyro_noise_density_radps_rthz", "accel_bias_instability_mps2", "gyro_bias_instability_radps",
    "accel_rate_random_walk_mps3_rthz", "gyro_rate_random_walk_radps2_rthz", "cleaning", "before_cleaning", "temperature",
    "warnings",
]


@pytest.fixture(scope="module")
def two_hours():
    rng = np.random.default_rng(20261214)
    n = int(2 * 3600 * FS)
    imu = static_imu(white(rng, n, NA) + flicker(rng, n, BA), white(rng, n, NG) + flicker(rng, n, BG), BIAS_A, BIAS_G)
    return imu, C.characterize(imu, g=G)


# ------------------------------------------------------------------------------ Allan basics


def test_allan_of_white_noise_matches_theory_and_intervals_cover():
    rng = np.random.default_rng(1)
    x = white(rng, 360000, 2e-3, 1)[:, 0]
    r = C.allan_deviation(x, FS)
    theory = 2e-3 / np.sqrt(r.tau)
    assert np.all(np.abs(r.adev / theory - 1) < 3 / np.sqrt(2 * r.edf))
    assert np.allclose(r.adev[:6] / theory[:6], 1, atol=0.02)
    cover = np.mean((r.lo <= theory) & (theory <= r.hi))
    assert 0.45 <= cover <= 0.95  # 68 % intervals, ~15 correlated points
    assert np.all(r.lo < r.adev) and np.all(r.adev < r.hi)


def test_gm_adev_limits():
    s, T = 2.0, 10.0
    tau = np.array([1e-3, 1e-2])
    assert np.allclose(C.gm_adev(tau, s, T), s * np.sqrt(2 * tau / (3 * T)), rtol=1e-2)  # RRW, K^2 = 2 s^2/T
    tau = np.array([1e5, 1e6])
    assert np.allclose(C.gm_adev(tau, s, T), s * np.sqrt(2 * T / tau), rtol=1e-3)  # white, N^2 = 2 s^2 T
    x = np.linspace(0.1, 10, 10000)
    y = C.gm_adev(x * T, s, T)
    assert abs(x[np.argmax(y)] - C.GM_PEAK_X) < 0.01 and abs(y.max() / s - C.GM_PEAK) < 1e-3


def test_gm_adev_matches_simulated_gauss_markov():
    rng = np.random.default_rng(2)
    x = gauss_markov(rng, 400000, 1.0, 5.0, 1)[:, 0]
    r = C.allan_deviation(x, FS)
    sel = (r.tau > 0.1) & (r.tau < 200)
    assert np.allclose(r.adev[sel], C.gm_adev(r.tau[sel], 1.0, 5.0), rtol=0.12)


@pytest.mark.slow
def test_allan_fit_white_plus_flicker_one_hour():
    rng = np.random.default_rng(3)
    n = 360000
    x = white(rng, n, NA, 1)[:, 0] + flicker(rng, n, BA, 1)[:, 0]
    r = C.allan_deviation(x, FS)
    f = C.allan_fit(r.tau, r.adev, r.edf)
    assert abs(f.white / NA - 1) < 0.10
    assert abs(f.bias_instability / BA - 1) < 0.30
    assert not f.bi_upper_bound


def test_allan_fit_rate_random_walk():
    rng = np.random.default_rng(4)
    n = 360000
    K = 2e-5  # (rad/s)/s/rtHz
    rw = np.cumsum(K / math.sqrt(FS) * rng.standard_normal(n))
    x = white(rng, n, NG, 1)[:, 0] + rw
    r = C.allan_deviation(x, FS)
    f = C.allan_fit(r.tau, r.adev, r.edf)
    assert f.rrw is not None and abs(f.rrw / K - 1) < 0.30
    assert abs(f.white / NG - 1) < 0.10


def test_allan_fit_short_record_says_so():
    rng = np.random.default_rng(5)
    n = int(60 * FS)
    x = white(rng, n, NA, 1)[:, 0] + flicker(rng, n, BA / 10, 1)[:, 0]
    r = C.allan_deviation(x, FS)
    f = C.allan_fit(r.tau, r.adev, r.edf)
    assert f.bi_upper_bound and f.rrw is None
    assert [m.code for m in f.messages if "too short for the bias instability" in m.message] == ["allan-record-too-short"]
    assert f.bias_instability >= BA / 10 * 0.9  # an upper bound


@pytest.mark.slow
@pytest.mark.statistical
def test_gauss_markov_fit_recovers_sigma_and_tau():
    rng = np.random.default_rng(6)
    n = int(3 * 3600 * FS)
    x = white(rng, n, 2e-4, 1)[:, 0] + gauss_markov(rng, n, 3e-4, 60.0, 1)[:, 0]
    r = C.allan_deviation(x, FS)
    f = C.allan_fit(r.tau, r.adev, r.edf)
    assert abs(f.gm_sigma / 3e-4 - 1) < 0.3
    assert abs(f.gm_tau / 60.0 - 1) < 0.5


# -------------------------------------------------------------------------- characterize()


@pytest.mark.slow
def test_characterize_validation_two_hours(two_hours):
    imu, c = two_hours
    d = c.to_json_dict()
    assert list(d) == JSON_KEYS
    assert abs(d["duration_s"] - 7200) < 0.1 and abs(d["rate_hz"] - FS) < 1e-6
    assert np.all(np.abs(np.array(d["accel_noise_density_mps2_rthz"]) / NA - 1) < 0.10)
    assert np.all(np.abs(np.array(d["gyro_noise_density_radps_rthz"]) / NG - 1) < 0.10)
    assert np.all(np.abs(np.array(d["accel_bias_instability_mps2"]) / BA - 1) < 0.30)
    assert np.all(np.abs(np.array(d["gyro_bias_instability_radps"]) / BG - 1) < 0.30)
    assert np.all(np.abs(c.accel.bias - BIAS_A) < 3 * c.accel.bias_se)
    assert np.all(np.abs(c.gyro.bias - BIAS_G) < 3 * c.gyro.bias_se)
    assert d["temperature"] is None and c.gravity_axis == "+z"


@pytest.mark.slow
@pytest.mark.statistical
def test_bias_standard_error_is_honest_for_correlated_noise(two_hours):
    imu, c = two_hours
    naive = imu.accel.std(axis=0, ddof=1) / math.sqrt(len(imu))
    assert np.all(c.accel.bias_se > 3 * naive)  # flicker dominates the mean's error
    # Gauss-Markov: Var(mean over T_rec) -> (2 s^2 Tc + N^2) / T_rec for T_rec >> Tc
    rng = np.random.default_rng(21)
    n, s, Tc = int(3600 * FS), 3e-4, 30.0
    x = white(rng, n, NA, 12) + gauss_markov(rng, n, s, Tc, 12)
    theory = math.sqrt((2 * s**2 * Tc + NA**2) / 3600)
    se = np.array([C.standard_error_of_mean(x[:, k], FS)[0] for k in range(12)])
    assert 0.7 < np.median(se) / theory < 1.4
    assert np.sqrt(np.mean(x.mean(axis=0) ** 2)) / theory < 1.6  # the theory is the actual scatter


def test_standard_error_of_white_noise_is_sigma_over_root_n():
    rng = np.random.default_rng(7)
    se = np.array([C.standard_error_of_mean(rng.standard_normal(20000), FS)[0] for _ in range(200)])
    assert abs(np.median(se) * math.sqrt(20000) - 1) < 0.25 and np.all(se >= 1 / math.sqrt(20000) * 0.9)


@pytest.mark.slow
def test_profile_from_characterization(two_hours):
    _, c = two_hours
    p = c.to_profile()
    assert p.sources["accel_noise_density"] == "measured" and p.sources["gyro_noise_density"] == "measured"
    assert abs(p.accel_noise_density / NA - 1) < 0.1
    assert p.sources["accel_bias_sigma"] != "measured"  # one run cannot measure the turn-on spread
    from phonenav.imu import SensorProfile

    q = SensorProfile.from_dict(p.to_dict())
    assert q.accel_noise_density == p.accel_noise_density and q.sources == p.sources


def test_moving_recording_is_rejected():
    rng = np.random.default_rng(8)
    n = int(300 * FS)
    imu = static_imu(white(rng, n, NA), white(rng, n, NG))
    ang = np.zeros(n)
    ang[n // 2 :] = np.radians(20.0)  # tipped over by 20 deg half-way
    a = imu.accel.copy()
    a[:, 1] = G * np.sin(ang) + a[:, 1]
    a[:, 2] = G * np.cos(ang) + (a[:, 2] - G)
    moved = ImuData(imu.t, a, imu.gyro, None, {"source": "walk.csv"})
    with pytest.raises(RecordingError, match="moved"):
        C.characterize(moved, g=G)
    shaken = ImuData(imu.t, imu.accel + np.where((imu.t % 60 < 5)[:, None], 2.0 * rng.standard_normal((n, 3)), 0), imu.gyro, None, {"source": "x"})
    with pytest.raises(RecordingError, match="moved"):
        C.characterize(shaken, g=G)


def test_too_short_record_is_an_error_and_short_one_warns():
    rng = np.random.default_rng(9)
    n = int(5 * FS)
    with pytest.raises(RecordingError, match="too short"):
        C.characterize(static_imu(white(rng, n, NA), white(rng, n, NG)))
    n = int(120 * FS)
    c = C.characterize(static_imu(white(rng, n, NA), white(rng, n, NG)))
    assert "short-record" in [w.code for w in c.warnings]
    assert c.to_json_dict()["accel_rate_random_walk_mps3_rthz"] is None


def test_temperature_regression_recovers_coefficient():
    rng = np.random.default_rng(10)
    n = int(3600 * FS)
    t = np.arange(n) / FS
    temp = 25 + 3 * np.sin(2 * np.pi * t / 1200) + 0.002 * t  # warm-up and cycles
    ka = np.array([2e-3, 0.0, -1e-3])  # (m/s^2)/K
    kg = np.array([0.0, 5e-5, 0.0])  # (rad/s)/K
    an = white(rng, n, NA) + flicker(rng, n, BA / 5) + np.outer(temp - 25, ka)
    gn = white(rng, n, NG) + flicker(rng, n, BG / 5) + np.outer(temp - 25, kg)
    c = C.characterize(static_imu(an, gn, temperature=temp), g=G)
    tf = c.temperature
    assert np.all(np.abs(tf.accel_coeff - ka) < 3 * tf.accel_sigma)
    assert np.all(np.abs(tf.gyro_coeff - kg) < 3 * tf.gyro_sigma)
    assert list(tf.accel_significant) == [True, False, True] and list(tf.gyro_significant) == [False, True, False]
    d = c.to_json_dict()["temperature"]
    assert d["accel_significant"] == [True, False, True]
    assert c.to_profile().sources["accel_bias_temp_coeff"].startswith("measured")


def test_temperature_with_simulate_imu():
    imu_mod = pytest.importorskip("phonenav.imu")
    if not hasattr(imu_mod, "simulate_imu"):
        pytest.skip("simulate_imu not available")
    from phonenav.motion import Truth

    n = int(1800 * FS)
    t = np.arange(n) / FS
    z = np.zeros((n, 3))
    truth = Truth(t, z, z, z, np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), z)
    prof = imu_mod.SensorProfile(accel_noise_density=NA, gyro_noise_density=NG, accel_bias_temp_coeff=1e-3, gyro_bias_temp_coeff=2e-5)
    sim = imu_mod.simulate(truth, prof, np.random.default_rng(11), temperature=lambda tt: 20 + 10 * tt / tt[-1])
    imu = sim.imu
    c = C.characterize(imu, g=G)
    e = sim.truth.errors
    tf = c.temperature
    assert np.all(np.abs(tf.accel_coeff - e.accel_bias_temp_coeff) < 3 * tf.accel_sigma)
    assert np.all(np.abs(tf.gyro_coeff - e.gyro_bias_temp_coeff) < 3 * tf.gyro_sigma)
    assert any("cannot be told apart" in m for m in tf.messages)  # a pure ramp looks like drift


def test_integrated_spread_follows_random_walk_law():
    rng = np.random.default_rng(12)
    n = int(1200 * FS)
    imu = static_imu(white(rng, n, NA), white(rng, n, NG))
    s = C.integrated_spread(imu, window_s=10.0)
    assert s["n_windows"] == 120
    sel = s["t"] > 1.0
    pred_v = NA * np.sqrt(s["t"][sel])[:, None]
    pred_a = NG * np.sqrt(s["t"][sel])[:, None]
    assert np.all(np.abs(s["vel_spread"][sel] / pred_v - 1) < 0.25)
    assert np.all(np.abs(s["ang_spread"][sel] / pred_a - 1) < 0.25)


# ----------------------------------------------------------------------------- calibration


def multipose(rng, Rs, T_err, b, bg, rest_s=4.0, move_s=1.0):
    """Rests in orientations ``Rs`` (R_nb) with moves between; measured ``f_m = T_err f + b + noise``."""
    chunks_a, chunks_w = [], []
    nr, nm = int(rest_s * FS), int(move_s * FS)
    for R in Rs:
        f = R.T @ np.array([0, 0, G])
        chunks_a.append(f @ T_err.T + b + white(rng, nr, NA))
        chunks_w.append(bg + white(rng, nr, NG))
        chunks_a.append(f @ T_err.T + b + 1.5 * rng.standard_normal((nm, 3)))
        chunks_w.append(bg + 1.0 * rng.standard_normal((nm, 3)))
    a, w = np.vstack(chunks_a), np.vstack(chunks_w)
    return ImuData(np.arange(len(a)) / FS, a, w, None, {"source": "sim"})


FACES = [Rotation.from_euler("x", a, degrees=True).as_matrix() for a in (0, 90, 180, 270)] + [
    Rotation.from_euler("y", a, degrees=True).as_matrix() for a in (90, -90)
]


def test_calibration_six_faces_recovers_bias_and_scale():
    rng = np.random.default_rng(13)
    s = np.array([0.01, -0.02, 0.015])
    b = np.array([0.05, -0.08, 0.12])
    bg = np.array([0.01, -0.005, 0.002])
    imu = multipose(rng, FACES, np.diag(1 + s), b, bg)
    cal = C.calibrate_multiposition(imu, g=G)
    assert cal.n_poses == 6 and cal.model == "diag"
    assert np.all(np.abs(cal.accel_bias - b) < 2e-3)  # mg level
    assert np.all(np.abs(np.diag(cal.accel_T) - 1 / (1 + s)) < 2e-4)
    assert np.all(np.abs(cal.gyro_bias - bg) < 1e-4)
    assert any("misalignment not observable" in m for m in cal.notes)
    assert any("gyro scale" in m for m in cal.notes)
    fixed = cal.apply(imu)
    rest = fixed.accel[: int(4 * FS)]
    assert abs(np.linalg.norm(rest.mean(axis=0)) - G) < 2e-3
    back = C.Calibration.from_dict(cal.to_dict())
    assert np.allclose(back.accel_T, cal.accel_T) and back.model == "diag"
    p = cal.to_profile()
    assert p.sources["accel_scale_sigma"].startswith("measured (calibration")
    assert np.allclose(p.calibration["accel_matrix"], cal.accel_T) and p.calibration["g"] == G


def test_calibration_many_poses_recovers_misalignment():
    rng = np.random.default_rng(14)
    Rs = [Rotation.from_rotvec(v).as_matrix() for v in Rotation.random(14, random_state=5).as_rotvec()]
    Tinv = np.array([[1.01, 0.004, -0.003], [0.0, 0.985, 0.006], [0.0, 0.0, 1.02]])  # upper-triangular error
    b = np.array([0.05, -0.08, 0.12])
    imu = multipose(rng, Rs, Tinv, b, np.zeros(3))
    cal = C.calibrate_multiposition(imu, g=G)
    assert cal.model == "full" and cal.n_poses == 14
    assert np.all(np.abs(cal.accel_bias - b) < 3e-3)
    assert np.allclose(cal.accel_T, np.linalg.inv(Tinv), atol=1e-3)
    assert np.all(np.abs(cal.accel_T - np.linalg.inv(Tinv)) < 5 * cal.accel_T_sigma + 1e-6)


def test_calibration_too_few_poses_is_a_clear_error():
    rng = np.random.default_rng(15)
    imu = multipose(rng, FACES[:5], np.eye(3), np.zeros(3), np.zeros(3))
    with pytest.raises(RecordingError, match="found 5 orientations .* need >= 6"):
        C.calibrate_multiposition(imu, g=G)


def test_calibration_axis_never_vertical_is_unobservable():
    rng = np.random.default_rng(16)
    # six poses, all with x horizontal: rotations about x only
    Rs = [Rotation.from_euler("x", a, degrees=True).as_matrix() for a in (0, 60, 120, 180, 240, 300)]
    imu = multipose(rng, Rs, np.eye(3), np.zeros(3), np.zeros(3))
    with pytest.raises(RecordingError, match="not observable"):
        C.calibrate_multiposition(imu, g=G)


def test_integrated_spread_with_bias_instability_matches_model():
    rng = np.random.default_rng(17)
    n = int(2400 * FS)
    imu = static_imu(white(rng, n, NA) + gauss_markov(rng, n, 2e-3, 100.0), white(rng, n, NG))
    s = C.integrated_spread(imu, window_s=10.0)
    sel = s["t"] > 0.5
    pred = C.predicted_spread(s["t"][sel], NA, 2e-3, 100.0)[:, None]
    assert np.all(np.abs(s["vel_spread"][sel] / pred - 1) < 0.3)
    assert np.all(s["vel_spread"][-1] > 3 * NA * np.sqrt(s["t"][-1]))  # far above the white-only law


def test_predicted_spread_limits():
    t = np.array([1e-3, 1e-2])
    assert np.allclose(C.predicted_spread(t, 0.0, 2.0, 1e3), 2.0 * t, rtol=1e-3)  # bias held: s t
    t = np.array([1e5, 1e6])
    assert np.allclose(C.predicted_spread(t, 0.0, 2.0, 1.0), np.sqrt(2 * 4.0 * 1.0 * t), rtol=1e-3)  # white, N^2 = 2 s^2 T


def test_profile_round_trip_through_simulate_imu():
    """simulate_imu(profile P) -> characterize -> to_profile recovers P's noise model."""
    imu_mod = pytest.importorskip("phonenav.imu")
    if not hasattr(imu_mod, "simulate_imu"):
        pytest.skip("simulate_imu not available")
    from phonenav.motion import Truth

    n = int(3600 * FS)
    t = np.arange(n) / FS
    z = np.zeros((n, 3))
    truth = Truth(t, z, z, z, np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), z)
    P = imu_mod.SensorProfile(
        accel_noise_density=NA, gyro_noise_density=NG, accel_bias_instability=2e-3, gyro_bias_instability=1e-4,
        accel_bias_tau=60.0, gyro_bias_tau=60.0, accel_bias_sigma=0.05, gyro_bias_sigma=5e-3,
    )
    sim = imu_mod.simulate(truth, P, np.random.default_rng(18))
    imu = sim.imu
    c = C.characterize(imu, g=G)
    q = c.to_profile(base=P)
    assert abs(q.accel_noise_density / NA - 1) < 0.1 and abs(q.gyro_noise_density / NG - 1) < 0.1
    assert abs(q.accel_bias_instability / 2e-3 - 1) < 0.3 and abs(q.gyro_bias_instability / 1e-4 - 1) < 0.3
    assert 30 < q.accel_bias_tau < 120 and 30 < q.gyro_bias_tau < 120
    assert q.accel_rate_random_walk == 0.0 and q.sources["accel_bias_tau"].startswith("measured")
    e = sim.truth.errors
    assert np.all(np.abs(c.gyro.bias - e.gyro_bias) < 3 * c.gyro.bias_se)
    assert np.all(np.abs(c.accel.bias - e.accel_bias) < 3 * c.accel.bias_se)


def test_handling_at_the_ends_is_trimmed():
    rng = np.random.default_rng(19)
    n = int(600 * FS)
    imu = static_imu(white(rng, n, NA), white(rng, n, NG))
    a, w = imu.accel.copy(), imu.gyro.copy()
    a[: int(20 * FS)] += 2.0 * rng.standard_normal((int(20 * FS), 3))  # putting it down
    w[-int(15 * FS):] += 1.0 * rng.standard_normal((int(15 * FS), 3))  # picking it up
    c = C.characterize(ImuData(imu.t, a, w, None, {"source": "x"}), g=G)
    assert any(w.code == "handling-trimmed" and w.message.startswith("trimmed handling") for w in c.warnings)
    assert 555 <= c.duration_s <= 565
    assert np.allclose(c.to_json_dict()["accel_noise_density_mps2_rthz"], NA, rtol=0.1)


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=15, deadline=None)
@given(
    b=st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3),
    s=st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3),
    seed=st.integers(0, 2**31),
)
def test_calibration_is_exact_on_noise_free_rests(b, s, seed):
    rng = np.random.default_rng(seed)
    Rs = FACES + [Rotation.from_rotvec(v).as_matrix() for v in rng.normal(0, 1.0, (2, 3))]
    chunks = []
    for R in Rs:
        f = (R.T @ np.array([0, 0, G])) * (1 + np.array(s)) + np.array(b)
        chunks += [np.tile(f, (300, 1)), f + 1.5 * rng.standard_normal((100, 3))]
    a = np.vstack(chunks)
    w = np.zeros_like(a)
    moving = np.concatenate([np.r_[np.zeros(300), np.ones(100)] for _ in Rs]).astype(bool)
    w[moving] = rng.standard_normal((moving.sum(), 3))
    cal = C.calibrate_multiposition(ImuData(np.arange(len(a)) / FS, a, w, None, {}), g=G, model="diag")
    assert np.allclose(cal.accel_bias, b, atol=1e-7)
    assert np.allclose(np.diag(cal.accel_T), 1 / (1 + np.array(s)), atol=1e-8)


@pytest.mark.statistical
def test_calibration_sigmas_are_consistent_with_errors():
    z = []
    for seed in range(20):
        rng = np.random.default_rng(300 + seed)
        s, b = rng.normal(0, 0.01, 3), rng.normal(0, 0.05, 3)
        cal = C.calibrate_multiposition(multipose(rng, FACES, np.diag(1 + s), b, np.zeros(3)), g=G)
        z.append(np.r_[(cal.accel_bias - b) / cal.accel_bias_sigma, (np.diag(cal.accel_T) - 1 / (1 + s)) / np.diag(cal.accel_T_sigma)])
    zs = np.std(z, axis=0)
    assert np.all((zs > 0.5) & (zs < 1.6)), zs  # std of 20 z-scores: +-16 %


def test_white_noise_through_jittered_resampled_smartphone_streams():
    """Two jittered clocks resampled onto one base (as real exports are) and quantised: the white
    level read off the -1/2 slope stays within 5 % of sqrt(N^2 + q^2 / (12 fs))."""
    imu_mod = pytest.importorskip("phonenav.imu")
    if not hasattr(imu_mod, "simulate_imu"):
        pytest.skip("simulate_imu not available")
    from phonenav.motion import Truth

    class Still:
        duration = 1800.0

        def sample(self, t):
            n = len(t)
            z = np.zeros((n, 3))
            return Truth(np.asarray(t), z, z, z, np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), z)

    P = imu_mod.preset("smartphone")
    imu = imu_mod.simulate_imu(Still(), P, np.random.default_rng(20))
    d = C.characterize(imu, g=G).to_json_dict()
    for key, N, q in (("accel_noise_density_mps2_rthz", P.accel_noise_density, P.accel_resolution),
                      ("gyro_noise_density_radps_rthz", P.gyro_noise_density, P.gyro_resolution)):
        expect = math.sqrt(N**2 + q**2 / (12 * FS))
        assert np.all(np.abs(np.array(d[key]) / expect - 1) < 0.05), (key, d[key], expect)


# ----------------------------------------------------------------- what the record and the reader show


def test_white_noise_has_no_gauss_markov_model_not_a_tiny_T():
    """Pure white noise: no Gauss-Markov bump anywhere, so it is 'not estimated' (None), never T ~ 1 sample."""
    rng = np.random.default_rng(40)
    n = int(1200 * FS)
    y = white(rng, n, NA, dim=1)[:, 0]
    r = C.allan_deviation(y, FS)
    f = C.allan_fit(r.tau, r.adev, r.edf, name="accel x")
    assert f.gm_sigma is None and f.gm_tau is None
    assert "gauss-markov-not-estimated" in [m.code for m in f.messages]
    c = C.characterize(static_imu(white(rng, n, NA), white(rng, n, NG)), g=G)
    said = [w for w in c.warnings if w.code == "gauss-markov-not-estimated"]
    assert [w.message.split(":")[0] for w in said] == ["accelerometer x, y, z", "gyro x, y, z"]  # said once per sensor
    from phonenav.imu import preset

    base = preset("smartphone")
    p = c.to_profile()
    assert p.accel_bias_tau == base.accel_bias_tau and p.sources["accel_bias_tau"] == base.sources["accel_bias_tau"]


@pytest.mark.slow
@pytest.mark.statistical
def test_gauss_markov_still_fitted_when_present():
    """A Gauss-Markov bias (sigma 3e-4, tau 60 s) under white noise, eight seeded 1 h records.

    Over 24 other seeds one record's fit has log(tau) sd 0.46 (tau 28-124 s, mean 55 s) and sigma
    sd 4.3e-5 (mean 3.06e-4): the median tau of eight lies within 60 s x exp(+-3 x 1.25 x
    0.46 / sqrt(8)) = 33-111 s and the mean sigma within 3e-4 +- 3 x 4.3e-5 / sqrt(8)."""
    taus, sigmas = [], []
    for seed in range(41, 49):
        rng = np.random.default_rng(seed)
        n = int(3600 * FS)
        y = white(rng, n, NA, dim=1)[:, 0] + gauss_markov(rng, n, 3e-4, 60.0, dim=1)[:, 0]
        r = C.allan_deviation(y, FS)
        f = C.allan_fit(r.tau, r.adev, r.edf)
        assert f.gm_tau is not None and f.gm_sigma is not None, seed
        taus.append(f.gm_tau)
        sigmas.append(f.gm_sigma)
    assert 33.0 < np.median(taus) < 111.0, taus
    assert 2.54e-4 < np.mean(sigmas) < 3.46e-4, sigmas


def test_spikes_and_gyro_bias_step_are_flagged():
    rng = np.random.default_rng(42)
    n = int(900 * FS)
    gyro = white(rng, n, NG)
    step = np.radians(0.05)  # deg/s: an OS re-calibration of the gyro bias
    gyro[int(400 * FS):, 1] += step
    accel = white(rng, n, NA)
    for i in (int(100 * FS), int(250 * FS), int(700 * FS)):
        accel[i, 0] += 0.5  # m/s^2 glitches
    c = C.characterize(static_imu(accel, gyro), g=G)
    codes = [w.code for w in c.warnings]
    assert codes.count("bias-step") == 1
    step_notice = next(w for w in c.warnings if w.code == "bias-step")
    assert "gyro" in step_notice.message and "t = 40" in step_notice.message
    spikes = next(w for w in c.warnings if w.code == "spikes")
    assert spikes.message.startswith("3 spike sample(s) in the accelerometer")
    # found where they are, with the size of the step
    steps = C.find_steps(static_imu(accel, gyro).gyro, FS)
    assert len(steps) == 1 and abs(steps[0][0] / FS - 400.0) <= 2.0
    assert abs(steps[0][1][1] - step) < 0.2 * step


def test_clean_record_has_no_spikes_or_steps():
    rng = np.random.default_rng(43)
    n = int(900 * FS)
    imu = static_imu(white(rng, n, NA) + flicker(rng, n, BA), white(rng, n, NG) + flicker(rng, n, BG))
    assert C.find_spikes(imu.accel, FS).size == 0 and C.find_spikes(imu.gyro, FS).size == 0
    assert C.find_steps(imu.accel, FS) == [] and C.find_steps(imu.gyro, FS) == []


def test_reader_notes_and_warnings_are_reported():
    rng = np.random.default_rng(44)
    n = int(120 * FS)
    imu = static_imu(white(rng, n, NA), white(rng, n, NG))
    imu.notice("units-guessed", "Gyroscope.csv: no gyroscope unit given; 95th percentile |w| = 0.3 -> read as deg/s")
    imu.meta["notes"] = ["took Gyroscope.csv (of 2 gyroscope files: Gyroscope.csv, GyroscopeUncalibrated.csv)"]
    c = C.characterize(imu, g=G)
    by_code = {w.code: w for w in c.warnings}
    assert "read as deg/s" in by_code["units-guessed"].message
    assert by_code["recording-note"].severity == "info" and "of 2 gyroscope files" in by_code["recording-note"].message


def test_unknown_gravity_is_said():
    rng = np.random.default_rng(45)
    n = int(120 * FS)
    c = C.characterize(static_imu(white(rng, n, NA), white(rng, n, NG)))
    assert any("latitude unknown" in m for m in c.notes)
    assert abs(c.accel.bias[2] - (G - 9.8062)) < 1e-3


# ------------------------------------------------------------------ what was detected is left out

FS5 = 200.0
NA5 = np.array([1.2e-3, 1.5e-3, 1.8e-3])  # per-axis densities, (m/s^2)/sqrt(Hz) and rad/s/sqrt(Hz)
NG5 = np.array([1.0e-4, 1.2e-4, 0.9e-4])


def nexus_like(seed, seconds=21.0, step_dps=1.0, spikes=6):
    """A phone lying still for 21 s at 200 Hz: white noise, a few spikes in both sensors (0.5-1 m/s^2,
    0.05-0.1 rad/s), and a bias step of ``step_dps`` on the gyro y axis somewhere in the middle third."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS5)
    a = np.array([0.05, -0.1, G]) + NA5 * math.sqrt(FS5) * rng.standard_normal((n, 3))
    w = np.array([1e-3, -2e-3, 5e-4]) + NG5 * math.sqrt(FS5) * rng.standard_normal((n, 3))
    for y, size in ((a, 0.5), (w, 0.05)):
        idx = rng.choice(np.arange(int(FS5), n - int(FS5)), spikes, replace=False)
        y[idx, rng.integers(0, 3, spikes)] += rng.choice([-1, 1], spikes) * size * rng.uniform(1, 2, spikes)
    i_step = int(rng.uniform(0.35, 0.65) * n)
    w[i_step:, 1] += math.radians(step_dps)
    return ImuData(np.arange(n) / FS5, a, w, None, {"source": "nexus-like"}), i_step


@pytest.mark.parametrize("seed", range(4))
def test_nexus_like_spikes_and_step_are_left_out_of_the_noise_density(seed):
    imu, i_step = nexus_like(seed)
    c = C.characterize(imu, g=G)
    assert np.all(np.abs(np.array(c.accel.arr("white")) / NA5 - 1) < 0.10)
    assert np.all(np.abs(np.array(c.gyro.arr("white")) / NG5 - 1) < 0.10)
    raw = c.before_cleaning  # the same estimators over the record as it is: the spikes inflate them
    worst = max(np.max(np.array(raw["accel"].arr("white")) / NA5), np.max(np.array(raw["gyro"].arr("white")) / NG5))
    assert worst > 1.15
    cl = c.cleaning
    assert cl["accel"].spike_samples == 6 and cl["gyro"].spike_samples == 6 and cl["accel"].steps == []
    (t_step, size), = cl["gyro"].steps
    assert abs(t_step - i_step / FS5) < 0.1 and abs(size[1] / math.radians(1.0) - 1) < 0.05
    before, after = c.gyro.pieces
    jump = after.mean - before.mean
    assert abs(jump[1] - math.radians(1.0)) < 3 * math.hypot(before.mean_se[1], after.mean_se[1])
    assert np.all(np.abs(jump[[0, 2]]) < 3 * np.hypot(before.mean_se, after.mean_se)[[0, 2]])
    assert {w.code for w in c.warnings} >= {"spikes", "bias-step", "cleaning-changed-figures"}
    p = c.to_profile()  # the profile carries the cleaned numbers and says so
    assert p.gyro_noise_density == max(c.gyro.arr("white"))
    assert p.sources["gyro_noise_density"] == "measured (after cleaning: 6 spike sample(s) replaced, split at 1 bias step(s), 1.0 s left out)"
    d = c.to_json_dict()
    assert d["before_cleaning"]["gyro_noise_density_radps_rthz"] == [float(v) for v in raw["gyro"].arr("white")]
    assert [s["t_s"] for s in d["cleaning"]["gyro"]["steps"]] == [t_step] and len(d["cleaning"]["gyro"]["pieces"]) == 2


def test_a_large_gyro_step_is_not_taken_for_motion():
    imu, _ = nexus_like(7, step_dps=5.0, spikes=0)
    c = C.characterize(imu, g=G)  # a 5 deg/s step inflates the 1-s window holding it: still not motion
    assert len(c.cleaning["gyro"].steps) == 1 and np.all(np.abs(np.array(c.gyro.arr("white")) / NG5 - 1) < 0.10)


@pytest.mark.slow
def test_long_record_bias_instability_is_not_wrecked_by_a_step(two_hours):
    """Two hours of white + flicker noise; a 0.2 deg/s gyro bias step at 40 % and accelerometer
    glitches added: the cleaned figures are those of the same noise without them."""
    imu, clean = two_hours
    gyro, accel = imu.gyro.copy(), imu.accel.copy()
    gyro[int(0.4 * len(imu)):, 1] += math.radians(0.2)
    for i in (100_000, 300_000, 555_555):
        accel[i, 0] += 0.5
    c = C.characterize(ImuData(imu.t, accel, gyro, None, {"source": "sim"}), g=G)
    for s in ("accel", "gyro"):
        new, ref = getattr(c, s), getattr(clean, s)
        assert np.allclose(new.arr("white"), ref.arr("white"), rtol=0.01)
        assert np.allclose(new.arr("bias_instability"), ref.arr("bias_instability"), rtol=0.10)
    assert np.all(np.abs(np.array(c.gyro.arr("bias_instability")) / BG - 1) < 0.30)
    new, ref, raw = c.gyro.allan[1], clean.gyro.allan[1], c.before_cleaning["gyro"].allan[1]
    m = len(new.tau)  # the pieces are shorter than the record: fewer octaves of tau
    assert m >= len(ref.tau) - 1 and np.allclose(new.adev, ref.adev[:m], rtol=0.15)
    assert raw.adev[m - 1] > 3 * new.adev[m - 1]  # left in, the step wrecks the long taus
    assert not c.raw_differs("gyro", "white")


@pytest.mark.slow
def test_clean_record_is_not_changed_by_cleaning(two_hours):
    imu, c = two_hours
    assert c.before_cleaning is None and not any(s.changed for s in c.cleaning.values())
    off = C.characterize(imu, g=G, config=C.CharacterizeConfig(clean=False))
    for s in ("accel", "gyro"):
        for attr in ("white", "bias_instability", "gm_sigma"):
            assert getattr(c, s).arr(attr) == getattr(off, s).arr(attr)
        assert np.array_equal(getattr(c, s).bias, getattr(off, s).bias)
    assert c.to_profile().sources["accel_noise_density"] == "measured"


def test_a_bump_is_cut_out():
    rng = np.random.default_rng(46)
    n = int(600 * FS)
    a, w = white(rng, n, NA), white(rng, n, NG)
    imu0 = static_imu(a.copy(), w.copy())
    k = np.arange(int(300 * FS), int(300.6 * FS))
    a[k, 0] += 1.0 * np.sin(2 * np.pi * 8 * k / FS)  # a knock on the table: 0.6 s of ringing
    c, ref = C.characterize(static_imu(a, w), g=G), C.characterize(imu0, g=G)
    assert "brief-disturbance" in [x.code for x in c.warnings]
    assert 2.0 <= c.cleaning["accel"].left_out_s <= 4.0
    assert np.allclose(c.accel.std, ref.accel.std, rtol=0.01)
    assert np.allclose(c.accel.arr("white"), ref.accel.arr("white"), rtol=0.03)
    assert c.before_cleaning["accel"].std[0] > 1.2 * c.accel.std[0]


def test_temperature_slope_is_not_fooled_by_a_bias_step():
    """The temperature rises steadily; the gyro (no temperature dependence) steps a third of the way:
    with one intercept per piece its slope is not significant, as it should be."""
    rng = np.random.default_rng(47)
    n = int(1200 * FS)
    t = np.arange(n) / FS
    temp = 25 + 5 * t / t[-1]
    w = white(rng, n, NG)
    w[n // 3:, 0] += math.radians(0.05)
    imu = static_imu(white(rng, n, NA), w, temperature=temp)
    c = C.characterize(imu, g=G)
    assert not c.temperature.gyro_significant.any()
    one = C.temperature_regression(imu)  # one intercept: the step reads as a temperature effect ...
    assert abs(one.gyro_coeff[0]) > 20 * c.temperature.gyro_sigma[0]
    assert one.gyro_sigma[0] > 10 * c.temperature.gyro_sigma[0]  # ... only its sigma, inflated by the step, hides it


def test_low_passed_white_noise_density():
    """A phone's anti-alias low-pass makes the shortest taus' Allan deviation rise: the density is
    read on the -1/2 slope beyond it."""
    from scipy.signal import butter

    rng = np.random.default_rng(48)
    b, a = butter(2, 20.0 / (FS5 / 2))
    y = lfilter(b, a, 1e-3 * math.sqrt(FS5) * rng.standard_normal(int(600 * FS5)))
    r = C.allan_deviation(y, FS5)
    assert r.adev[1] > r.adev[0]  # the low-pass shows
    assert abs(C.allan_fit(r.tau, r.adev, r.edf).white / 1e-3 - 1) < 0.05


def test_pooled_allan_deviation_matches_allantools_and_pools_pieces():
    import allantools

    rng = np.random.default_rng(49)
    x = rng.standard_normal(5000)
    taus = C.octave_taus(5000, FS)
    _, ad, _, n = allantools.oadev(x, rate=FS, data_type="freq", taus=taus)
    r = C.allan_deviation(x, FS, taus)
    assert np.allclose(r.adev, ad, rtol=1e-12) and np.array_equal(r.n, n)
    # two pieces with a level between them: the pooled deviation is that of the pieces, not of the jump
    y = np.concatenate([x[:2500], x[2500:] + 100.0])
    p = C.allan_deviation_pieces([y[:2500], y[2500:]], FS, taus[:6])
    ss = [np.array([allantools.oadev(q, rate=FS, data_type="freq", taus=[t])[1][0] ** 2
                    * allantools.oadev(q, rate=FS, data_type="freq", taus=[t])[3][0] for q in (x[:2500], x[2500:])]) for t in taus[:6]]
    cnt = [sum(2501 - 2 * int(round(t * FS)) for _ in range(2)) for t in taus[:6]]
    assert np.allclose(p.adev, np.sqrt([s.sum() / c for s, c in zip(ss, cnt)]), rtol=1e-10)


def test_allan_fit_says_a_gauss_markov_rise_in_words_with_units():
    """An exact white + Gauss-Markov curve (T = 1000 s) over two hours of taus: the fit recovers it,
    and the message gives the wandering bias with its unit."""
    tau = C.octave_taus(int(7200 * FS), FS)
    adev = C.model_adev(tau, 2e-4, 3e-4, 1000.0)
    f = C.allan_fit(tau, adev, np.maximum(7200 / tau / 2, 1), name="accel x", display=(1e6 / 9.80665, "ug"))
    assert f.gm_sigma == pytest.approx(3e-4, rel=1e-6) and f.gm_tau == pytest.approx(1000.0, rel=1e-6)
    (m,) = f.messages
    assert m.code == "allan-rise-is-gauss-markov" and "wanders by 30.6 ug (1-sigma) with a correlation time of 1e+03 s" in m.message


def test_characterize_config_is_validated():
    with pytest.raises(ValueError, match="step_sigma"):
        C.CharacterizeConfig(step_sigma=0)
    with pytest.raises(ValueError, match="step_guard_s"):
        C.CharacterizeConfig(step_guard_s=-1.0)
    with pytest.raises(ValueError, match="show_raw_above"):
        C.CharacterizeConfig(show_raw_above=float("nan"))
