"""find_rests: one call for everything about rests (issue 9), and the rest items of issue 11:
a local velocity check that never cascades, rejected still periods reported, rests restored on
their own evidence where no count decides, long first/last rests used up to the move."""

import dataclasses

import numpy as np
import pytest

from phonenav import imu as imum
from phonenav import motion
from phonenav.motion import Truth
from phonenav.rests import (RestConfig, estimate_noise, find_rests, group_jolts, noise_from_data,
                            refine_rests, trim_rests)

PROFILE = imum.preset("smartphone")


def _codes(result):
    return [n.code for n in result.notices]


def test_find_rests_bundles_detection_jolts_and_zupt_intervals():
    rng = np.random.default_rng(11)
    m = motion.realistic("box", (0.4, 0.3, 0.2), rng)
    d = imum.simulate_imu(m, PROFILE, rng)
    r = find_rests(d, profile=PROFILE, n_expected=6, exact=True)
    assert len(r.rests) == len(r.zupt_rests) == len(r.zupt_sigma) == 6
    np.testing.assert_allclose([[x.t_start, x.t_end] for x in r.rests], m.rests, atol=0.15)
    # ZUPT intervals: the detector's rests refined, then 0.1 s kept from every move
    want = trim_rests(refine_rests(d, list(r.rests)), d.t)
    assert [(x.i_start, x.i_end) for x in r.zupt_rests] == [(x.i_start, x.i_end) for x in want]
    assert all(z.i_start >= x.i_start and z.i_end <= x.i_end for z, x in zip(r.zupt_rests, r.rests))
    assert r.groups == tuple((k,) for k in range(6)) and r.corners == tuple(range(6)) and not r.jolts
    assert r.velocity_check and not r.rejected and not r.notices
    # the noise: the profile's sigmas; the data's own estimate carried next to it
    assert r.noise.source == "profile" and r.noise_data.source == "data"
    assert r.noise.sigma_accel == pytest.approx(estimate_noise(d, profile=PROFILE).sigma_accel, rel=1e-12)
    assert r.noise_data.sigma_accel == pytest.approx(noise_from_data(d).sigma_accel, rel=1e-12)
    assert r.profile is PROFILE  # not noisier than the profile: left alone
    assert r.spans(d.t[0]) == [[x.t_start - d.t[0], x.t_end - d.t[0]] for x in r.rests]


def test_find_rests_adapts_a_too_quiet_profile_once_and_says_so():
    sim = dataclasses.replace(PROFILE, accel_noise_density=2.5 * PROFILE.accel_noise_density)
    rng = np.random.default_rng(12)
    m = motion.realistic("rectangle", (0.4, 0.3), rng)
    d = imum.simulate_imu(m, sim, rng)
    r = find_rests(d, profile=PROFILE, n_expected=5, exact=True)
    assert _codes(r) == ["noise-above-profile"]
    assert r.profile.accel_noise_density == pytest.approx(sim.accel_noise_density, rel=0.15)
    assert r.profile.gyro_noise_density == PROFILE.gyro_noise_density
    assert len(r.rests) == 5
    off = find_rests(d, profile=PROFILE, adapt_noise=False)
    assert off.profile is PROFILE and "noise-above-profile" not in _codes(off)


def test_jolts_are_grouped_into_one_corner_with_its_longest_rest():
    from phonenav.rests import Rest

    t = np.arange(1000) / 100.0
    d = imum.simulate_imu(Truth(t, *(np.zeros((1000, 3)),) * 3, np.broadcast_to(np.eye(3), (1000, 3, 3)).copy(),
                                np.zeros((1000, 3))), PROFILE, np.random.default_rng(1))
    rests = [Rest(0.0, 1.99, 0, 200, 1.0), Rest(2.2, 4.99, 220, 500, 1.0), Rest(6.0, 7.99, 600, 800, 1.0)]
    r = find_rests(d, profile=PROFILE, rests=rests)
    assert r.groups == ((0, 1), (2,)) == tuple(map(tuple, group_jolts(rests)))
    assert r.corners == (1, 2)  # the longer of the split rest
    assert len(r.jolts) == 1 and (r.jolts[0].t_start, r.jolts[0].t_end, r.jolts[0].group) == (1.99, 2.2, 0)


# ------------------------------------------------------------------------- the velocity check

def _path_run(seed, bias_mult, n=20):
    prof = dataclasses.replace(PROFILE, accel_bias_sigma=bias_mult * PROFILE.accel_bias_sigma)
    rng = np.random.default_rng(500 + seed)
    pts = np.cumsum(rng.uniform(-0.3, 0.3, (n, 3)) * [1, 1, 0.3], axis=0)
    m = motion.realistic("path", points=pts, rng=rng)
    return m, imum.simulate_imu(m, prof, rng)


def test_velocity_check_does_not_cascade_after_a_doubtful_rest():
    """A 50 mg (per axis) accelerometer bias turning with the phone makes single rest-to-rest
    tests fail. Comparing each rest with the last ACCEPTED one, 11, 10 and 7 of these 20 rests
    were dropped (seeds 0, 1, 5, measured); the local check keeps every rest."""
    for seed in (0, 1, 5):
        m, d = _path_run(seed, 10.0)
        r = find_rests(d, profile=PROFILE)
        assert len(r.rests) == len(m.rests) == 20, seed
        mids = np.array([(x.t_start + x.t_end) / 2 for x in r.rests])
        assert np.all((mids > m.rests[:, 0]) & (mids < m.rests[:, 1]))
        assert not r.rejected


def _pause_truth(v0=0.1, cruise_s=0.6, rate=100.0):
    """1-D moves along x (R = I): rests of 2 s; the second move accelerates to ``v0`` m/s in 0.5 s,
    cruises ``cruise_s`` at constant speed (a still accelerometer and gyro, at speed), then stops
    in 0.5 s; the others are 0.2 m minimum-jerk moves of 1.5 s."""
    fine = 10
    segs = [("rest", 2.0), ("mj", 1.5, 0.2), ("rest", 2.0), ("up", 0.5), ("cruise", cruise_s), ("down", 0.5),
            ("rest", 2.0), ("mj", 1.5, -0.25), ("rest", 2.0), ("mj", 1.5, 0.15), ("rest", 2.0)]
    acc, rests, t0 = [], [], 0.0
    for s in segs:
        n = int(round(s[1] * rate * fine))
        u = (np.arange(n) + 0.5) / n
        T = s[1]
        if s[0] == "rest":
            a = np.zeros(n)
            rests.append([t0, t0 + T])
        elif s[0] == "mj":
            a = s[2] * motion.minjerk(u)[2] / T**2
        elif s[0] == "up":
            a = v0 * motion.minjerk(u)[1] / T
        elif s[0] == "down":
            a = -v0 * motion.minjerk(u)[1] / T
        else:
            a = np.zeros(n)
        acc.append(a)
        t0 += T
    a = np.concatenate(acc)
    dtf = 1.0 / (rate * fine)
    v = np.cumsum(a) * dtf
    p = np.cumsum(v) * dtf
    k = slice(fine // 2, None, fine)
    N = len(a[k])
    z = np.zeros((N, 3))
    A, V, P = z.copy(), z.copy(), z.copy()
    A[:, 0], V[:, 0], P[:, 0] = a[k], v[k], p[k]
    t = np.arange(N) / rate
    return Truth(t, P, V, A, np.broadcast_to(np.eye(3), (N, 3, 3)).copy(), z.copy(), rests=np.array(rests))


def test_pause_at_speed_is_rejected_reported_and_later_rests_kept():
    truth = _pause_truth()
    for seed in range(3):
        d = imum.simulate_imu(truth, PROFILE, np.random.default_rng(seed))
        r = find_rests(d, profile=PROFILE)
        np.testing.assert_allclose([[x.t_start, x.t_end] for x in r.rests], truth.rests, atol=0.15)
        assert len(r.rejected) == 1
        bad = r.rejected[0]
        assert bad.reason == "velocity" and 5.8 < bad.t_start < bad.t_end < 6.8  # the cruise: 6.0-6.6 s
        assert "rest-rejected" in _codes(r) and "rest-restored" not in _codes(r)
        msg = next(n.message for n in r.notices if n.code == "rest-rejected")
        assert " s (velocity)" in msg
        # without the check the cruise is taken for a rest
        off = find_rests(d, RestConfig(p_velocity=0.0), profile=PROFILE)
        assert len(off.rests) == 6


@pytest.mark.parametrize("shape", ["box", "path"])
def test_still_rest_dropped_by_the_check_comes_back(shape):
    """The rest at C fails the velocity check with both neighbours while they agree with each
    other (a glitch: the accelerometer reads 0.1 m/s^2 more over the first half of the move into C
    and 0.1 m/s^2 less over the second half of the move out of it; over B -> D they cancel). A box
    retries without the check (its count decides), a path takes C back because it is clearly
    still for over 1 s; both say so. With neither, C is dropped and reported."""
    m = motion.box(0.4, 0.3, 0.2, move_durations=2.0, rest_durations=2.5)
    d = imum.simulate_imu(m, PROFILE, np.random.default_rng(21))
    (_, e2), (s4, _) = m.rests[1], m.rests[3]
    a = d.accel.copy()
    a[(d.t >= e2 + 0.05) & (d.t < e2 + 1.05), 0] += 0.1
    a[(d.t >= s4 - 1.05) & (d.t < s4 - 0.05), 0] -= 0.1
    d = dataclasses.replace(d, accel=a, meta=dict(d.meta))
    exact = shape == "box"
    r = find_rests(d, profile=PROFILE, n_expected=6 if exact else 2, exact=exact)
    np.testing.assert_allclose([[x.t_start, x.t_end] for x in r.rests], m.rests, atol=0.15)
    assert not r.rejected
    if exact:
        assert "velocity-check-off" in _codes(r) and not r.velocity_check
    else:
        assert "rest-restored" in _codes(r) and r.velocity_check
    noretry = find_rests(d, profile=PROFILE, n_expected=None, still_s=np.inf)
    assert len(noretry.rests) == 5 and len(noretry.rejected) == 1
    assert noretry.rejected[0].t_start == pytest.approx(m.rests[2, 0], abs=0.15)
    assert noretry.rejected[0].reason == "velocity" and "rest-rejected" in _codes(noretry)


# ------------------------------------------------------------------------ long first/last rests

def _long_rest_box(seed, first, last):
    from phonenav.measure import MeasureConfig, measure

    rng = np.random.default_rng(700 + seed)
    rd = rng.uniform(1.6, 3.0, 6)
    rd[0], rd[-1] = first, last
    m = motion.box(0.4, 0.3, 0.2, move_durations=rng.uniform(1.2, 2.8, 5), rest_durations=rd,
                   wobble=np.radians([2.0, 2.0, 2.0]), wobble_cycles=1.0)
    d = imum.simulate_imu(m, PROFILE, rng)
    res = measure(d, "box", MeasureConfig(profile=PROFILE))
    r = res.rests
    # the ZUPT reaches the recording's ends, and within 0.25 s of the move from a long rest
    assert r.zupt_rests[0].t_start == r.rests[0].t_start and r.zupt_rests[-1].t_end == r.rests[-1].t_end
    if first > 10:
        assert m.rests[0, 1] - r.zupt_rests[0].t_end < 0.25
    if last > 10:
        assert r.zupt_rests[-1].t_start - m.rests[-1, 0] < 0.25
    e = np.array([res.length, res.width, res.height]) - [0.4, 0.3, 0.2]
    return e, np.array([res.length_sigma, res.width_sigma, res.height_sigma])


def test_long_first_rest_is_used_up_to_the_move():
    """A user who forgot to start: 60 s on A. The refinement compared the rest's edges with its
    middle, and the bias wander made it cut ~15 s next to the move (A->B error 2.9 mm, sigma
    2.7 mm for seed 0, measured); now the ZUPT reaches the move and the sides stay honest."""
    for seed in range(2):
        e, s = _long_rest_box(seed, 60.0, 2.0)
        assert np.all(np.abs(e) < 3 * s) and s[0] < 1.5e-3, (seed, e, s)


def test_long_last_rest_changes_nothing():
    """600 s on the last corner gave a height of metres; 120 s now gives the sides of the same
    run with a 2.5 s last rest (the same noise during the moves) to within 0.3 sigma."""
    for seed in range(2):
        e_long, s = _long_rest_box(seed, 2.0, 120.0)
        e_short, _ = _long_rest_box(seed, 2.0, 2.5)
        assert np.all(np.abs(e_long - e_short) < 0.3 * s), (seed, e_long, e_short, s)


def test_one_zupt_window_per_rest_and_the_filter_takes_them():
    """``RestResult.windows``: one record per rest carrying what the parallel tuples carry; the
    filter given the windows is the filter given the intervals and the per-rest lists, to the bit."""
    from phonenav.eskf import run_filter

    rng = np.random.default_rng(12)
    m = motion.realistic("box", size=(0.3, 0.2, 0.1), rng=rng, tremor_m=(3e-4, 6e-4))
    d = imum.simulate_imu(m, PROFILE, rng)
    found = find_rests(d, profile=PROFILE, n_expected=9, exact=True)
    w = found.windows
    assert len(w) == len(found.rests) > 0
    assert [x.zupt for x in w] == list(found.zupt_rests) and [x.rest for x in w] == list(found.rests)
    assert [x.sigma for x in w] == list(found.zupt_sigma) and [x.hold_variance for x in w] == list(found.hold_variance)
    assert any(x.sigma is not None for x in w)  # the tremor made some rests hand-held
    a = run_filter(d, w, PROFILE, impacts=found.impacts)
    b = run_filter(d, list(found.zupt_rests), PROFILE, impacts=found.impacts, zupt_sigma=found.zupt_sigma,
                   zupt_velocity=found.zupt_velocity)
    assert np.array_equal(a.p, b.p) and np.array_equal(a.corner_cov, b.corner_cov)
