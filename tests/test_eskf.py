"""Tests of the error-state filter and smoother (phonenav.eskf).

Statistics are over seeded Monte Carlo runs with the bands stated in each test.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import chi2

from phonenav import eskf
from phonenav.eskf import FilterConfig, discretize, error_model, run_filter
from phonenav.eskf.discrete import build_F, discrete, transition
from phonenav.frames import euler_to_dcm, quat_to_dcm, so3_exp, so3_log
from phonenav.imu import preset, simulate_imu
from phonenav.motion import box
from phonenav.data import ImuData
from phonenav.strapdown import mechanise

PROF = preset("smartphone")


def _rests_idx(m, t):
    return np.searchsorted(t, m.rests)


SA, SG = PROF.accel_noise_density * np.sqrt(100.0), PROF.gyro_noise_density * np.sqrt(100.0)  # per sample at 100 Hz


def _random_point(rng):
    R = euler_to_dcm(rng.uniform(-0.6, 0.6, 3))
    f = np.array([0.0, 0.0, 9.81]) @ R + rng.normal(0, 1.0, 3)
    w = rng.normal(0, 0.5, 3)
    return R, f, w


@pytest.mark.parametrize("attitude", ["n", "b"])
@pytest.mark.parametrize("bias_model", ["random_walk", "gauss_markov"])
def test_van_loan_equals_brute_force_integration(attitude, bias_model):
    rng = np.random.default_rng(1)
    R, f, w = _random_point(rng)
    F, G, Q = error_model(R, f, w, PROF, attitude, bias_model)
    dt = 0.2
    Phi, Qd = discretize(F, G, Q, dt, "van_loan")
    GQG = G @ Q @ G.T

    def rhs(_, y):
        Ph = y[:225].reshape(15, 15)
        P = y[225:].reshape(15, 15)
        return np.concatenate([(F @ Ph).ravel(), (F @ P + P @ F.T + GQG).ravel()])

    y0 = np.concatenate([np.eye(15).ravel(), np.zeros(225)])
    sol = solve_ivp(rhs, (0, dt), y0, method="DOP853", rtol=1e-12, atol=1e-20)
    Phi_ref = sol.y[:225, -1].reshape(15, 15)
    Qd_ref = sol.y[225:, -1].reshape(15, 15)
    assert np.allclose(Phi, Phi_ref, rtol=1e-9, atol=1e-12)
    scale = np.sqrt(np.outer(np.diag(Qd_ref), np.diag(Qd_ref)))
    assert np.max(np.abs(Qd - Qd_ref) / scale) < 1e-8


def test_first_order_converges_with_order_one():
    rng = np.random.default_rng(2)
    R, f, w = _random_point(rng)
    F, G, Q = error_model(R, f, w, PROF, "b")
    dts = np.array([0.04, 0.02, 0.01, 0.005])
    err = []
    for dt in dts:
        Phi, Qd = discretize(F, G, Q, dt)
        Phi1, Qd1 = discretize(F, G, Q, dt, "first_order")
        # relative error of the one-step covariance: O(dt) for a first-order method
        err.append(np.linalg.norm(Qd1 - Qd) / np.linalg.norm(Qd) + np.linalg.norm(Phi1 - Phi) / dt)
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    assert 0.9 < slope < 1.1


@pytest.mark.parametrize("attitude", ["n", "b"])
def test_kernel_discretisation_matches_van_loan(attitude):
    rng = np.random.default_rng(3)
    R, f, w = _random_point(rng)
    F, G, Q = error_model(R, f, w, PROF, attitude)
    T = 0.1
    Phi_ref, Qd_ref = discretize(F, G, Q, T)
    qc = np.diag(G @ Q @ G.T).copy()
    Phi = np.empty((15, 15))
    Qd = np.empty((15, 15))
    discrete(F, qc, T, 3, Phi, Qd)
    tol = 1e-12 if attitude == "n" else 1e-4  # n frame + random walk: F nilpotent, series exact
    assert np.max(np.abs(Phi - Phi_ref)) < tol
    scale = np.sqrt(np.outer(np.diag(Qd_ref), np.diag(Qd_ref)))
    assert np.max(np.abs(Qd - Qd_ref) / scale) < 2e-3


@pytest.mark.parametrize("attitude", ["n", "b"])
@pytest.mark.parametrize("bias_model", ["random_walk", "gauss_markov"])
def test_kernel_F_is_the_reference_error_model(attitude, bias_model):
    """The forward kernel's F (built from the segment means it accumulates over an epoch) equals
    ``error_model`` at those means, and its Phi equals Van Loan's to the series' order.

    Inputs constant over the epoch (no rotation: w = 0 in the n-frame case keeps R~ constant, so
    the interval means are exact); in the b frame a constant rate turns R~, so the kernel's mean
    R~ is compared with the mean of the nominal's R~ over the samples.
    """
    from phonenav.eskf.state import IE, SEG_R, SEG_T, SEG_W

    rng = np.random.default_rng(31)
    fs, n = 100.0, 11
    t = np.arange(n) / fs
    R0 = euler_to_dcm([0.1, -0.2, 0.3])
    f = np.tile(np.array([0.0, 0.0, 9.81]) @ R0 + rng.normal(0, 0.5, 3), (n, 1))
    w = np.tile(rng.normal(0, 0.3, 3) if attitude == "b" else np.zeros(3), (n, 1))
    cfg = FilterConfig(attitude=attitude, bias_model=bias_model, R0=R0, cov_step=n - 1,
                       zupt=False, zaru=False)
    sol = run_filter(ImuData(t, f, w), [], PROF, cfg, smooth=False, store_covariances=True)
    assert list(sol.epoch_index) == [0, n - 1]
    # the kernel's own segment means, recomputed here from the nominal trajectory
    Rs = quat_to_dcm(sol.q[:-1])
    seg = np.zeros(22)
    seg[SEG_R:SEG_R + 9] = Rs.mean(axis=0).ravel()
    if attitude == "n":
        seg[9:18] = -np.mean([eskf.model.skew(Rk @ f[0]) for Rk in Rs], axis=0).ravel()
    else:
        seg[9:18] = -np.mean([Rk @ eskf.model.skew(f[0]) for Rk in Rs], axis=0).ravel()
        seg[SEG_W:SEG_W + 3] = w[0]
    seg[SEG_T] = t[-1]
    gm = bias_model == "gauss_markov"
    F = np.empty((15, 15))
    build_F(seg, attitude == "b", 1 / PROF.accel_bias_tau if gm else 0.0,
            1 / PROF.gyro_bias_tau if gm else 0.0, F)
    Fref, G, Q = error_model(Rs.mean(axis=0), f[0], w[0], PROF, attitude, bias_model)
    if attitude == "n":  # R~ constant: F is the reference's exactly
        assert np.max(np.abs(F - Fref)) < 1e-12
    else:  # mean of R~ S(f) = (mean R~) S(f): linear in R~
        assert np.max(np.abs(F - Fref)) < 1e-12 * np.max(np.abs(Fref))
    assert F[IE, IE + 1] == (w[0, 2] if attitude == "b" else 0.0)
    # the covariance the kernel propagated over the epoch = Phi P0 Phi' + Qd of the reference
    T = t[-1]
    Phi_ref, Qd_ref = discretize(Fref, G, Q, T)
    Phi = np.empty((15, 15))
    transition(F, T, 3, Phi)
    FT = Fref * T
    series = np.eye(15) + FT + FT @ FT / 2 + FT @ FT @ FT / 6
    assert np.max(np.abs(Phi - series)) < 1e-12
    # the series' truncation: |expm(FT) - series| <= |FT|^4 / 4! e^|FT| (exact if F^4 = 0)
    a = np.linalg.norm(FT, 2)
    assert np.linalg.norm(Phi - Phi_ref, 2) <= a**4 / 24 * np.exp(a) + 1e-12
    P0 = sol.diagnostics.P0
    P1 = sol.diagnostics.epoch_P_filter[1]
    trap = np.ones(15)
    trap[3:6] = 1 - 0.5 / (n - 1)  # the trapezoidal end-sample weighting of the white accel noise
    Qd_ref = np.diag(np.sqrt(trap)) @ Qd_ref @ np.diag(np.sqrt(trap))
    P1_ref = Phi_ref @ P0 @ Phi_ref.T + Qd_ref
    scale = np.sqrt(np.outer(np.diag(P1_ref), np.diag(P1_ref)))
    assert np.max(np.abs(P1 - P1_ref) / scale) < 2e-3


@pytest.mark.parametrize("attitude", ["n", "b"])
def test_error_model_is_the_first_order_of_the_mechanisation(attitude):
    """Perturb the initial state and the sensors, mechanise both (nav_step RK4), compare with Phi dx.

    The residual must be second order: halving the perturbation divides it by ~4.
    """
    rng = np.random.default_rng(4)
    n, fs = 51, 100.0
    t = np.arange(n) / fs
    R0 = euler_to_dcm([0.2, -0.3, 0.5])
    f = np.array([0.0, 0.0, 9.81]) @ R0 + 0.5 * np.sin(np.outer(t, [3.0, 2.0, 1.0]))
    w = 0.3 * np.cos(np.outer(t, [1.0, 2.0, 3.0]))
    nom = mechanise(ImuData(t, f, w), R0=R0, method="high")
    dx0 = np.concatenate([rng.normal(0, 1e-2, 3), rng.normal(0, 1e-2, 3), rng.normal(0, 2e-2, 3),
                          rng.normal(0, 5e-2, 3), rng.normal(0, 2e-2, 3)])
    res = []
    for s in (1.0, 0.5):
        d = dx0 * s
        Rt = so3_exp(d[6:9]) @ R0 if attitude == "n" else R0 @ so3_exp(d[6:9])
        # true sensors read the nominal corrected ones plus the bias error: f~ - b^ = f + db
        tru = mechanise(ImuData(t, f - d[9:12], w - d[12:15]), p0=d[0:3], v0=d[3:6], R0=Rt, method="high")
        Phi = np.eye(15)
        for k in range(n - 1):
            qm = nom.q[k] + nom.q[k + 1]
            Rk = quat_to_dcm(qm / np.linalg.norm(qm))
            F, G, Q = error_model(Rk, 0.5 * (f[k] + f[k + 1]), 0.5 * (w[k] + w[k + 1]), PROF, attitude)
            Phi = discretize(F, G, Q, 1 / fs)[0] @ Phi
        pred = Phi @ d
        Rn, Rtr = quat_to_dcm(nom.q[-1]), quat_to_dcm(tru.q[-1])
        eps = so3_log(Rtr @ Rn.T) if attitude == "n" else so3_log(Rn.T @ Rtr)
        act = np.concatenate([tru.p[-1] - nom.p[-1], tru.v[-1] - nom.v[-1], eps])
        res.append(np.linalg.norm(act - pred[:9]))
    # the bias error reads f + db: the error state's db is -(that), so the sign convention is tested too
    assert res[1] < 0.02 * np.linalg.norm(pred[:9])
    assert 3.0 < res[0] / res[1] < 5.0


def _box_run(seed, cfg=None, size=(0.3, 0.2, 0.1), prof=PROF):
    rng = np.random.default_rng(seed)
    m = box(*size)
    d = simulate_imu(m, prof, rng)
    sol = run_filter(d, _rests_idx(m, d.t), prof, cfg)
    return m, d, sol


def test_attitude_conventions_give_the_same_estimates():
    for seed in (11, 12):
        _, _, sn = _box_run(seed, FilterConfig(attitude="n"))
        _, _, sb = _box_run(seed, FilterConfig(attitude="b"))
        sig = np.sqrt(np.diag(sn.corner_cov)).reshape(-1, 3)
        assert np.max(np.abs(sn.corners - sb.corners) / sig[:]) < 0.02
        assert np.allclose(np.sqrt(np.diag(sn.corner_cov)), np.sqrt(np.diag(sb.corner_cov)), rtol=0.02)


def test_extended_coincides_with_feedback():
    _, _, a = _box_run(13, FilterConfig(mode="feedback"))
    _, _, b = _box_run(13, FilterConfig(mode="extended"))
    assert np.max(np.abs(a.p - b.p)) < 1e-7
    assert np.allclose(a.corner_cov, b.corner_cov, rtol=1e-6, atol=1e-14)


@pytest.mark.slow
def test_covariance_stays_spd_over_one_hour(static_phone):
    rng = np.random.default_rng(5)
    d = static_phone(int(3600.0 * 100) + 1, rng, 100.0, SA, SG, accel_bias=(0.02, -0.03, 0.01), gyro_bias=(1e-3, -5e-4, 2e-4))
    rests = [(i, i + 200) for i in range(0, len(d) - 200, 1000)]  # 2 s rest every 10 s
    cfg = FilterConfig(cov_step=50, rest_step=50)
    sol = run_filter(d, rests, PROF, cfg, smooth=True, store_covariances=True)
    P = sol.diagnostics.epoch_P_filter
    assert P.shape[0] == sol.epoch_index.size
    ev = np.linalg.eigvalsh(P)
    assert np.all(ev[:, 0] > 0)
    Pf = sol.diagnostics.P_final
    assert np.max(np.abs(Pf - Pf.T)) <= 1e-14 * np.max(np.abs(Pf))
    assert np.all(np.linalg.eigvalsh(sol.corner_state_cov)[:, 0] > 0)
    # the estimate stays consistent over the hour: true position 0
    nees = np.sum((sol.p[sol.corner_index] / sol.std_p[sol.corner_index]) ** 2, axis=1)
    assert np.mean(nees) < chi2.ppf(0.999, 3)


@pytest.mark.slow
@pytest.mark.statistical
def test_lkf_linearisation_error_grows_tkf_stays_consistent():
    """Moves between random points with a 2-s rest every 4 s. The LKF's nominal runs free (its
    tilt drifts with the gyro bias, its velocity and position diverge), so its linear error model
    degrades with the run length; the TKF's stays consistent."""
    from phonenav.motion import path

    out = {}
    for dur in (40.0, 400.0):
        e_l, e_t = [], []
        for seed in range(6):
            rng = np.random.default_rng(100 + seed)
            k = int(dur / 4) + 1
            pts = np.cumsum(rng.uniform(-0.25, 0.25, size=(k, 3)) * [1, 1, 0.2], axis=0)
            m = path(pts - pts[0], move_durations=2.0, rest_durations=2.0)
            d = simulate_imu(m, PROF, rng)
            rests = _rests_idx(m, d.t)
            cfg = dict(cov_step=20, rest_step=20)
            sl = run_filter(d, rests, PROF, FilterConfig(mode="linearized", **cfg), smooth=False)
            st = run_filter(d, rests, PROF, FilterConfig(mode="feedback", **cfg), smooth=False)
            c = sl.corner_index[-1]
            tp = m.sample(d.t[c]).p[0]
            e_l.append(np.sum(((sl.p[c] - tp) / sl.std_p[c]) ** 2))
            e_t.append(np.sum(((st.p[c] - tp) / st.std_p[c]) ** 2))
        out[dur] = (np.mean(e_l), np.mean(e_t))
    band = chi2.ppf(0.999, 18) / 6  # mean of 6 chi2(3), 99.9 %
    assert out[40.0][0] < band and out[40.0][1] < band
    assert out[400.0][1] < band
    assert out[400.0][0] > 3 * band and out[400.0][0] > 10 * out[400.0][1]


@pytest.mark.slow
@pytest.mark.statistical
def test_nees_and_innovations_consistent_over_monte_carlo():
    """100 seeded boxes, smartphone preset, true rests.

    Position NEES at the last corner and velocity NEES in the middle of the last move, filter and
    smoother: the average over M runs must lie in the 95 % band of chi2(3M)/M. The corner-to-corner
    difference (uses the smoother's cross-covariances) too. ZUPT innovations: the first of each rest
    (after a move) normalised must average to 1 within the chi2(n)/n 99 % band, the later ones
    within 5 %.
    """
    M = 100
    nees = {k: [] for k in ("pf", "ps", "vf", "vs", "d")}
    z1, zall = [], []
    for s in range(M):
        m, d, sol = _box_run(1000 + s)
        tr = m.sample(d.t)
        k = sol.corner_index[-1]
        e = sol.corners_filter[-1] - tr.p[k]
        nees["pf"].append(e @ np.linalg.solve(sol.corner_cov_filter[-1], e))
        e = sol.corners[-1] - tr.p[k]
        nees["ps"].append(e @ np.linalg.solve(sol.corner_cov[-3:, -3:], e))
        km = int(np.searchsorted(d.t, m.moves[-1].mean()))
        ei = np.searchsorted(sol.epoch_index, km)
        km = sol.epoch_index[ei]
        nees["vf"].append(np.sum(((sol.v_filter[km] - tr.v[km]) / sol.epoch_std_filter[ei, 3:6]) ** 2))
        nees["vs"].append(np.sum(((sol.v[km] - tr.v[km]) / sol.std_v[km]) ** 2))
        ec = (sol.corners - tr.p[sol.corner_index]).ravel()
        D = np.zeros((3, ec.size))
        D[:, 3:6], D[:, 9:12] = -np.eye(3), np.eye(3)
        dd = D @ ec
        nees["d"].append(dd @ np.linalg.solve(D @ sol.corner_cov @ D.T, dd))
        first = np.isin(sol.zupt_t, d.t[sol.rests[:, 0]])
        z1.append(((sol.zupt_innovations / sol.zupt_std)[first]) ** 2)
        zall.append(((sol.zupt_innovations / sol.zupt_std)[~first]) ** 2)
    lo, hi = chi2.ppf([0.025, 0.975], 3 * M) / M
    for k, v in nees.items():
        assert lo < np.mean(v) < hi, (k, np.mean(v), lo, hi)
    z1 = np.concatenate(z1).ravel()
    zlo, zhi = chi2.ppf([0.005, 0.995], z1.size) / z1.size
    assert zlo < z1.mean() < zhi
    # all later ZUPTs of the rests (38k, serially dependent through the sample-level noise the
    # continuous model smooths over): within 5 % (measured 0.97)
    assert 0.95 < np.concatenate(zall).mean() < 1.05


@pytest.mark.slow
@pytest.mark.statistical
def test_smoother_is_better_than_forward():
    """40 seeded realistic boxes (wobble, heading changes), default config: the smoothed velocity
    in the middle of the moves beats the forward filter's by far, the corners measurably
    (the later rests refine the attitude and biases the earlier moves were integrated with)."""
    from phonenav.motion import realistic

    mid_f, mid_s, cor_f, cor_s = [], [], [], []
    for s in range(40):
        rng = np.random.default_rng(2000 + s)
        m = realistic("box", size=(0.4, 0.3, 0.2), rng=rng)
        d = simulate_imu(m, PROF, rng)
        sol = run_filter(d, _rests_idx(m, d.t), PROF)
        tr = m.sample(d.t)
        mids = np.searchsorted(d.t, m.moves.mean(axis=1))
        mid_f.append(sol.v_filter[mids] - tr.v[mids])
        mid_s.append(sol.v[mids] - tr.v[mids])
        true_c = tr.p[sol.corner_index]
        cor_f.append(sol.corners_filter[1:] - true_c[1:])
        cor_s.append(sol.corners[1:] - true_c[1:])
    rms = lambda x: np.sqrt(np.mean(np.square(x)))  # noqa: E731
    # two-sided: measured velocity RMS ratio 0.512 and corner RMS ratio 0.976, bootstrap sd over
    # the 40 boxes 0.018 and 0.012; the bands are +-4 sd (a smoother far better than that is a bug
    # too, e.g. one that sees the truth)
    assert 0.44 < rms(mid_s) / rms(mid_f) < 0.58
    assert 0.93 < rms(cor_s) / rms(cor_f) < 1.02
    # paired: the squared corner error is smaller after smoothing by > 2.5 standard errors
    # (one-sided p < 0.6 %; measured z = 3.16)
    dsq = (np.square(cor_f).sum(-1) - np.square(cor_s).sum(-1)).ravel()
    assert dsq.mean() > 2.5 * dsq.std(ddof=1) / np.sqrt(dsq.size)


def test_zaru_observes_the_gyro_bias(static_phone):
    rng = np.random.default_rng(6)
    bg = np.array([6e-4, -8e-4, 4e-4])
    d = static_phone(int(20.0 * 100) + 1, rng, 100.0, SA, SG, gyro_bias=bg)
    sol = run_filter(d, [(0, len(d))], PROF, FilterConfig())
    k = len(d) - 1
    z = (sol.bg[k] - bg) / sol.std_bg[k]
    assert np.all(np.abs(z) < 4)
    assert np.all(sol.std_bg[k] < 0.2 * eskf.bias_initial_sigma(PROF, "gyro"))
    off = run_filter(d, [(0, len(d))], PROF, FilterConfig(zaru=False))
    assert np.all(off.std_bg[k, 2] > 5 * sol.std_bg[k, 2])  # yaw-rate bias: only ZARU sees it


def test_position_aiding_hook(static_phone):
    rng = np.random.default_rng(7)
    d = static_phone(int(20.0 * 100) + 1, rng, 100.0, SA, SG)
    y = np.array([0.01, -0.02, 0.005])
    H = np.zeros((3, 15))
    H[:, 0:3] = np.eye(3)
    k = 1500
    sol = run_filter(d, [(0, 200)], PROF, FilterConfig(), aiding=[(k, H, y, np.eye(3) * 1e-8)])
    assert np.allclose(sol.p[k], y, atol=5e-4)
    assert np.all(sol.std_p[k] < 2e-4)
    assert np.all(sol.std_p[k] > 0.5e-4)


def test_heading_hold_limits_yaw_drift_in_a_rest(static_phone):
    rng = np.random.default_rng(8)
    d = static_phone(int(30.0 * 100) + 1, rng, 100.0, SA, SG, gyro_bias=(0.0, 0.0, 2e-3))
    rests = [(0, 200), (300, len(d))]
    on = run_filter(d, rests, PROF, FilterConfig(zaru=False, heading_hold=True))
    off = run_filter(d, rests, PROF, FilterConfig(zaru=False, heading_hold=False))
    k = len(d) - 1
    assert on.std_att[k, 2] < 0.5 * off.std_att[k, 2]
    yaw = lambda s: np.arctan2(s.R[k, 1, 0], s.R[k, 0, 0])  # noqa: E731
    assert abs(yaw(on)) < abs(yaw(off))


def test_joint_corner_covariance_is_the_smoother_cross_covariance():
    """rest_cross_cov agrees with the (3K,3K) corner_cov blocks and is symmetric under swap."""
    _, _, sol = _box_run(21)
    K = len(sol.corner_index)
    for i, j in ((0, 3), (2, 5), (4, 1)):
        C = sol.rest_cross_cov(i, j)
        assert np.allclose(C[:3, :3], sol.corner_cov[3 * i:3 * i + 3, 3 * j:3 * j + 3], rtol=1e-9, atol=1e-16)
        assert np.allclose(sol.rest_cross_cov(j, i), C.T)
    assert np.all(np.linalg.eigvalsh(sol.corner_cov) > -1e-15) and sol.corner_cov.shape == (3 * K, 3 * K)


def test_seed_square_experiment_numbers():
    from phonenav.seed_experiments import seed_filter_experiment

    r = seed_filter_experiment(rng_seed=3)
    assert len(r["seed_pseudocode"]["side_errors_m"]) == 4
    # the smoother with all the rest's ZUPTs is better than the seed's scheme
    assert r["smoothed_true_rests"]["side_rms_m"] < r["seed_pseudocode"]["side_rms_m"]
    assert r["smoothed_true_rests"]["side_rms_m"] < 0.01
