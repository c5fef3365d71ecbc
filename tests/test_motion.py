"""Tests of the analytic trajectory generator (phonenav.motion)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phonenav import motion as mo
from phonenav.frames import euler_rate_matrix, euler_to_dcm, rot_z, skew, so3_exp


def full_scenario(profile="minjerk"):
    """Everything switched on: heading, oscillating wobble, bulge, tilt, non-level start."""
    W = [[0, 0, 0], [0.4, 0, 0], [0.4, 0.3, 0.05], [0, 0.3, 0], [0, 0, -0.2]]
    return mo.scenario(
        W, [1.5, 2.0, 1.3, 2.5], [1.0, 2.0, 0.5, 1.7, 2.2], profile=profile,
        heading_changes=[0.1, -0.05, 0.08, -0.12],
        wobble=np.radians([[3, -4, 5], [2, 2, -1], [-5, 1, 3], [4, -3, 2]]),
        wobble_cycles=[[0.5, 1.0, 2.0], [0, 0, 0], [1.5, 0.7, 1.1], [2.0, 0.3, 1.0]],
        wobble_phase=[[0.3, -1.0, 2.0], [0, 0, 0], [1.0, 0.2, -0.5], [0, 0, 1.0]],
        bulge=[[0, 0.02, 0.01], [-0.015, 0, 0.005], [0, -0.01, 0.0], [0.01, 0.01, 0]],
        tilt=np.radians([4.0, -6.0]), initial_attitude=np.radians([2.0, -1.5, 30.0]),
    )


def random_times(motion, n, seed):
    return np.sort(np.random.default_rng(seed).uniform(-0.5, motion.duration + 0.5, n))


@pytest.mark.parametrize("profile", ["minjerk", "sine"])
def test_v_and_a_are_derivatives_of_p_and_v(profile):
    m = full_scenario(profile)
    t = random_times(m, 4000, 1)
    h = 1e-5
    c, lo, hi = m.sample(t), m.sample(t - h), m.sample(t + h)
    np.testing.assert_allclose((hi.p - lo.p) / (2 * h), c.v, atol=1e-8)
    np.testing.assert_allclose((hi.v - lo.v) / (2 * h), c.a, atol=1e-8)
    assert np.abs(c.v).max() > 0.2 and np.abs(c.a).max() > 0.3


@pytest.mark.parametrize("profile", ["minjerk", "sine"])
def test_dR_dt_equals_R_S_w(profile):
    m = full_scenario(profile)
    t = random_times(m, 4000, 2)
    h = 1e-5
    c, lo, hi = m.sample(t), m.sample(t - h), m.sample(t + h)
    np.testing.assert_allclose((hi.R - lo.R) / (2 * h), c.R @ skew(c.w_b), atol=1e-8)
    assert np.abs(c.w_b).max() > 0.1
    np.testing.assert_allclose(c.R @ np.swapaxes(c.R, 1, 2), np.broadcast_to(np.eye(3), c.R.shape), atol=1e-14)


def test_euler_rates_match_frames_T():
    """Wobble only: d(euler)/dt = T(phi, theta) w_b with T from phonenav.frames."""
    m = mo.scenario([[0, 0, 0], [0.3, 0.1, 0]], 2.0, 1.0, wobble=np.radians([6, -5, 4]), wobble_cycles=1.2)
    t = np.linspace(1.01, 2.99, 300)
    h = 1e-6
    e = m.sample(t).euler()
    de = (m.sample(t + h).euler() - m.sample(t - h).euler()) / (2 * h)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", euler_rate_matrix(e[:, 0], e[:, 1]), m.sample(t).w_b), de, atol=1e-8)
    assert np.abs(de).max() > 0.05


def test_integrating_w_b_reproduces_R():
    """Midpoint exponential-map product R_{k+1} = R_k exp(S(w(t_k + dt/2)) dt) over the whole run."""
    m = full_scenario()
    dt = 2e-4
    t = np.arange(0.0, m.duration + dt / 2, dt)
    tr = m.sample(t)
    steps = so3_exp(m.sample(t[:-1] + dt / 2).w_b * dt)
    R = tr.R[0].copy()
    err = 0.0
    for k in range(len(steps)):
        R = R @ steps[k]
        if k % 500 == 499:
            err = max(err, np.abs(R - tr.R[k + 1]).max())
    err = max(err, np.abs(R - tr.R[-1]).max())
    assert err < 1e-7


def test_seed_square_exact():
    tr = mo.seed_square_truth()
    assert tr.t.shape == (1601,) and tr.t[0] == 0.0 and tr.t[-1] == 16.0
    np.testing.assert_array_equal(tr.t, np.arange(1601) / 100.0)
    expect = {0: (0, 0, 0), 2: (0.3, 0, 0), 4: (0.3, 0, 0), 6: (0.3, 0.3, 0), 8: (0.3, 0.3, 0),
              10: (0, 0.3, 0), 12: (0, 0.3, 0), 14: (0, 0, 0), 16: (0, 0, 0)}
    for sec, p in expect.items():
        np.testing.assert_array_equal(tr.p[100 * sec], p)
    np.testing.assert_array_equal(tr.rests, [[2, 4], [6, 8], [10, 12], [14, 16]])
    np.testing.assert_array_equal(tr.corners, [[0.3, 0, 0], [0.3, 0.3, 0], [0, 0.3, 0], [0, 0, 0]])
    np.testing.assert_array_equal(tr.R, np.broadcast_to(np.eye(3), (1601, 3, 3)))
    np.testing.assert_array_equal(tr.w_b, 0.0)
    np.testing.assert_array_equal(tr.v[0], 0.0)
    np.testing.assert_array_equal(tr.a[0], 0.0)
    # The seed's formulas along each side: a = f sin(w tau), v = (f/w)(1 - cos w tau), ...
    f, w = 0.3 * np.pi / 2, np.pi
    for start, axis, sign in [(0, 0, 1), (4, 1, 1), (8, 0, -1), (12, 1, -1)]:
        i = slice(100 * start, 100 * start + 200)
        tau = tr.t[i] - start
        np.testing.assert_allclose(tr.a[i, axis], sign * f * np.sin(w * tau), atol=1e-14)
        np.testing.assert_allclose(tr.v[i, axis], sign * (f / w) * (1 - np.cos(w * tau)), atol=1e-14)
        p0 = tr.p[100 * start, axis]
        np.testing.assert_allclose(tr.p[i, axis], p0 + sign * (f / w) * (tau - np.sin(w * tau) / w), atol=1e-14)
        np.testing.assert_array_equal(tr.a[i, 1 - axis], 0.0)
    assert mo.SEED_F == pytest.approx(0.4712, abs=1e-4)
    # Ideal accelerometer of the flat seed phone: f_b = a + [0, 0, g].
    np.testing.assert_allclose(tr.specific_force(), tr.a + [0, 0, 9.81], atol=1e-15)


def test_rectangle_and_box_corners_and_rests():
    r = mo.rectangle(0.5, 0.3, move_durations=1.5, rest_durations=2.0)
    np.testing.assert_array_equal(r.corners, [[0, 0, 0], [0.5, 0, 0], [0.5, 0.3, 0], [0, 0.3, 0], [0, 0, 0]])
    assert r.rests.shape == (5, 2) and r.duration == pytest.approx(5 * 2.0 + 4 * 1.5)
    np.testing.assert_allclose(np.diff(r.rests, axis=1), 2.0)
    np.testing.assert_allclose(r.rests[1:, 0] - r.rests[:-1, 1], 1.5)
    assert r.meta["shape"] == "rectangle"
    b = mo.box(0.5, 0.3, 0.2, rest_durations=[1, 2, 3, 2, 1, 2])
    assert b.rests.shape == (6, 2) and b.meta["shape"] == "box"
    np.testing.assert_array_equal(b.corners[-1], [0, 0, -0.2])
    np.testing.assert_array_equal(b.corners[:5], r.corners)
    np.testing.assert_allclose(np.diff(b.rests, axis=1)[:, 0], [1, 2, 3, 2, 1, 2])
    tr = b.truth(50.0)
    assert tr.rests.shape == (6, 2) and tr.corners.shape == (6, 3)
    assert mo.polygon([[0, 0], [1, 0], [0, 1]]).corners.shape == (4, 3)
    np.testing.assert_array_equal(mo.polygon([[0, 0], [1, 0], [0, 1]]).corners[-1], [0, 0, 0])
    assert mo.path([[0, 0, 0], [1, 0, 0]]).rests.shape == (2, 2)


def test_rests_are_still():
    m = mo.realistic("box", (0.4, 0.3, 0.2), np.random.default_rng(5), tilt_deg=5.0)
    for (t0, t1), c, R in zip(m.rests, m.corners, m.rest_attitudes):
        t = np.linspace(t0, t1, 201)
        tr = m.sample(t)
        np.testing.assert_array_equal(tr.v, 0.0)
        np.testing.assert_array_equal(tr.a, 0.0)
        np.testing.assert_array_equal(tr.w_b, 0.0)
        np.testing.assert_array_equal(tr.p, np.broadcast_to(c, tr.p.shape))
        np.testing.assert_allclose(tr.R, np.broadcast_to(R, tr.R.shape), atol=1e-15)
        assert m.at_rest(t).all()
    # ... and the phone moves in between.
    mid = m.moves.mean(axis=1)
    assert not m.at_rest(mid).any()
    assert np.all(np.linalg.norm(m.sample(mid).v, axis=1) > 0.05)


def test_wobble_returns_to_rest_attitude():
    W = [[0, 0, 0], [0.3, 0, 0], [0.3, 0.3, 0]]
    m = mo.scenario(W, 2.0, 1.0, wobble=np.radians([5, -4, 3]), wobble_cycles=1.3, wobble_phase=0.4)
    during = m.sample(np.linspace(*m.moves[0], 401))
    assert np.degrees(np.abs(during.euler()).max(axis=0)).min() > 1.5
    for (t0, t1) in m.moves:
        end = m.sample(np.array([t1 - 1e-7, t1]))
        np.testing.assert_allclose(end.R, np.broadcast_to(np.eye(3), (2, 3, 3)), atol=1e-12)
        np.testing.assert_allclose(end.w_b, 0.0, atol=1e-9)
        start = m.sample(np.array([t0, t0 + 1e-7]))
        np.testing.assert_allclose(start.R, np.broadcast_to(np.eye(3), (2, 3, 3)), atol=1e-12)
    # With heading changes the rest attitude is R_z(sum of changes so far).
    m = mo.scenario(W, 2.0, 1.0, heading_changes=[0.2, -0.5], wobble=np.radians([3, 3, 3]))
    np.testing.assert_allclose(m.sample(m.rests.mean(axis=1)).R, rot_z(np.array([0.0, 0.2, -0.3])), atol=1e-15)


def test_minjerk_and_sine_profiles_endpoints():
    for prof in (mo.minjerk, mo.sine_profile, mo.bump):
        s0, s1 = prof(np.array([0.0])), prof(np.array([1.0]))
        np.testing.assert_allclose([s0[1], s0[2], s1[1], s1[2]], 0.0, atol=1e-14)
    for prof in (mo.minjerk, mo.sine_profile):
        assert prof(0.0)[0] == 0.0 and prof(1.0)[0] == pytest.approx(1.0, abs=1e-16)
        assert prof(0.5)[0] == pytest.approx(0.5, abs=1e-15)
    assert mo.bump(0.5)[0] == 1.0 and mo.bump(0.0)[0] == 0.0 and mo.bump(1.0)[0] == 0.0
    # Min-jerk peak speed 15/8 of the mean, at mid-move; peak acceleration 10/sqrt(3) at u = 1/2 -+ sqrt(3)/6.
    assert mo.minjerk(0.5)[1] == pytest.approx(15 / 8)
    assert mo.minjerk(0.5 - np.sqrt(3) / 6)[2] == pytest.approx(10 / np.sqrt(3))
    m = mo.path([[0, 0, 0], [1.0, 0, 0]], move_durations=2.0, rest_durations=1.0)
    np.testing.assert_allclose(m.sample(np.array([2.0])).v, [[15 / 16, 0, 0]])
    near = m.sample(np.array([1.0 + 1e-6, 3.0 - 1e-6]))
    np.testing.assert_allclose(near.v, 0.0, atol=1e-9)
    np.testing.assert_allclose(near.a, 0.0, atol=1e-4)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 1.0), st.sampled_from(["minjerk", "sine", "bump"]))
def test_profile_derivatives(u, name):
    fn = {"minjerk": mo.minjerk, "sine": mo.sine_profile, "bump": mo.bump}[name]
    h = 1e-6
    s, ds, dds = fn(u)
    assert (fn(u + h)[0] - fn(u - h)[0]) / (2 * h) == pytest.approx(float(ds), abs=1e-7)
    assert (fn(u + h)[1] - fn(u - h)[1]) / (2 * h) == pytest.approx(float(dds), abs=1e-6)


def test_tilted_scene_rotates_corners_keeps_sides():
    tilt = np.radians([10.0, -7.0])
    flat = mo.box(0.5, 0.3, 0.2)
    tb = mo.box(0.5, 0.3, 0.2, tilt=tilt)
    Rt = euler_to_dcm(np.array([tilt[0], tilt[1], 0.0]))
    np.testing.assert_allclose(tb.corners, flat.corners @ Rt.T, atol=1e-15)
    sides = lambda c: np.linalg.norm(np.diff(c, axis=0), axis=1)
    np.testing.assert_allclose(sides(tb.corners), sides(flat.corners), atol=1e-15)
    np.testing.assert_allclose(sides(flat.corners), [0.5, 0.3, 0.5, 0.3, 0.2], atol=1e-15)
    assert np.abs(tb.corners[:, 2]).max() > 0.03
    # The phone lies on the table: body z is the table normal; at rest f_b = R^T [0, 0, g].
    tr = tb.sample(tb.rests.mean(axis=1))
    np.testing.assert_allclose(tr.R[:, :, 2], np.broadcast_to(Rt[:, 2], (6, 3)), atol=1e-15)
    np.testing.assert_allclose(tr.specific_force(), np.broadcast_to(Rt.T @ [0, 0, 9.81], (6, 3)), atol=1e-13)


def test_realistic_ranges_and_reproducible():
    for seed in range(5):
        m = mo.realistic("box", (0.4, 0.3, 0.2), np.random.default_rng(seed), tilt_deg=4.0)
        assert m.rests.shape == (6, 2)
        md = np.diff(m.moves, axis=1)[:, 0]
        rd = np.diff(m.rests, axis=1)[:, 0]
        assert np.all((md >= 1.2) & (md <= 2.8)) and np.all((rd >= 1.6) & (rd <= 3.0))
        assert np.all(np.abs(np.degrees(np.diff(m.headings))) <= 5.0)
        assert np.all((np.abs(m.wobble) >= np.radians(1.0) - 1e-15) & (np.abs(m.wobble) <= np.radians(5.0)))
        assert m.duration == pytest.approx(md.sum() + rd.sum())
        # Bulge: the path leaves the straight line by at most ~2.2 cm and comes back at the corners.
        t = np.linspace(0, m.duration, 5000)
        tr = m.sample(t)
        k = np.clip(np.searchsorted(m.moves[:, 0], t, side="right") - 1, 0, 4)
        P0, P1 = m.waypoints[k], m.waypoints[k + 1]
        d = (P1 - P0) / np.linalg.norm(P1 - P0, axis=1)[:, None]
        off = tr.p - P0
        perp = off - np.sum(off * d, axis=1)[:, None] * d
        dev = np.linalg.norm(perp, axis=1)
        assert 0.002 < dev.max() < np.hypot(0.02, 0.01) + 1e-9
        np.testing.assert_allclose(np.linalg.norm(np.diff(m.corners, axis=0), axis=1),
                                   [0.4, 0.3, 0.4, 0.3, 0.2], atol=1e-14)
    a = mo.realistic("rectangle", (0.4, 0.3), np.random.default_rng(42)).truth()
    b = mo.realistic("rectangle", (0.4, 0.3), np.random.default_rng(42)).truth()
    c = mo.realistic("rectangle", (0.4, 0.3), np.random.default_rng(43)).truth()
    assert a.rests.shape == (5, 2)
    for x, y in [(a.t, b.t), (a.p, b.p), (a.R, b.R), (a.w_b, b.w_b), (a.rests, b.rests)]:
        np.testing.assert_array_equal(x, y)
    assert a.t.shape != c.t.shape or not np.array_equal(a.p, c.p)
    with pytest.raises(TypeError):
        mo.realistic("box")


def test_sample_at_jittered_times_matches_grid_and_vectorised():
    m = full_scenario()
    tr = m.truth(100.0)
    assert tr.t[1] - tr.t[0] == pytest.approx(0.01) and tr.t[-1] <= m.duration
    idx = np.arange(0, len(tr.t), 37)
    one = [m.sample(np.array([tr.t[i]])) for i in idx]
    np.testing.assert_array_equal(np.vstack([o.p for o in one]), tr.p[idx])
    np.testing.assert_array_equal(np.concatenate([o.R for o in one]), tr.R[idx])
    jit = tr.t + np.random.default_rng(0).normal(0, 1e-3, len(tr.t))
    js = m.sample(jit)
    np.testing.assert_allclose(js.p, tr.p + tr.v * (jit - tr.t)[:, None], atol=1e-5)
    # Outside [0, duration] the phone rests at the first / last waypoint.
    out = m.sample(np.array([-1.0, m.duration + 1.0]))
    np.testing.assert_array_equal(out.p, m.waypoints[[0, -1]])
    np.testing.assert_allclose(out.R, m.rest_attitudes[[0, -1]], atol=1e-15)


def test_bad_input_raises():
    with pytest.raises(ValueError):
        mo.scenario([[0, 0, 0]], 1.0, 1.0)
    with pytest.raises(ValueError):
        mo.scenario([[0, 0, 0], [1, 0, 0]], 0.0, 1.0)
    with pytest.raises(ValueError):
        mo.scenario([[0, 0, 0], [1, 0, 0]], 1.0, [1.0, 1.0, 1.0])
    with pytest.raises(ValueError):
        mo.scenario([[0, 0, 0], [1, 0, 0]], profile="cubic")


# ------------------------------------------------------------------------------ hand artefacts


def _finite_difference_consistent(m, t, tol_v, tol_a):
    tr = m.sample(t)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(tr.p, dt, axis=0)[1:-1], tr.v[1:-1], atol=tol_v)
    np.testing.assert_allclose(np.gradient(tr.v, dt, axis=0)[1:-1], tr.a[1:-1], atol=tol_a)
    return tr


def test_hand_held_rests_tremor_amplitude_frequency_and_drift():
    rng = np.random.default_rng(3)
    m = mo.realistic("rectangle", (0.4, 0.3), rng, rest_range=(2.5, 3.0), tremor_m=(0.3e-3, 1e-3),
                     tremor_hz=(5.0, 10.0), drift_m=1e-3)
    pert = m.perturbations[-1]
    assert np.all((pert.amplitude >= 0.3e-3) & (pert.amplitude <= 1e-3))
    assert np.all((pert.frequency >= 5.0) & (pert.frequency <= 10.0))
    np.testing.assert_allclose(np.linalg.norm(pert.drift, axis=1), 1e-3)
    t = np.arange(0.0, m.duration, 1e-4)
    _finite_difference_consistent(m, t, 2e-6, 3e-4)
    t = np.arange(0.0, m.duration, 1e-3)
    tr = m.sample(t)
    for k, (a, b) in enumerate(m.rests):
        # the middle of each rest, away from the fades: tremor at the drawn frequency and amplitude
        mid = (t > a + 0.3) & (t < b - 0.3)
        x = tr.p[mid, 0] - m.corners[k, 0]
        x = x - pert.drift[k, 0] * mo.bump((t[mid] - a) / (b - a))[0]
        f = np.fft.rfftfreq(x.size, 1e-3)
        spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
        assert f[np.argmax(spec)] == pytest.approx(pert.frequency[k, 0], abs=0.6)
        assert np.max(np.abs(x)) == pytest.approx(pert.amplitude[k, 0], rel=0.02)
        # the mean position over the rest is off the corner by the drift's mean (bump mean = 64 B(4,4))
        assert np.all(np.abs(tr.p[mid].mean(axis=0) - m.corners[k]) < 1.5e-3)
    # moves are untouched: at the rest boundaries the perturbation is zero with zero velocity
    dp, dv, _ = pert.displacement(m.rests.ravel())
    np.testing.assert_allclose(dp, 0.0, atol=1e-12)
    np.testing.assert_allclose(dv, 0.0, atol=1e-12)


def test_clack_lift_drop_and_impact_peak():
    rng = np.random.default_rng(4)
    base = mo.realistic("box", (0.4, 0.3, 0.2), np.random.default_rng(4))
    m = mo.realistic("box", (0.4, 0.3, 0.2), rng, clack_lift_m=0.010, clack_peak_g=14.0)
    clack = m.perturbations[0]
    g = 9.81
    # free fall from 10 mm minus the stopping distance, then a half-sine stop exactly at the corner
    assert clack.impact_speed == pytest.approx(np.sqrt(2 * g * (0.010 - clack.delta)), rel=1e-12)
    assert clack.pulse_s == pytest.approx(np.pi * clack.impact_speed / (2 * 14 * 9.80665))
    assert 0.004 < clack.pulse_s < 0.006 and 0.4 < clack.impact_speed < 0.45
    for (c0, c1), k in zip(clack.impact_windows, range(1, len(m.rests))):
        tt = np.linspace(c0 - 0.06, c1 + 0.01, 4001)
        tr = m.sample(tt)
        assert tr.a[:, 2].max() == pytest.approx(14 * 9.80665, rel=1e-4)
        assert tr.p[tt < c0 - 0.055, 2].max() - m.corners[k, 2] == pytest.approx(0.010, abs=2e-4)
        after = tt >= c1
        np.testing.assert_allclose(tr.p[after], np.broadcast_to(m.corners[k], tr.p[after].shape), atol=1e-9)
        np.testing.assert_allclose(tr.v[after], 0.0, atol=1e-12)
        assert m.rests[k, 0] == pytest.approx(base.rests[k, 0] + clack.fall_s + clack.pulse_s)
    # v and p are the integrals of a (a steps where the fall starts: integrate, do not differentiate)
    from scipy.integrate import cumulative_trapezoid

    t = np.arange(m.moves[0, 0], clack.impact_windows[0, 1] + 0.1, 1e-5)  # the lift, fall and first impact
    tr = m.sample(t)
    v = tr.v[0] + cumulative_trapezoid(tr.a, t, axis=0, initial=0.0)
    np.testing.assert_allclose(v, tr.v, atol=2e-4)  # trapezoid across a step of g: <= g dt per step
    p = tr.p[0] + cumulative_trapezoid(tr.v, t, axis=0, initial=0.0)
    np.testing.assert_allclose(p, tr.p, atol=2e-5)


def test_clack_clips_at_the_accelerometer_range_and_loses_velocity():
    """The accelerometer output over an impact is the interval mean of the specific force clipped
    at +-8 g: the velocity it integrates to falls short of the true impact speed by the clipped part."""
    from phonenav import imu

    m = mo.realistic("box", (0.4, 0.3, 0.2), np.random.default_rng(5), clack_lift_m=0.010, clack_peak_g=14.0)
    prof = imu.preset("ideal")
    fs8 = 8 * 9.81
    prof = imu.SensorProfile(accel_full_scale=fs8, accel_rate_hz=400.0, gyro_rate_hz=400.0, output_rate_hz=400.0)
    sim = imu.simulate(m, prof, 0)
    s = sim.truth.streams
    assert s.accel[:, 2].max() <= fs8 + 1e-9
    clack = m.perturbations[0]
    c0, c1 = clack.impact_windows[0]
    A, tau = 14 * 9.80665, clack.pulse_s
    # analytic: the kinematic half-sine plus gravity, clipped at 8 g, integrated over the pulse
    x = np.linspace(0.0, tau, 200001)
    f = np.minimum(A * np.sin(np.pi * x / tau) + 9.81, fs8)
    dv_clipped = np.trapezoid(f - 9.81, x)
    near = (s.t_accel > c0 - 0.01) & (s.t_accel < c1 + 0.01)
    dv_output = np.sum(s.accel[near, 2] - 9.81) / 400.0
    fall_seen = c0 - (s.t_accel[near][0] - 0.5 / 400.0)  # free fall (f = 0) inside the summed intervals
    assert dv_output == pytest.approx(dv_clipped - 9.81 * fall_seen, abs=2e-3)
    assert dv_clipped < 0.8 * clack.impact_speed  # ~1/3 of the impact's velocity change is clipped away


def test_pose_recordings_for_characterize_and_calibrate():
    """simulate --still / --poses: what calibrate recovers is the simulated phone's error."""
    from phonenav import imu
    from phonenav.characterize import calibrate_multiposition

    m = mo.poses(12)
    assert len(m.rests) == 12 and m.duration == pytest.approx(12 * 4.0 + 11 * 2.0)
    up = np.einsum("kji,j->ki", m.attitudes, [0.0, 0.0, 1.0])  # body up-vector per pose
    assert len({tuple(np.round(u, 6)) for u in up}) == 12
    tr = m.sample(np.arange(0.0, m.duration, 0.01))
    np.testing.assert_allclose(tr.p, 0.0)
    # turning between poses: integrating w_b reproduces the next pose
    from phonenav.frames import so3_exp

    t = np.arange(m.rests[0, 1], m.rests[1, 0] + 1e-9, 1e-4)
    w = m.sample(t).w_b
    R = m.attitudes[0].copy()
    for k in range(t.size - 1):
        R = R @ so3_exp(0.5 * (w[k] + w[k + 1]) * 1e-4)
    np.testing.assert_allclose(R, m.attitudes[1], atol=1e-6)
    prof = imu.SensorProfile(accel_noise_density=1e-4, accel_scale_sigma=0.01, accel_misalignment_sigma=5e-3,
                             accel_bias_sigma=0.3, gyro_bias_sigma=1e-3)
    sim = imu.simulate(m, prof, 8)
    cal = calibrate_multiposition(sim.imu, g=9.81)
    np.testing.assert_allclose(cal.accel_bias, sim.truth.errors.accel_bias, atol=1e-3)
    still = mo.still(0.5)
    assert still.duration == 30.0 and len(still.rests) == 1
