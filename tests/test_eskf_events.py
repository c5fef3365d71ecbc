"""Filter inputs for real-phone artefacts (phonenav.eskf.events, sanity, per-rest ZUPT sigma).

Seeded; each test states its tolerance.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.stats import chi2

from phonenav.data import ImuData
from phonenav.eskf import FilterConfig, run_filter
from phonenav.eskf.sanity import FilterDivergedError
from phonenav.imu import preset, simulate_imu
from phonenav.motion import box

PROF = preset("smartphone")
FS = 100.0


def _noise(shape, rng):
    return (PROF.accel_noise_density * np.sqrt(FS) * rng.standard_normal(shape),
            PROF.gyro_noise_density * np.sqrt(FS) * rng.standard_normal(shape))


def _slide(rng, v0=0.2, t_imp=3.0, t_end=5.0):
    """A phone lying flat slides along x (min-jerk velocity ramp 0 -> v0 over [2, 2.5] s) and
    stops dead at ``t_imp``: one sample carries the whole stop (-v0 fs; the trapezoid rule
    integrates it to -v0). Returns noise-free and noisy data and the impact sample."""
    n = int(t_end * FS) + 1
    t = np.arange(n) / FS
    f = np.zeros((n, 3))
    f[:, 2] = 9.81
    s = np.clip((t - 2.0) / 0.5, 0, 1)
    f[:, 0] = v0 / 0.5 * 30 * s**2 * (1 - s) ** 2
    k = int(round(t_imp * FS))
    f[k, 0] = -v0 * FS
    na, ng = _noise((n, 3), rng)
    return ImuData(t, f, np.zeros((n, 3))), ImuData(t, f + na, ng), k


def test_impact_velocity_step_keeps_the_corner():
    """The stop's deceleration (20 m/s^2) is clipped at 8 m/s^2: 0.12 m/s of the stop is not in
    the data. Without the impact (and without the sampling-error model) the ZUPTs after it
    spread that velocity over the move (the corner is off by ~58 mm, 120 sigma); with it the
    step is put at the impact: the corner is within 3 sigma of the noise-free run's and within
    2 mm, and the velocity mid-move keeps the value it had before the stop (within 3 sigma,
    < 5 mm/s). The sampling-error model alone (the default) sees the clipped sample's unresolved
    curvature and puts most of the step there too: corner 1.3 mm off, within 3 sigma."""
    clean, noisy, k = _slide(np.random.default_rng(0))
    rests = [(0, 200), (k + 5, len(clean))]
    ref = run_filter(clean, rests, PROF)
    acc = noisy.accel.copy()
    acc[:, 0] = np.clip(acc[:, 0], -8.0, 8.0)
    d = ImuData(noisy.t, acc, noisy.gyro)
    off = run_filter(d, rests, PROF, config=FilterConfig(sampling_error=False))
    on = run_filter(d, rests, PROF, impacts=[noisy.t[k]])
    alone = run_filter(d, rests, PROF)
    e_alone = alone.corners[1] - ref.corners[1]
    assert np.all(np.abs(e_alone) < 3 * np.sqrt(np.diag(alone.corner_cov)[3:6])) and np.all(np.abs(e_alone) < 3e-3)
    assert on.meta["n_impacts"] == 1 and off.meta["n_impacts"] == 0
    e_off = off.corners[1] - ref.corners[1]
    e_on = on.corners[1] - ref.corners[1]
    s_on = np.sqrt(np.diag(on.corner_cov)[3:6])
    assert abs(e_off[0]) > 0.03 and abs(e_off[0]) > 20 * np.sqrt(off.corner_cov[3, 3])
    assert np.all(np.abs(e_on) < 3 * s_on) and np.all(np.abs(e_on) < 2e-3)
    mid = 275
    dv = on.v[mid] - ref.v[mid]
    assert np.all(np.abs(dv) < 3 * on.std_v[mid]) and np.all(np.abs(dv) < 5e-3)
    assert abs(off.v[mid, 0] - ref.v[mid, 0]) > 0.05  # the spread the impact prevents
    # the same with the impact given as an object with its own sigma, and as a (t, sigma) pair
    class Hit:
        t = noisy.t[k]
        velocity_sigma = 0.5

    a = run_filter(d, rests, PROF, impacts=[Hit()])
    b = run_filter(d, rests, PROF, impacts=[(noisy.t[k], 0.5)])
    assert np.array_equal(a.corners, on.corners) and np.array_equal(b.corners, on.corners)


def test_impact_noise_is_the_documented_step():
    """The impact's epochs bracket every sample within tau/2 + one sample interval of it; at the
    epoch after, the covariance gains sigma^2 [[D^2 + tau^2/12, D], [D, 1]] in (p, v),
    D = epoch time - impact time (exactly: no update in between); rest epochs inside the
    bracket make no updates."""
    clean, _, k = _slide(np.random.default_rng(1))
    cfg = FilterConfig(impact_velocity_sigma=0.3, impact_duration_s=0.005)
    rests = [(0, 200)]
    ti = clean.t[k] - 0.004  # reach 0.0125 s: samples k-1 .. k may carry it
    on = run_filter(clean, rests, PROF, cfg, smooth=False, store_covariances=True, impacts=[ti])
    zero = run_filter(clean, rests, PROF, cfg, smooth=False, store_covariances=True, impacts=[(ti, 0.0)])
    assert np.array_equal(on.epoch_index, zero.epoch_index)
    e = int(np.searchsorted(on.epoch_index, k + 1))
    assert on.epoch_index[e] == k + 1 and k - 2 in on.epoch_index
    dP = on.meta["epoch_P_filter"][e] - zero.meta["epoch_P_filter"][e]
    D, s2 = clean.t[k + 1] - ti, 0.09
    assert np.allclose(np.diag(dP)[3:6], s2, rtol=1e-9)
    assert np.allclose(np.diag(dP)[0:3], s2 * (D * D + 0.005**2 / 12), rtol=1e-6)
    assert np.allclose(np.diag(dP[0:3, 3:6]), s2 * D, rtol=1e-6)
    assert np.allclose(dP[:, 6:], 0.0, atol=1e-18)
    # an impact inside a rest: no ZUPT between its bracket's ends, ZUPTs elsewhere in the rest
    inside = run_filter(clean, [(0, 200)], PROF, cfg, impacts=[clean.t[100]])
    zt = inside.zupt_t
    assert not np.any((zt > clean.t[98]) & (zt < clean.t[102])) and np.any(zt > clean.t[102])


def _static_with_gap(rng, n=1001, gap=(300, 318)):
    t = np.arange(n) / FS
    na, ng = _noise((n, 3), rng)
    acc = np.array([0.0, 0.0, 9.81]) + na
    gyr = ng.copy()
    a, b = gap
    for x in (acc, gyr):
        for j in range(3):
            x[a + 1:b, j] = np.interp(t[a + 1:b], [t[a], t[b]], [x[a, j], x[b, j]])
    return ImuData(t, acc, gyr, bridged=[(t[a], t[b])])


def test_bridged_gap_adds_the_documented_covariance():
    """A bridged (t0, t1), T = 0.18 s, with sigma_a (sigma_w = 0) adds exactly
    Var(dv) = sigma_a^2 T^2, Cov(dp, dv) = sigma_a^2 T^3/2, Var(dp) = sigma_a^2 T^4/4 at t1
    (n-frame attitude error: the accel deviation reaches v and p only); with sigma_w alone,
    Var(eps) = sigma_w^2 T^2. ``bridged=None`` reads ``imu.bridged``."""
    d = _static_with_gap(np.random.default_rng(2))
    T = 0.18

    def run(sa, sw):
        cfg = FilterConfig(bridge_accel_sigma=sa, bridge_gyro_sigma=sw)
        return run_filter(d, [(0, 200)], PROF, cfg, smooth=False, store_covariances=True)

    base, acc, gyr = run(0.0, 0.0), run(0.2, 0.0), run(0.0, 0.01)
    assert base.meta["n_bridged"] == 1
    e = int(np.searchsorted(base.epoch_index, 318))
    assert base.epoch_index[e] == 318 and base.epoch_index[e - 1] == 300
    dA = acc.meta["epoch_P_filter"][e] - base.meta["epoch_P_filter"][e]
    dG = gyr.meta["epoch_P_filter"][e] - base.meta["epoch_P_filter"][e]
    s2 = 0.04
    assert np.allclose(np.diag(dA)[3:6], s2 * T**2, rtol=1e-9)
    assert np.allclose(np.diag(dA[0:3, 3:6]), s2 * T**3 / 2, rtol=1e-9)
    assert np.allclose(np.diag(dA)[0:3], s2 * T**4 / 4, rtol=1e-9)
    assert np.allclose(np.diag(dG)[6:9], 1e-4 * T**2, rtol=1e-9)
    ignored = run_filter(d, [(0, 200)], PROF, FilterConfig(bridge_accel_sigma=0.2), smooth=False,
                         bridged=())
    assert ignored.meta["n_bridged"] == 0


def test_bridged_gap_keeps_the_corners_honest():
    """A 0.18-s drop-out early in a box move (high jerk), bridged by linear interpolation as a
    reader does: 16 seeded boxes. Corner-to-corner error over its sigma: with the bridged
    noise (sigma from the data next to the gap) the mean NEES is inside the 99 % band of
    chi2(3M)/M; its sigma is larger than without the gap (measured: 1.9 vs 1.3 mm), and
    without it the NEES is larger (measured over 20 seeds: 4.3 vs 2.2)."""
    m = box(0.3, 0.2, 0.1)
    M = 16
    nees = {True: [], False: []}
    sig = {True: [], False: []}
    for seed in range(M):
        rng = np.random.default_rng(300 + seed)
        d = simulate_imu(m, PROF, rng)
        t = d.t
        rests = np.searchsorted(t, m.rests)
        a0, a1 = m.moves[1]
        ia = int(np.searchsorted(t, a0 + 0.15 * (a1 - a0)))
        ib = ia + 18
        acc, gyr = d.accel.copy(), d.gyro.copy()
        for x in (acc, gyr):
            for j in range(3):
                x[ia + 1:ib, j] = np.interp(t[ia + 1:ib], [t[ia], t[ib]], [x[ia, j], x[ib, j]])
        gap = ImuData(t, acc, gyr, bridged=[(t[ia], t[ib])])
        truth = m.sample(t).p
        for use in (True, False):
            sol = run_filter(gap, rests, PROF, bridged=None if use else ())
            err = (sol.corners[2] - sol.corners[1]) - (truth[sol.corner_index[2]] - truth[sol.corner_index[1]])
            cc = sol.corner_cov
            C = cc[6:9, 6:9] + cc[3:6, 3:6] - cc[3:6, 6:9] - cc[6:9, 3:6]
            nees[use].append(err @ np.linalg.solve(C, err))
            sig[use].append(np.sqrt(np.trace(C)))
    lo, hi = chi2.ppf([0.005, 0.995], 3 * M) / M
    assert lo < np.mean(nees[True]) < hi
    assert np.mean(sig[True]) > 1.2 * np.mean(sig[False])
    assert np.mean(nees[False]) > np.mean(nees[True])


def _tremor_rests(rng, v_rms=0.01):
    """Flat phone, rests [0, 2 s) and [3, 9 s); during the second the phone is hand-held:
    x-tremor of several 5-10 Hz sines with random phases, RMS velocity ``v_rms``."""
    n = int(9 * FS) + 1
    t = np.arange(n) / FS
    na, ng = _noise((n, 3), rng)
    acc = np.array([0.0, 0.0, 9.81]) + na
    freqs = rng.uniform(5, 10, 6) * 2 * np.pi
    phases = rng.uniform(0, 2 * np.pi, 6)
    amp = v_rms * np.sqrt(2 / 6)  # velocity amplitude per sine
    held = t >= 3.0
    vel = sum(amp * np.sin(w * t + ph) for w, ph in zip(freqs, phases))
    accx = sum(amp * w * np.cos(w * t + ph) for w, ph in zip(freqs, phases))
    acc[held, 0] += accx[held]
    vel_true = np.where(held, vel, 0.0)
    return ImuData(t, acc, ng), [(0, 200), (310, n)], vel_true


def test_per_rest_zupt_sigma_makes_tremor_innovations_consistent():
    """Hand-held tremor of 10 mm/s RMS in the second rest. With that rest's ZUPT sigma set to
    the tremor velocity, its normalised x ZUPT innovations average ~1 (0.6-1.6 for ~55 of them,
    correlated tremor); with the default (0, a still phone) they are > 100 times too large.
    The first rest, given None, keeps the default: innovations identical in both runs. Passing
    None (or the default for every rest) reproduces today's filter exactly."""
    d, rests, _ = _tremor_rests(np.random.default_rng(4))
    base = run_filter(d, rests, PROF)
    held = run_filter(d, rests, PROF, zupt_sigma=[None, 0.01])
    second = held.zupt_t >= 3.1
    z_held = (held.zupt_innovations[second, 0] / held.zupt_std[second, 0]) ** 2
    z_base = (base.zupt_innovations[second, 0] / base.zupt_std[second, 0]) ** 2
    assert 0.6 < z_held.mean() < 1.6
    assert z_base.mean() > 100
    first = held.zupt_t < 2.0
    assert np.array_equal(held.zupt_innovations[first], base.zupt_innovations[first])
    assert np.isclose(held.meta["zupt_sigma_per_rest"][1], 0.01, rtol=1e-3)
    same = run_filter(d, rests, PROF, zupt_sigma=[0.0, None])
    assert np.array_equal(same.p, base.p) and np.array_equal(same.corner_cov, base.corner_cov)
    with pytest.raises(ValueError, match="one value per rest"):
        run_filter(d, rests, PROF, zupt_sigma=[0.01])


@pytest.mark.parametrize("field, value", [("accel_bias_sigma", 1e300), ("gyro_noise_density", 1.0)])
def test_diverging_state_names_the_implausible_profile_value(field, value):
    """An absurd profile makes the state non-finite: a one-line RecordingError (a ValueError
    the CLI prints) naming the profile value, not a 'zero norm quaternion' later."""
    d, rests, _ = _tremor_rests(np.random.default_rng(5))
    bad = dataclasses.replace(PROF, **{field: value})
    with pytest.raises(FilterDivergedError) as info:
        run_filter(d, rests, bad)
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert field in msg and "\n" not in msg and "non-finite" in msg


def _side_errors(sol, truth):
    """(|side error|, side sigma) of consecutive corners, m."""
    c, C = sol.corners, sol.corner_cov
    out = []
    for i in range(len(c) - 1):
        d = c[i + 1] - c[i]
        u = d / np.linalg.norm(d)
        a, b = slice(3 * i, 3 * i + 3), slice(3 * i + 3, 3 * i + 6)
        Ci = C[a, a] + C[b, b] - C[a, b] - C[b, a]
        true = np.linalg.norm(truth[sol.corner_index[i + 1]] - truth[sol.corner_index[i]])
        out.append((abs(np.linalg.norm(d) - true), np.sqrt(u @ Ci @ u)))
    return np.array(out)


def test_clack_onto_each_corner_measured_with_impacts():
    """The simulator's clack (lift 10 mm, drop, 14 g impact clipped at the 8 g range, sampled
    as interval means), 6 seeded realistic boxes, true rests, the impacts' times from the
    motion. Without impacts and without the sampling-error model the sides are off by
    centimetres (measured median 82 mm over 12 boxes) and never within 2 sigma; with the impacts
    the median is <= 3 mm (measured 2.2 mm over 12 boxes) and >= 80 % of the sides are within 2
    sigma (measured 98 %). The sampling-error model alone (the default, no impacts given) puts
    the lost velocity at the clipped samples too: median <= 3 mm (measured 1.1 mm) and >= 70 %
    within 2 sigma (measured 87 % over these 6 boxes, 92 % over 12: its sigma is the
    interpolation error's, not the clipping's, so it is a little small there)."""
    from phonenav.motion import realistic

    prof = PROF if PROF.accel_full_scale else dataclasses.replace(PROF, accel_full_scale=8 * 9.80665)
    on, off, alone = [], [], []
    for s in range(6):
        rng = np.random.default_rng(500 + s)
        m = realistic("box", size=rng.uniform(0.1, 0.6, 3), rng=rng, clack_lift_m=0.01)
        d = simulate_imu(m, prof, rng)
        rests = np.searchsorted(d.t, m.rests)
        truth = m.sample(d.t).p
        off.append(_side_errors(run_filter(d, rests, prof, config=FilterConfig(sampling_error=False)), truth))
        alone.append(_side_errors(run_filter(d, rests, prof), truth))
        on.append(_side_errors(run_filter(d, rests, prof, impacts=list(m.impact_windows.mean(axis=1))), truth))
    on, off, alone = np.concatenate(on), np.concatenate(off), np.concatenate(alone)
    assert np.median(alone[:, 0]) <= 3e-3 and np.mean(alone[:, 0] < 2 * alone[:, 1]) >= 0.7
    assert np.median(off[:, 0]) > 0.02 and np.mean(off[:, 0] < 2 * off[:, 1]) < 0.2
    assert np.median(on[:, 0]) <= 3e-3
    assert np.mean(on[:, 0] < 2 * on[:, 1]) >= 0.8


def _heel_strike_errors(rate_hz, seeds):
    """Per heel strike of noise-free simulated walks: the true integration error of the filter's
    mechanisation (one :func:`nav_step` per interval from the true state, summed from the heel
    strike to the stance) and the sampling-error sigma the filter models for it, m/s (n axes)."""
    from phonenav.eskf.events import unresolved_curvature
    from phonenav.frames import dcm_to_quat, gravity_n
    from phonenav.strapdown import nav_step
    from phonenav.walk import foot_walk

    err, model = [], []
    for s in seeds:
        tr = foot_walk(np.random.default_rng(s), n_strides=4, rate_hz=rate_hz)
        t, f, w, q = tr.t, tr.specific_force(9.81), tr.w_b, dcm_to_quat(tr.R)
        dt, m = 1.0 / rate_hz, unresolved_curvature(f)
        for hs, (st, _) in zip(tr.meta["heel_strike_s"], tr.rests[1:]):
            e, var = np.zeros(3), np.zeros(3)
            for i in range(int(np.floor(hs * rate_hz)), int(np.ceil(st * rate_hz))):
                qq, vv, pp = q[i].copy(), tr.v[i].copy(), tr.p[i].copy()
                nav_step(qq, vv, pp, w[i], w[i + 1], f[i], f[i + 1], dt, gravity_n(9.81))
                e += vv - tr.v[i + 1]
                var += (dt / 12 * tr.R[i] @ m[i + 1]) ** 2
            err.append(e)
            model.append(np.sqrt(var))
    return np.array(err), np.array(model)


@pytest.mark.parametrize("rate_hz", [100.0, 400.0])
def test_sampling_error_sigma_matches_the_heel_strike_integration_error(rate_hz):
    """A heel strike (1.5-3 g ringing at 15-25 Hz, 8 ms decay) is barely resolved at 100 Hz: the
    straight line between samples loses ~0.12 m/s of vertical velocity per strike. The modelled
    ``(dt/12) |m|`` per sample (``m`` the unresolved curvature), summed as white, must predict
    that error's RMS within a factor 1.6 at both rates (measured: the true RMS is 1.21x the
    modelled at 100 Hz, 0.87x at 200 Hz, 0.77x at 400 Hz)."""
    err, model = _heel_strike_errors(rate_hz, range(8))
    ratio = np.sqrt(np.mean(err[:, 2] ** 2) / np.mean(model[:, 2] ** 2))
    assert 1 / 1.6 <= ratio <= 1.6
    assert np.sqrt(np.mean(err[:, 2] ** 2)) > (0.05 if rate_hz == 100 else 0.003)  # not a trivial match


def test_sampling_error_of_white_noise_is_a_small_clipped_share():
    """On white noise alone the unresolved curvature ``m`` carries only the noise
    (``E m^2 = 5.93 sigma^2`` per axis), which the process noise already has: the kernel
    subtracts that share and floors at 0, so what is left is ~2.0 % of the white noise's own
    velocity variance (without the subtraction 4.1 %). Resolved input adds nothing: a quadratic
    and a slow sinusoid (10 Hz at 100 Hz: ``u = (1 - cos 0.63) d``) give ``m = u`` and, for the
    quadratic, exactly 0; a Nyquist-rate alternation ``+-A`` gives ``m = d = 4 A``, variance
    ``(dt/12)^2 (4 A)^2``."""
    from phonenav.eskf.forward import _sampling_error

    rng = np.random.default_rng(3)
    n, dt, q = 20000, 1.0 / FS, PROF.accel_noise_density
    acc = q / np.sqrt(dt) * rng.standard_normal((n, 3))
    gyr = np.zeros((n, 3))
    qc = np.zeros(15)
    qc[3:6] = q**2
    qc[6:9] = 1.0
    out = np.zeros(12)
    for j in range(2, n - 2):
        _sampling_error(acc, gyr, j, dt, np.eye(3), False, qc, 0.0, out)
    share = out[:3] / ((n - 4) * q**2 * dt)
    assert np.all((share > 0.015) & (share < 0.026))
    tt = np.arange(5) * dt
    slow = np.sin(2 * np.pi * 10.0 * tt + 0.3)
    d = slow[3] - 2 * slow[2] + slow[1]
    for x, expected in ((3.0 * tt**2, 0.0), (slow, (dt / 12 * (1 - np.cos(2 * np.pi * 0.1)) * d) ** 2),
                        (0.5 * (-1.0) ** np.arange(5), (dt / 12 * 4 * 0.5) ** 2)):
        acc = np.column_stack([x, np.zeros(5), np.zeros(5)])
        out[:] = 0.0
        _sampling_error(acc, np.zeros((5, 3)), 2, dt, np.eye(3), False, np.zeros(15), 0.5, out)
        assert out[0] == pytest.approx(expected, rel=1e-6, abs=1e-30)
        assert out[3] == pytest.approx(0.5 * expected, rel=1e-6, abs=1e-30)
        assert out[6] == pytest.approx(0.25 * expected, rel=1e-6, abs=1e-30)
        assert out[1] == 0.0 and out[9] == 0.0


def test_the_kernels_unresolved_curvature_is_the_numpy_reference():
    from phonenav.eskf.events import unresolved_curvature
    from phonenav.eskf.forward import _unresolved

    x = np.random.default_rng(5).normal(size=(40, 3)) + np.sin(np.arange(40) / 3.0)[:, None]
    ref = unresolved_curvature(x)
    kernel = np.array([[_unresolved(x, j, a) for a in range(3)] for j in range(2, 38)])
    np.testing.assert_allclose(kernel, ref[2:-2], rtol=0, atol=1e-12)
    assert not ref[:2].any() and not ref[-2:].any()
