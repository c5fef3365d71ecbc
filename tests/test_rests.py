"""Rest detection on simulated phone runs (smartphone preset), static noise and a foot-like gait."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst
from scipy import stats

from phonenav import imu as imum
from phonenav import motion
from phonenav.motion import Truth
from phonenav.rests import (RestConfig, detect_rests, rest_problems, rest_statistic,
                            summarize)

PROFILE = imum.preset("smartphone")
TOL = 0.15  # s, boundary tolerance against motion.rests


def _case(seed):
    """Rectangles and boxes: slow level moves without wobble, mixed, fast, wobbly and tilted."""
    rng = np.random.default_rng(seed)
    shape = "box" if seed % 2 else "rectangle"
    kind = seed % 4
    if kind == 0:  # 0.1-0.15 m in 2.5-3 s, no wobble, no heading change, no bulge
        size = rng.uniform(0.1, 0.15, 3)
        kw = dict(move_range=(2.5, 3.0), wobble_deg=(0.0, 0.0), heading_deg=0.0,
                  bulge_side_m=(0.0, 0.0), bulge_up_m=(0.0, 0.0))
    elif kind == 1:
        size, kw = rng.uniform(0.1, 0.6, 3), dict(move_range=(1.0, 3.0))
    elif kind == 2:
        size, kw = rng.uniform(0.3, 0.6, 3), dict(move_range=(1.0, 1.5))
    else:
        size, kw = rng.uniform(0.1, 0.3, 3), dict(move_range=(2.0, 3.0), wobble_deg=(1.0, 2.0), tilt_deg=3.0)
    m = motion.realistic(shape, size, rng, **kw)
    return m, imum.simulate_imu(m, PROFILE, rng)


def _match(rests, true_rests):
    det = np.array([[r.t_start, r.t_end] for r in rests]).reshape(-1, 2)
    errs = []
    for a, b in true_rests:
        ov = (det[:, 0] < b) & (det[:, 1] > a)
        assert ov.sum() == 1, f"true rest [{a:.2f}, {b:.2f}] matched by {ov.sum()} detections"
        errs += [det[ov][0, 0] - a, det[ov][0, 1] - b]
    assert len(det) == len(true_rests), f"{len(det)} rests detected, {len(true_rests)} true"
    return np.array(errs)


@pytest.mark.slow
@pytest.mark.statistical
def test_realistic_rectangles_and_boxes_all_rests_found_within_tolerance():
    errs = []
    for seed in range(56):
        m, d = _case(seed)
        rests = detect_rests(d, profile=PROFILE)
        e = _match(rests, m.rests)
        assert np.abs(e).max() <= TOL, f"seed {seed}: boundary errors {np.round(e, 3)}"
        assert all(0.0 <= r.confidence <= 1.0 for r in rests)
        for r in rests:
            assert d.t[r.i_start] == r.t_start and d.t[r.i_end - 1] == r.t_end
        errs.append(e)
    e = np.abs(np.concatenate(errs))
    assert np.median(e) < 0.02 and np.quantile(e, 0.95) < 0.08


def test_sine_profile_and_quarter_turns():
    for seed in range(8):
        rng = np.random.default_rng(200 + seed)
        L, W, H = rng.uniform(0.1, 0.6, 3)
        m = motion.box(L, W, H, move_durations=rng.uniform(1, 3, 5), rest_durations=rng.uniform(1.5, 3, 6),
                       profile="sine", heading_changes=np.radians(90.0))
        d = imum.simulate_imu(m, PROFILE, rng)
        e = _match(detect_rests(d, profile=PROFILE), m.rests)
        assert np.abs(e).max() <= TOL, f"seed {seed}: {np.round(e, 3)}"


def test_slow_level_move_is_invisible_to_the_accelerometer_norm_but_detected():
    # 0.1 m in 3 s without wobble: the norm of f changes by |a|^2/(2g) ~ 2e-4 m/s^2 only
    m = motion.rectangle(0.1, 0.1, move_durations=3.0, rest_durations=2.0)
    d = imum.simulate_imu(m, PROFILE, np.random.default_rng(7))
    tr = m.truth()
    dnorm = np.abs(np.linalg.norm(tr.specific_force(), axis=1) - 9.81).max()
    assert dnorm < 1e-3 < 0.5 * PROFILE.accel_noise_density * 10
    e = _match(detect_rests(d, profile=PROFILE), m.rests)
    assert np.abs(e).max() <= TOL


def _static_sim(n, rng, rate=100.0):
    t = np.arange(n) / rate
    z = np.zeros((n, 3))
    truth = Truth(t, z, z, z, np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), z,
                  rests=np.array([[0.0, t[-1]]]))
    return imum.simulate(truth, PROFILE, rng)


def _static(n, rng, rate=100.0):
    return _static_sim(n, rng, rate).imu


def test_static_record_is_one_rest_covering_it():
    d = _static(6000, np.random.default_rng(3))
    for prof in (PROFILE, None):
        rests = detect_rests(d, profile=prof)
        assert len(rests) == 1
        assert rests[0].i_start == 0 and rests[0].i_end == len(d)
        assert rests[0].confidence > 0.9
    assert rest_problems(d, rests, expected=1, require_ends=True) == []


def test_window_statistic_false_alarm_rate_matches_chi2():
    # white noise (a Truth input: one clock, no resampling) -> T_k ~ chi2(6n - 3)
    d = _static(60000, np.random.default_rng(11))
    st = rest_statistic(d, profile=PROFILE)
    inner = st.dof == st.dof.max()
    assert abs(np.mean(st.T[inner] / st.dof[inner]) - 1.0) < 0.02
    for p in (0.1, 0.01, 0.001):
        rate = np.mean(st.T[inner] > stats.chi2.isf(p, st.dof[inner]))
        assert 0.6 * p < rate < 1.5 * p, (p, rate)


def test_reference_statistic_is_chi2_3_under_rest():
    d = _static(30000, np.random.default_rng(12))
    st = rest_statistic(d, profile=PROFILE)
    D = st.D[300:-300]  # full windows
    assert abs(D.mean() - 3.0) < 0.15
    for p in (0.1, 0.01):
        assert 0.6 * p < np.mean(D > stats.chi2.isf(p, 3)) < 1.5 * p


def test_phone_that_never_rests_yields_no_rest():
    rng = np.random.default_rng(5)
    pts = rng.uniform(-0.3, 0.3, size=(12, 3))
    m = motion.scenario(pts, move_durations=1.2, rest_durations=0.0,
                        wobble=np.radians([3.0, 3.0, 3.0]), wobble_cycles=1.5)
    d = imum.simulate_imu(m, PROFILE, rng)
    rests = detect_rests(d, profile=PROFILE)
    assert rests == []
    probs = rest_problems(d, rests, expected=5)
    assert len(probs) == 1 and "never rests" in probs[0]
    s = summarize(d, rests)
    assert s.n_rests == 0 and s.rest_time_s == 0.0 and not s.starts_at_rest
    # without a profile the quietest windows are not at rest: capped noise, a warning, no rest
    st = rest_statistic(d)
    assert not st.rest_mask.any()
    probs = rest_problems(d, detect_rests(d), noise=st.noise)
    assert "never rests" in probs[0] and "implausibly high" in probs[1]


def test_foot_preset_finds_short_stances():
    # gait-like: 0.7 m strides in 0.6 s with a 0.1 m lift and a 25 deg pitch swing, stances 0.1-0.5 s
    rng = np.random.default_rng(2)
    n = 20
    pts = np.column_stack([0.7 * np.arange(n), np.zeros(n), np.zeros(n)])
    stance = rng.uniform(0.1, 0.5, n)
    m = motion.scenario(pts, move_durations=0.6, rest_durations=stance, bulge=[0.0, 0.0, 0.1],
                        wobble=np.radians([0.0, 25.0, 0.0]), wobble_cycles=1.0)
    prof = imum.preset("smartphone")
    prof.output_rate_hz = prof.accel_rate_hz = prof.gyro_rate_hz = 200.0
    d = imum.simulate_imu(m, prof, rng)
    rests = detect_rests(d, RestConfig.foot(), profile=prof)
    e = _match(rests, m.rests)
    assert np.abs(e).max() <= 0.02, np.round(e, 3)
    assert np.median(np.abs(e)) <= 0.005
    # the phone defaults drop such short rests
    assert len(detect_rests(d, profile=prof)) < n


def test_problems_report_counts():
    m, d = _case(1)
    rests = detect_rests(d, profile=PROFILE)
    assert rest_problems(d, rests, expected=len(m.rests), require_ends=True) == []
    msg = rest_problems(d, rests[:3], expected=6)
    assert msg and "found 3 rests" in msg[0] and "needs 6" in msg[0]
    s = summarize(d, rests)
    assert s.n_rests == len(m.rests) and s.starts_at_rest and s.ends_at_rest
    assert s.longest_motion_s == pytest.approx(np.diff(m.moves, axis=1).max(), abs=0.3)


def test_noise_estimated_from_data_matches_profile():
    from phonenav.rests import estimate_noise
    sa = PROFILE.accel_noise_density * 10.0
    sg = np.hypot(PROFILE.gyro_noise_density * 10.0, PROFILE.gyro_resolution / np.sqrt(12))
    # white (one clock) and resampled (two jittered clocks, interpolated) static records
    white_sim = _static_sim(20000, np.random.default_rng(4))
    white, white_errors = white_sim.imu, white_sim.truth.errors
    m = motion.rectangle(0.1, 0.1, move_durations=1.0, rest_durations=[150.0, 0, 0, 0, 1.0])
    resampled_sim = imum.simulate(m, PROFILE, np.random.default_rng(4))
    resampled = resampled_sim.imu
    for d in (white, resampled):
        nz = estimate_noise(d)
        assert nz.source == "data" and not nz.warnings
        assert nz.sigma_accel == pytest.approx(sa, rel=0.12)
        assert nz.sigma_gyro == pytest.approx(sg, rel=0.12)
        # the quiet-window median leans to a quantisation level; the refined bias does not
        st = rest_statistic(d)
        assert st.rest_mask[d.t < 149].mean() > 0.99
        errors = resampled_sim.truth.errors if d is resampled else white_errors
        true_bias = errors.gyro_bias_series[st.rest_mask].mean(axis=0)
        se = sg / np.sqrt(st.rest_mask.sum())  # white-noise standard error of the mean
        assert np.all(np.abs(st.noise.gyro_bias - true_bias) < 5 * se + 1e-5)


@settings(max_examples=60, deadline=None)
@given(n=hst.integers(1, 60), w=hst.integers(1, 30), seed=hst.integers(0, 10**6))
def test_moving_sum_equals_direct_window_sums(n, w, seed):
    from phonenav.rests import _csum, _moving_sum, _window_bounds
    x = np.random.default_rng(seed).normal(size=(n, 3))
    lo, hi = _window_bounds(n, w)
    got = _moving_sum(_csum(x), lo, hi)
    want = np.array([x[a:b].sum(axis=0) for a, b in zip(lo, hi)])
    assert np.allclose(got, want, atol=1e-12)
    assert np.all(hi - lo >= min(n, w) - w // 2) and np.all(hi - lo <= w)


def test_realistic_runs_without_profile():
    errs = []
    for seed in range(100, 124):
        m, d = _case(seed)
        e = _match(detect_rests(d), m.rests)
        assert np.abs(e).max() <= TOL, f"seed {seed}: boundary errors {np.round(e, 3)}"
        errs.append(e)
    assert np.median(np.abs(np.concatenate(errs))) < 0.06


def test_rest_statistic_is_vectorised_and_consistent_with_direct_sums():
    m, d = _case(3)
    st = rest_statistic(d, profile=PROFILE)
    from phonenav.rests import gyro_compensated_accel
    F = gyro_compensated_accel(d, st.noise.gyro_bias)
    wb = d.gyro - st.noise.gyro_bias
    w = 10
    for k in (0, 3, 500, len(d) // 2, len(d) - 1):
        lo, hi = max(0, k - w // 2), min(len(d), k - w // 2 + w)
        Fs = F[lo:hi]
        T = ((Fs - Fs.mean(0)) ** 2).sum() / st.noise.sigma_accel**2 + (wb[lo:hi] ** 2).sum() / st.noise.sigma_gyro**2
        assert st.T[k] == pytest.approx(T, rel=1e-9)
        assert st.dof[k] == 6 * (hi - lo) - 3
    assert st.rest_mask.dtype == bool and st.rest_mask.shape == d.t.shape
