"""Strapdown mechanisation against analytic motions (seed square, tumbling phone, coning, earth rate)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from phonenav.frames import euler_to_dcm, orthonormalize, quat_to_dcm, rot_z, skew, so3_exp, so3_log
from phonenav.data import ImuData
from phonenav.strapdown import (
    EARTH_RATE,
    NavSolution,
    earth_rate_n,
    mechanise,
    nav_step,
    nav_step_earth,
    nav_step_euler,
)

G = 9.81
G_N = np.array([0.0, 0.0, -G])


# ---- analytic motions -------------------------------------------------------------------


def seed_square(rate_hz: float = 100.0):
    """The seed's square (ch. 5): 0.3 m sides in 2 s, ``a = F sin(pi t)``, 2 s rests, R = I."""
    F, W = 0.3 * np.pi / 2, np.pi
    t = np.arange(0.0, 16.0 + 1e-9, 1.0 / rate_hz)
    seg = np.minimum((t // 2).astype(int), 7)
    tau = t - 2 * seg
    dirs = np.array([[1, 0, 0], [0, 0, 0], [0, 1, 0], [0, 0, 0], [-1, 0, 0], [0, 0, 0], [0, -1, 0], [0, 0, 0]], float)
    start = np.array([[0, 0, 0], [.3, 0, 0], [.3, 0, 0], [.3, .3, 0], [.3, .3, 0], [0, .3, 0], [0, .3, 0], [0, 0, 0]])
    a = (F * np.sin(W * tau))[:, None] * dirs[seg]
    v = (F / W * (1 - np.cos(W * tau)))[:, None] * dirs[seg]
    p = start[seg] + (F / W * (tau - np.sin(W * tau) / W))[:, None] * dirs[seg]
    return t, p, v, a


def tumble(rate_hz: float, T: float = 4.0):
    """A phone turning about all axes (321 Euler angles given in closed form) while translating."""
    t = np.arange(0.0, T + 1e-9, 1.0 / rate_hz)
    phi, dphi = 0.3 * np.sin(1.1 * t), 0.33 * np.cos(1.1 * t)
    th, dth = 0.2 * np.sin(0.7 * t + 0.5), 0.14 * np.cos(0.7 * t + 0.5)
    psi, dpsi = 0.5 * np.sin(0.9 * t) + 0.4 * t, 0.45 * np.cos(0.9 * t) + 0.4
    R = euler_to_dcm(np.stack([phi, th, psi], -1))
    # w_b = T(phi, theta)^-1 d[phi, theta, psi]/dt
    w = np.stack([dphi - dpsi * np.sin(th),
                  dth * np.cos(phi) + dpsi * np.sin(phi) * np.cos(th),
                  -dth * np.sin(phi) + dpsi * np.cos(phi) * np.cos(th)], -1)
    A, B, C, w1, w2, w3 = 0.5, 0.3, 0.2, 0.8, 1.3, 0.5
    p = np.stack([A * np.sin(w1 * t), B * (1 - np.cos(w2 * t)), C * np.sin(w3 * t)], -1)
    v = np.stack([A * w1 * np.cos(w1 * t), B * w2 * np.sin(w2 * t), C * w3 * np.cos(w3 * t)], -1)
    a = np.stack([-A * w1**2 * np.sin(w1 * t), B * w2**2 * np.cos(w2 * t), -C * w3**2 * np.sin(w3 * t)], -1)
    f = np.einsum("nji,nj->ni", R, a - G_N)
    return t, p, v, R, w, f


def coning(rate_hz: float, T: float = 10.0, amp: float = 1.0, omega: float = 2 * np.pi):
    """``w_b = amp [cos(Om t), sin(Om t), 0]``: exactly ``R(t) = exp(S([amp, 0, Om] t)) R_z(-Om t)``."""
    t = np.arange(0.0, T + 1e-9, 1.0 / rate_hz)
    w = amp * np.stack([np.cos(omega * t), np.sin(omega * t), np.zeros_like(t)], -1)
    R = so3_exp(np.outer(t, [amp, 0.0, omega])) @ rot_z(-omega * t)
    f = np.einsum("nji,nj->ni", R, np.broadcast_to(-G_N, w.shape))
    return t, R, w, f


def angle_error(R_est, R_true):
    """Rotation angle (rad) between two attitude stacks (the estimate projected onto SO(3) first)."""
    return np.linalg.norm(so3_log(orthonormalize(R_est) @ np.swapaxes(R_true, -1, -2)), axis=-1)


def slope(steps, errors):
    return np.polyfit(np.log(steps), np.log(errors), 1)[0]


# ---- seed square --------------------------------------------------------------------------


def test_seed_square_high_order_returns_truth():
    t, p, v, a = seed_square()
    imu = ImuData(t, a - G_N, np.zeros_like(a))
    sol = mechanise(imu, method="high")
    assert isinstance(sol, NavSolution)
    assert np.abs(sol.p - p).max() < 1e-5
    assert np.abs(sol.v - v).max() < 1e-5
    np.testing.assert_allclose(sol.q, np.tile([0, 0, 0, 1.0], (len(t), 1)), atol=1e-14)
    np.testing.assert_allclose(sol.p[-1], 0.0, atol=1e-6)


def test_seed_square_euler_matches_closed_form_sums():
    # Euler with R = I: v_k = Ts sum_{j<k} a_j, p_k = Ts sum_{j<k} v_j.
    t, p, v, a = seed_square()
    Ts = 0.01
    sol = mechanise(ImuData(t, a - G_N, np.zeros_like(a)), method="euler")
    v_ref = np.vstack([np.zeros(3), Ts * np.cumsum(a[:-1], axis=0)])
    p_ref = np.vstack([np.zeros(3), Ts * np.cumsum(v_ref[:-1], axis=0)])
    np.testing.assert_allclose(sol.v, v_ref, atol=1e-12)
    np.testing.assert_allclose(sol.p, p_ref, atol=1e-12)
    err = np.linalg.norm(sol.p - p, axis=1).max()
    assert 1e-3 < err < 1e-2  # Euler's O(Ts) error: millimetres at 100 Hz


# ---- convergence order ------------------------------------------------------------------


def _max_pos_error(rate, method):
    t, p, v, R, w, f = tumble(rate)
    sol = mechanise(ImuData(t, f, w), p0=p[0], v0=v[0], R0=R[0], method=method)
    return np.linalg.norm(sol.p - p, axis=1).max(), angle_error(sol.R, R).max()


def test_euler_is_first_order():
    rates = np.array([25.0, 50, 100, 200, 400])
    pos, att = np.array([_max_pos_error(r, "euler") for r in rates]).T
    assert slope(1 / rates, pos) == pytest.approx(1.0, abs=0.1)
    assert slope(1 / rates, att) == pytest.approx(1.0, abs=0.15)


def test_high_order_is_fourth_order():
    rates = np.array([5.0, 10, 20, 40, 80])
    pos, att = np.array([_max_pos_error(r, "high") for r in rates]).T
    assert slope(1 / rates, pos) >= 3.5
    assert slope(1 / rates, att) >= 3.5
    assert pos[-1] < 1e-7


def test_nav_step_kernel_is_second_order_on_sampled_inputs():
    # The two-sample kernel (linear input interpolation) the filter reuses: order 2.
    errs = []
    rates = np.array([10.0, 20, 40, 80])
    for r in rates:
        t, p, v, R, w, f = tumble(r, T=2.0)
        q, vv, pp = Rotation.from_matrix(R[0]).as_quat(), v[0].copy(), p[0].copy()
        for k in range(len(t) - 1):
            nav_step(q, vv, pp, w[k], w[k + 1], f[k], f[k + 1], t[k + 1] - t[k], G_N)
        errs.append(np.linalg.norm(pp - p[-1]))
    assert slope(1 / rates, errs) == pytest.approx(2.0, abs=0.3)


def test_nav_step_matches_mechanise_on_short_records():
    # With fewer than 4 samples mechanise falls back to the two-sample kernel.
    rng = np.random.default_rng(3)
    t = np.array([0.0, 0.01, 0.025])
    w, f = rng.normal(size=(3, 3)), rng.normal(size=(3, 3)) + [0, 0, G]
    sol = mechanise(ImuData(t, f, w), p0=[1, 2, 3], v0=[0.1, 0, -0.2])
    q, v, p = np.array([0, 0, 0, 1.0]), np.array([0.1, 0, -0.2]), np.array([1.0, 2, 3])
    for k in range(2):
        nav_step(q, v, p, w[k], w[k + 1], f[k], f[k + 1], t[k + 1] - t[k], G_N)
        np.testing.assert_allclose(sol.q[k + 1], q, atol=1e-15)
        np.testing.assert_allclose(sol.v[k + 1], v, atol=1e-15)
        np.testing.assert_allclose(sol.p[k + 1], p, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(
    w=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    f=st.lists(st.floats(-20, 20), min_size=3, max_size=3),
    rv=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    dt=st.floats(1e-3, 0.02),
)
def test_nav_step_constant_inputs_match_closed_form(w, f, rv, dt):
    # Constant w, f: R = R0 exp(S(w) t), v = v0 + R0 J(t) f + g t, J = int_0^t exp(S(w) s) ds.
    w, f, R0 = np.array(w), np.array(f), so3_exp(np.array(rv))
    v0, p0 = np.array([0.3, -0.1, 0.2]), np.zeros(3)
    q, v, p = Rotation.from_matrix(R0).as_quat(), v0.copy(), p0.copy()
    nav_step(q, v, p, w, w, f, f, dt, G_N)
    th, S = np.linalg.norm(w), skew(w)
    h = th * dt
    if h < 0.2:  # series of the coefficients below (no cancellation)
        ca = dt**2 * (1 / 2 - h**2 / 24 + h**4 / 720 - h**6 / 40320)
        cb = dt**3 * (1 / 6 - h**2 / 120 + h**4 / 5040 - h**6 / 362880)
        cc = dt**4 * (1 / 24 - h**2 / 720 + h**4 / 40320 - h**6 / 3628800)
    else:
        ca = (1 - np.cos(h)) / th**2
        cb = (h - np.sin(h)) / th**3
        cc = (h * dt / 2 + (np.cos(h) - 1) / th) / th**3
    J = dt * np.eye(3) + ca * S + cb * S @ S
    K = dt**2 / 2 * np.eye(3) + cb * S + cc * S @ S  # K = int_0^dt J(s) ds
    # RK4's local error is O(h^5) in attitude, O(h^4 |f| dt) in velocity
    assert abs(np.linalg.norm(q) - 1) < 1e-14
    np.testing.assert_allclose(quat_to_dcm(q), R0 @ so3_exp(w * dt), rtol=0, atol=10 * h**5 + 1e-14)
    np.testing.assert_allclose(v, v0 + R0 @ J @ f + G_N * dt, rtol=0, atol=10 * h**4 * np.linalg.norm(f) * dt + 1e-14)
    np.testing.assert_allclose(p, p0 + v0 * dt + R0 @ K @ f + G_N * dt**2 / 2, rtol=0,
                               atol=10 * h**4 * np.linalg.norm(f) * dt**2 + 1e-14)


# ---- coning -----------------------------------------------------------------------------


def test_coning_high_order_attitude_far_better_than_euler():
    t, R, w, f = coning(100.0)
    high = mechanise(ImuData(t, f, w), method="high")
    eul = mechanise(ImuData(t, f, w), method="euler")
    eul_o = mechanise(ImuData(t, f, w), method="euler", orthonormalize=True)
    e_high, e_eul, e_eul_o = (angle_error(s.R, R).max() for s in (high, eul, eul_o))
    assert e_high < 1e-6
    assert e_eul > 1e-3
    assert e_eul_o > 1e-3  # re-orthonormalising does not remove Euler's coning error
    assert e_high < 1e-4 * e_eul
    # Euler's DCM loses orthonormality; the option restores it each step.
    gram = lambda M: np.abs(M @ np.swapaxes(M, -1, -2) - np.eye(3)).max()
    assert gram(eul.R) > 1e-2
    assert gram(eul_o.R) < 1e-12
    assert gram(high.R) < 1e-12


def test_orthonormalize_is_frames_orthonormalize_after_each_step():
    rng = np.random.default_rng(7)
    t = np.arange(4) * 0.05
    w, f = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    sol = mechanise(ImuData(t, f, w), method="euler", orthonormalize=True)
    R, v, p = np.eye(3), np.zeros(3), np.zeros(3)
    for k in range(3):
        nav_step_euler(R, v, p, w[k], f[k], 0.05, G_N)
        R = orthonormalize(R)
        np.testing.assert_allclose(sol.R[k + 1], R, atol=1e-14)
        np.testing.assert_allclose(sol.v[k + 1], v, atol=1e-14)


# ---- static phone, earth rate -----------------------------------------------------------


@pytest.mark.parametrize("method", ["high", "euler"])
def test_static_phone_stays_put(method):
    R0 = euler_to_dcm([0.2, -0.4, 1.0])
    n = 2001
    t = np.arange(n) * 0.01
    f = np.tile(R0.T @ -G_N, (n, 1))
    sol = mechanise(ImuData(t, f, np.zeros((n, 3))), p0=[1, 2, 3], R0=R0, method=method)
    np.testing.assert_allclose(sol.p, np.tile([1.0, 2, 3], (n, 1)), atol=1e-10)
    np.testing.assert_allclose(sol.v, 0.0, atol=1e-12)
    np.testing.assert_allclose(sol.R, np.broadcast_to(R0, (n, 3, 3)), atol=1e-14)
    np.testing.assert_allclose(sol.euler()[-1], [0.2, -0.4, 1.0], atol=1e-13)


def test_earth_rate_vector():
    lat = np.radians(59.9)
    e = earth_rate_n(lat)
    assert np.linalg.norm(e) == pytest.approx(EARTH_RATE, rel=1e-15)
    assert e[0] == 0 and e[2] == pytest.approx(EARTH_RATE * np.sin(lat))


@pytest.mark.parametrize("method", ["high", "euler"])
def test_static_phone_with_earth_rate(method):
    # A phone fixed to the earth reads w_ib^b = R^T w_ie^n: with the earth-rate option its
    # attitude stays; without it, the same gyro data turn it as R(t) = exp(S(w_ie t)) R0.
    lat = np.radians(45.0)
    e = earth_rate_n(lat)
    R0 = euler_to_dcm([0.1, 0.3, -2.0])
    n = 3601
    t = np.arange(n) * 1.0  # an hour at 1 Hz
    imu = ImuData(t, np.tile(R0.T @ -G_N, (n, 1)), np.tile(R0.T @ e, (n, 1)))
    on = mechanise(imu, R0=R0, method=method, latitude=lat)
    np.testing.assert_allclose(on.R, np.broadcast_to(R0, (n, 3, 3)), atol=1e-12)
    np.testing.assert_allclose(on.p, 0.0, atol=1e-7)  # round-off in R f + g over an hour
    off = mechanise(imu, R0=R0, method="high")
    np.testing.assert_allclose(off.R, so3_exp(np.outer(t, e)) @ R0, atol=1e-12)
    angle = angle_error(off.R[-1:], R0[None])[0]
    assert angle == pytest.approx(EARTH_RATE * 3600.0, rel=1e-9)  # 15.04 deg/h


def test_coriolis_keeps_a_steady_walk_steady():
    # Moving at constant v over the rotating earth needs f_n = 2 w_ie x v - g.
    lat = np.radians(-33.0)
    e = earth_rate_n(lat)
    v0 = np.array([1.5, -0.5, 0.1])
    n = 1001
    t = np.arange(n) * 0.1
    f_n = 2 * np.cross(e, v0) - G_N
    imu = ImuData(t, np.tile(f_n, (n, 1)), np.tile(e, (n, 1)))
    sol = mechanise(imu, v0=v0, latitude=lat)
    np.testing.assert_allclose(sol.v, np.tile(v0, (n, 1)), atol=1e-10)
    np.testing.assert_allclose(sol.p, np.outer(t, v0), atol=1e-9)
    no = mechanise(ImuData(t, imu.accel, np.zeros((n, 3))), v0=v0)  # without earth rate it accelerates
    assert np.linalg.norm(no.v[-1] - v0) == pytest.approx(np.linalg.norm(2 * np.cross(e, v0)) * t[-1], rel=1e-3)


def test_nav_step_earth_static():
    lat = np.radians(10.0)
    e = earth_rate_n(lat)
    q, v, p = np.array([0, 0, 0, 1.0]), np.zeros(3), np.zeros(3)
    for _ in range(100):
        nav_step_earth(q, v, p, e, e, -G_N, -G_N, 1.0, G_N, e)
    np.testing.assert_allclose(q, [0, 0, 0, 1], atol=1e-13)
    np.testing.assert_allclose(v, 0, atol=1e-13)


# ---- API --------------------------------------------------------------------------------


def test_api_errors_and_quaternion_initial_attitude():
    t = np.arange(10) * 0.01
    imu = ImuData(t, np.tile(-G_N, (10, 1)), np.zeros((10, 3)))
    with pytest.raises(ValueError, match="method"):
        mechanise(imu, method="rk45")
    with pytest.raises(ValueError, match="rotation"):
        mechanise(imu, R0=2 * np.eye(3))
    q0 = Rotation.from_euler("z", 30, degrees=True).as_quat()
    sol = mechanise(imu, R0=q0, g=9.80665)
    assert sol.R.shape == (10, 3, 3) and sol.q.shape == (10, 4) and len(sol) == 10
    np.testing.assert_allclose(sol.euler()[:, 2], np.radians(30))
    np.testing.assert_allclose(sol.v[-1], [0, 0, (9.81 - 9.80665) * 0.09], atol=1e-14)


def test_high_order_weights_white_noise_like_the_trapezoid_rule():
    # Gyro white noise (the seed's 0.0187 deg/s per sample) on a still phone: the attitude is
    # the trapezoidal sum of the samples up to the commutation terms; the kink-guarding stencil
    # switch must not re-weight the noise (ARW over the run is ~1.3e-4 rad).
    rng = np.random.default_rng(5)
    n, Ts = 1601, 0.01
    t = np.arange(n) * Ts
    w = rng.normal(size=(n, 3)) * 3.3e-4
    sol = mechanise(ImuData(t, np.tile(-G_N, (n, 1)), w))
    trap = Ts * (w[1:-1].sum(0) + (w[0] + w[-1]) / 2)
    assert np.linalg.norm(so3_log(sol.R[-1]) - trap) < 4e-6


def test_motion_module_runs():
    # The shared generators: the seed square exactly, and a hand-held box run (min-jerk moves
    # starting between samples, wobbling attitude) where Euler's attitude error tilts gravity.
    from phonenav.imu import preset, simulate_imu
    from phonenav.motion import realistic, seed_square as motion_seed_square

    tr = motion_seed_square().truth(100.0)
    sol = mechanise(ImuData(tr.t, tr.specific_force(G), tr.w_b), p0=tr.p[0], v0=tr.v[0], R0=tr.R[0])
    assert np.linalg.norm(sol.p - tr.p, axis=1).max() < 1e-5
    tr = realistic("box", rng=np.random.default_rng(1)).truth(100.0)
    imu = simulate_imu(tr, preset("ideal"), 0)
    err = {}
    for m in ("high", "euler"):
        s = mechanise(imu, p0=tr.p[0], v0=tr.v[0], R0=tr.R[0], method=m)
        err[m] = (np.linalg.norm(s.p - tr.p, axis=1).max(), angle_error(s.R, tr.R).max())
    assert err["high"][0] < 1e-3 and err["high"][1] < 1e-6
    assert err["euler"][0] > 100 * err["high"][0] and err["euler"][1] > 100 * err["high"][1]
