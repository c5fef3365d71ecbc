"""Rests around moves the gyro cannot see (issue 11: a forgotten stop, no hand wobble).

A box measured with no wobble moves the phone by pure translation: the gyro reads noise only,
the window test hardly sees a slow move, and its candidates run from one rest through the move
into the next. The reference test's first pass took the mean over those candidates as the rest
value; the move's acceleration pulled it off, whole rests failed and never came back (4 or 5 of 6
rests found, with or without a long first or last rest). The first pass now takes a median."""

import numpy as np
import pytest
from scipy import stats

from phonenav import imu as imum
from phonenav import motion
from phonenav.measure import MeasureConfig, measure
from phonenav.rests import RestConfig, detect_rests, rest_statistic
from phonenav.rests import detector
from phonenav.rests._windows import _csum, _moving_sum, _samples, _segments, _window_bounds

PROFILE = imum.preset("smartphone")
SIZE = (0.40, 0.30, 0.20)


def _box(seed, first, last, wobble_deg):
    """The box of issue 11: 6 rests of U(1.6, 3) s but the first and last, moves of U(1.2, 2.8) s."""
    rng = np.random.default_rng(seed)
    rd = rng.uniform(1.6, 3.0, 6)
    rd[0], rd[-1] = first, last
    m = motion.box(*SIZE, move_durations=rng.uniform(1.2, 2.8, 5), rest_durations=rd,
                   wobble=np.radians([wobble_deg] * 3), wobble_cycles=1.0)
    return m, imum.simulate_imu(m, PROFILE, rng)


def _edge_errors(rests, m):
    """Detected minus true time (s) of every rest boundary next to a move."""
    R = np.array([[r.t_start, r.t_end] for r in rests])
    return np.concatenate([R[1:, 0] - m.rests[1:, 0], R[:-1, 1] - m.rests[:-1, 1]])


def test_candidates_spanning_a_move_keep_both_rests():
    """Seed 0 without wobble: the window test's candidates hold whole moves (checked), yet all 6
    rests come out, each boundary next to a move within 50 ms of the truth (measured: 28 ms)."""
    m, d = _box(0, 2.0, 2.0, 0.0)
    cfg = RestConfig()
    st = rest_statistic(d, cfg)
    cand = detector._candidates(d, cfg, st.noise)[-1]
    spans = [(d.t[a], d.t[b - 1]) for a, b in _segments(cand)]
    crossed = [k for k, (s, e) in enumerate(m.moves) if any(a < s and b > e for a, b in spans)]
    assert crossed, "the precondition (a candidate holding a whole move) no longer holds"
    rests = detect_rests(d, cfg)
    assert len(rests) == 6
    assert np.abs(_edge_errors(rests, m)).max() < 0.05


def test_median_reference_statistic_is_about_chi2_3_under_rest():
    """A still phone (white noise): the first pass's ``D`` has mean ~3 and chi2(3) tails (the
    median's variance taken as pi/2 that of a mean; measured 2.92; 0.94, 1.0 and 1.09 times p)."""
    from phonenav.motion import Truth

    rng = np.random.default_rng(12)
    n = 30000
    t = np.arange(n) / 100.0
    z = np.zeros((n, 3))
    truth = Truth(t, z, z, z, np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), z, rests=np.array([[0.0, t[-1]]]))
    d = imum.simulate(truth, PROFILE, rng).imu
    st = rest_statistic(d, profile=PROFILE)
    F = detector.gyro_compensated_accel(d, st.noise.gyro_bias)
    m = _samples(RestConfig().ref_window_s, d.rate_hz, 2)
    short = _window_bounds(n, m)
    sums = (_moving_sum(_csum(F), *short), _moving_sum(_csum(np.ones(n)), *short))
    D = detector._robust_reference_statistic(F, st.noise.sigma_accel, sums, np.ones(n, bool), m, 200)[300:-300]
    assert abs(D.mean() - 3.0) < 0.15
    for p in (0.1, 0.01, 0.001):
        assert 0.6 * p < np.mean(D > stats.chi2.isf(p, 3)) < 1.5 * p, p


@pytest.mark.slow
@pytest.mark.parametrize("wobble_deg", [0.0, 2.0])
@pytest.mark.parametrize("first,last", [(2.0, 600.0), (60.0, 2.0), (60.0, 600.0)])
def test_a_forgotten_stop_with_and_without_wobble(first, last, wobble_deg):
    """600 s on the floor corner, 60 s on A, or both; no wobble (found 3-4 of 6 rests, refused)
    or 2 deg: all 6 rests, the long one reaching the recording's end, every boundary next to a
    move within 60 ms of the truth (measured, seed 0: 28 ms without wobble, 54 ms with: there the
    detector takes the slow end of the move), and L, W, H within 3 sigma and 4 mm."""
    m, d = _box(0, first, last, wobble_deg)
    res = measure(d, "box", MeasureConfig(profile=PROFILE))
    r = res.rests
    assert len(r.rests) == 6 and r.n_corners == 6
    assert r.rests[0].i_start == 0 and r.rests[-1].i_end == len(d)
    assert np.abs(_edge_errors(r.rests, m)).max() < (0.035 if wobble_deg == 0 else 0.06)
    for q, v in zip(("length", "width", "height"), SIZE):
        e = getattr(res, q) - v
        assert abs(e) < 3 * getattr(res, q + "_sigma") and abs(e) < 4e-3, (q, e)
    assert res.reliable


def test_short_rests_without_wobble():
    """Rests of U(1.0, 1.6) s, moves of U(1.2, 2.8) s, sides U(0.1, 0.6) m, no wobble: every one of
    10 boxes gives its 6 rests (before the median first pass: none of 20 did). No rest reaches
    more than 50 ms into a move (measured 37 ms), none begins or ends more than 0.12 s inside the
    true rest (measured 101 ms: the slow end of a move onto the floor corner)."""
    into, inside = 0.0, 0.0
    for seed in range(10):
        rng = np.random.default_rng(300 + seed)
        m = motion.box(*rng.uniform(0.1, 0.6, 3), move_durations=rng.uniform(1.2, 2.8, 5),
                       rest_durations=rng.uniform(1.0, 1.6, 6))
        d = imum.simulate_imu(m, PROFILE, rng)
        rests = detect_rests(d)
        assert len(rests) == 6, seed
        e = _edge_errors(rests, m)
        starts, ends = e[:5], e[5:]
        into = max(into, -starts.min(), ends.max())
        inside = max(inside, starts.max(), -ends.min())
    assert into < 0.05 and inside < 0.12, (into, inside)
