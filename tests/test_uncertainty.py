"""Tests for phonenav.uncertainty and the profile's prior fields: the nuisance posterior against an
augmented GLS, the Gaussian product, the offset always in the covariance, the priors' JSON."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from phonenav import imu as imu_mod
from phonenav import motion
from phonenav.data import RecordingError
from phonenav.imu import SensorProfile, preset
from phonenav.io import read_profile, write_profile
from phonenav.measure import MeasureConfig, measure
from phonenav.uncertainty import combine, nuisance_update, split_nuisance


def test_combine_is_the_gaussian_product():
    m, s = combine(0.0, 0.03, 0.02, 0.01)
    assert s == pytest.approx(1 / np.sqrt(1 / 0.03**2 + 1 / 0.01**2))
    assert m == pytest.approx(0.02 * (1 / 0.01**2) / (1 / 0.03**2 + 1 / 0.01**2))
    assert combine(0.001, 0.002, None, None) == (0.001, 0.002)
    assert combine(0.001, 0.002, 0.5, float("inf")) == (0.001, 0.002)
    assert combine(0.001, 0.0, 0.5, 0.01) == (0.001, 0.0)  # a known value stays known


def test_nuisance_update_equals_the_augmented_gls():
    """y = A theta + B nu + e, nu ~ N(0, S), e ~ N(0, C): the posterior of nu from the residual of the
    fit without nu equals the nu block of the GLS with [A B] and the prior as pseudo-observations."""
    rng = np.random.default_rng(3)
    n, p, q = 18, 9, 4
    A = rng.normal(size=(n, p))
    B = rng.normal(size=(n, q))
    L = rng.normal(size=(n, n)) * 0.1
    C = L @ L.T + 0.01 * np.eye(n)
    s = np.array([0.5, 2.0, 0.0, 1.0])  # the third is known
    y = A @ rng.normal(size=p) + B @ (s * rng.normal(size=q)) + np.linalg.cholesky(C) @ rng.normal(size=n)
    W = np.linalg.inv(C)
    theta = np.linalg.solve(A.T @ W @ A, A.T @ W @ y)
    mean, cov = nuisance_update(y - A @ theta, A, C, B, s)
    # augmented GLS over the free nuisances
    free = s > 0
    X = np.hstack([A, B[:, free]])
    N = X.T @ W @ X
    N[p:, p:] += np.diag(1 / s[free] ** 2)
    Ninv = np.linalg.inv(N)
    sol = Ninv @ X.T @ W @ y
    np.testing.assert_allclose(mean[free], sol[p:], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(cov[np.ix_(free, free)], Ninv[p:, p:], rtol=1e-6, atol=1e-12)
    assert mean[2] == 0.0 and np.all(cov[2] == 0.0)
    # no redundancy: the prior comes back
    m0, c0 = nuisance_update(y, None, C, B, s)
    assert np.all(m0 == 0) and np.allclose(c0, np.diag(s**2))


def test_split_nuisance_adds_up():
    rng = np.random.default_rng(4)
    B1, B2 = rng.normal(size=(12, 1)), rng.normal(size=(12, 3))
    M = rng.normal(size=(4, 4))
    S = M @ M.T
    parts = split_nuisance([B1, B2], S)
    B = np.hstack([B1, B2])
    np.testing.assert_allclose(parts[0] + parts[1], B @ S @ B.T, atol=1e-12)


# ------------------------------------------------------------------------------------------------
# profile priors


def test_prior_fields_round_trip_and_validate(tmp_path):
    p = dataclasses.replace(preset("uncalibrated-phone"), accel_gyro_offset=-0.012, accel_gyro_offset_sigma=0.004,
                            lever_arm=(0.03, -0.06, 0.001), lever_arm_sigma=0.002)
    path = tmp_path / "p.json"
    write_profile(path, p)
    d = json.loads(path.read_text())
    assert d["units"]["accel_gyro_offset"] == "s" and d["units"]["lever_arm"] == "m"
    q = read_profile(path)
    assert q.accel_gyro_offset == -0.012 and q.accel_gyro_offset_sigma == 0.004
    assert q.lever_arm == (0.03, -0.06, 0.001) and q.lever_arm_sigma == 0.002
    assert SensorProfile.from_dict(p.to_dict()) == p
    for bad, word in (({"accel_gyro_offset_sigma": -0.001}, ">= 0"), ({"accel_gyro_offset": 20.0}, "seconds, not ms"),
                      ({"lever_arm": [70.0, 0.0, 0.0]}, "metres, not mm"), ({"lever_arm_sigma": float("nan")}, "finite"),
                      ({"lever_arm": [0.0, 0.0]}, "3 finite numbers")):
        with pytest.raises(ValueError, match=word):
            SensorProfile.from_dict({**p.to_dict(), **bad})
    d["units"]["accel_gyro_offset"] = "ms"
    path.write_text(json.dumps(d))
    with pytest.raises(RecordingError, match="unit 'ms' given"):
        read_profile(path)


def test_presets_priors():
    u, s = preset("uncalibrated-phone"), preset("smartphone")
    assert u.accel_gyro_offset_sigma == 0.030 and u.lever_arm_sigma == 0.04
    assert s.accel_gyro_offset_sigma == 0.002 and s.lever_arm_sigma == 0.0
    assert "CDD" in u.sources["accel_gyro_offset_sigma"]


# ------------------------------------------------------------------------------------------------
# the offset always enters the covariance


@pytest.fixture(scope="module")
def hump_box():
    """A box whose every move has one smooth wobble hump, gyro stamped 25 ms late."""
    rng = np.random.default_rng(31)
    mot = motion.realistic("box", (0.4, 0.3, 0.2), rng=rng, wobble_cycles=(0.0, 0.0), wobble_deg=(3.0, 5.0))
    sim = imu_mod.simulate(mot, preset("smartphone"), rng, artefacts=imu_mod.StreamArtefacts(gyro_delay=0.025))
    return sim


def test_offset_always_enters_the_covariance(hump_box):
    """Prior only (no estimation): the term is exactly J sigma_0^2 J^T with the prior's sigma, the
    shift is the prior's mean; estimated: the term is there with the posterior's smaller sigma."""
    from phonenav.corner_errors import offset_corner_jacobian

    prof = dataclasses.replace(preset("smartphone"), accel_gyro_offset=0.004, accel_gyro_offset_sigma=0.03)
    m = measure(hump_box.imu, "box", MeasureConfig(profile=prof, time_align=False))
    assert m.time_offset.applied_s == 0.004 and m.time_offset.sigma_s == 0.03 and not m.time_offset.measured
    z = list(m.rests.zupt_rests)
    idx = np.array([[z[k].i_start, z[k].i_end - 1] for k in m.rests.corners])
    J = offset_corner_jacobian(m.solution.t, m.solution.R, m.recording.accel, m.recording.gyro, idx)
    np.testing.assert_allclose(m.errors.terms["time_offset"], 0.03**2 * np.outer(J, J), rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(J)) > 0.05  # m/s: a hump moves a corner by > 0.05 mm per ms
    assert "time-offset-marginalised" in m.codes
    b = m.budget["length"]
    assert b["time_offset"] > 0 and b["total"] ** 2 == pytest.approx(sum(v**2 for k, v in b.items() if k != "total"))
    e = measure(hump_box.imu, "box", MeasureConfig(profile=prof))
    assert 0 < e.time_offset.sigma_s < 0.5 * 0.03 and e.time_offset.fit_used
    assert abs(e.time_offset.offset_s - 0.025) < 3 * e.time_offset.sigma_s
    assert np.all(np.diag(e.errors.terms["time_offset"]) >= 0) and np.trace(e.errors.terms["time_offset"]) > 0
    d = e.to_dict()
    assert d["accel_gyro_offset_s"] == pytest.approx(e.time_offset.offset_s)
    assert set(d["sigma_budget"]["quantities"]["A->B"]) == {"filter", "placement", "scale_misalignment", "time_offset",
                                                            "lever_arm", "total"}


def test_gyro_misalignment_columns_follow_the_filter():
    """A phone whose only error is a 1 % gyro misalignment, turned up to 90 deg between corners
    (style turn): the side errors the sensitivities recomputed through the filter (all nine gyro
    columns) predict from the true misalignment match the measured ones (within 0.25 mm + 15 %),
    where the analytic columns overstate them; with the default screening the turns' columns are
    among the recomputed ones."""
    from phonenav.corner_errors import sensor_error_jacobian

    sm = preset("smartphone")
    sim_prof = dataclasses.replace(sm.only("scale_misalignment"), accel_scale_sigma=0.0, accel_misalignment_sigma=0.0,
                                   gyro_scale_sigma=0.0, gyro_misalignment_sigma=0.01)
    prof = dataclasses.replace(sm, gyro_misalignment_sigma=0.01)
    over = []
    for seed in (11, 12):
        rng = np.random.default_rng(seed)
        mot = motion.realistic("box", (0.4, 0.3, 0.2), rng=rng, style="turn")
        sim = imu_mod.simulate(mot, sim_prof, rng)
        assert measure(sim.imu, "box", MeasureConfig(profile=prof, time_align=False)).errors.refined
        m = measure(sim.imu, "box", MeasureConfig(profile=prof, time_align=False, sensor_refine_share=0.0))
        assert m.errors.refined == list(range(9, 18))
        e = sim.truth.errors
        vec = np.concatenate([np.zeros(9), (np.diag(e.gyro_scale) + e.gyro_misalignment).ravel()])
        P = np.asarray(m.solution.corners)[np.asarray(m.rests.corners, int)]
        u = np.diff(P, axis=0) / np.linalg.norm(np.diff(P, axis=0), axis=1)[:, None]
        actual = np.linalg.norm(np.diff(P, axis=0), axis=1) - np.linalg.norm(np.diff(sim.truth.corners, axis=0), axis=1)
        pred = np.sum(u * np.diff((m.errors.sensitivity["scale_misalignment"] @ vec).reshape(-1, 3), axis=0), axis=1)
        assert np.all(np.abs(pred - actual) < 2.5e-4 + 0.15 * np.abs(actual)), (pred, actual)
        z = list(m.rests.zupt_rests)
        idx = np.array([[z[k].i_start, z[k].i_end - 1] for k in m.rests.corners])
        B = sensor_error_jacobian(m.solution.t, m.solution.R, m.recording.accel, m.recording.gyro, idx)
        analytic = np.sum(u * np.diff((B @ vec).reshape(-1, 3), axis=0), axis=1)
        over.append(np.max(np.abs(analytic)) / max(np.max(np.abs(actual)), 1e-4))
    assert max(over) > 3.0


def test_calibrate_recovers_a_known_offset_and_writes_it_into_the_profile(tmp_path):
    """12-pose recordings of an uncalibrated phone with the gyro late (or the accelerometer's 20 Hz
    low-pass): the offset is recovered within 3 of its sigmas, the sigma is below 12 ms (the prior
    is 30 ms), and the calibrated profile carries it (prior x estimate, 2 ms between sessions)."""
    from phonenav.characterize import OFFSET_SESSION_SIGMA_S, calibrate_multiposition

    z = []
    for seed, delay, lp in ((1, 0.035, 0.0), (2, -0.045, 0.0), (3, 0.0, 20.0), (4, 0.05, 20.0)):
        rng = np.random.default_rng(seed)
        art = imu_mod.StreamArtefacts(gyro_delay=delay, accel_lowpass_hz=lp)
        sim = imu_mod.simulate(motion.poses(12), preset("uncalibrated-phone"), rng, artefacts=art)
        cal = calibrate_multiposition(sim.imu)
        true = sim.truth.accel_gyro_offset
        assert 0 < cal.accel_gyro_offset_sigma < 0.012
        z.append((cal.accel_gyro_offset - true) / cal.accel_gyro_offset_sigma)
        prof = cal.to_profile()
        assert prof.accel_gyro_offset_sigma >= OFFSET_SESSION_SIGMA_S
        assert prof.accel_gyro_offset_sigma < 0.8 * preset("uncalibrated-phone").accel_gyro_offset_sigma
        assert abs(prof.accel_gyro_offset - true) < 3 * prof.accel_gyro_offset_sigma
        assert "turns" in prof.sources["accel_gyro_offset"]
    assert np.all(np.abs(z) < 3.0)
    write_profile(tmp_path / "cal.json", prof)
    assert read_profile(tmp_path / "cal.json").accel_gyro_offset == pytest.approx(prof.accel_gyro_offset)


@pytest.mark.parametrize("order", [1, 4])
@pytest.mark.parametrize("cutoff_hz, tol_ms", [(50.0, 2.0), (20.0, 2.0), (5.0, 5.0)])
def test_lowpass_group_delay_is_measured_as_an_offset(order, cutoff_hz, tol_ms):
    """A Butterworth low-pass on either stream acts at the hand's frequencies (0.2-2 Hz) as a delay
    of its DC group delay (3-83 ms for order 1-4 at 50-5 Hz): measure's posterior offset matches it
    within 2 ms down to a 20 Hz cut-off, within 5 ms at 5 Hz where the wobble reaches a fifth of the
    cut-off and the delay there falls short of the DC value (the approximation's limit)."""
    sm = preset("smartphone")
    wide = dataclasses.replace(sm, accel_gyro_offset_sigma=0.05)
    for k, which in enumerate(("accel", "gyro")):
        rng = np.random.default_rng([71, order, int(cutoff_hz), k])
        mot = motion.realistic("box", (0.4, 0.3, 0.2), rng=rng, style="cycles")
        art = imu_mod.StreamArtefacts(**{f"{which}_lowpass_hz": cutoff_hz, f"{which}_lowpass_order": order},
                                      accel_rate_hz=200.0, gyro_rate_hz=200.0)
        sim = imu_mod.simulate(mot, sm, rng, artefacts=art)
        true = sim.truth.accel_gyro_offset
        assert abs(true) == pytest.approx(imu_mod.lowpass_group_delay(cutoff_hz, order))
        m = measure(sim.imu, "box", MeasureConfig(profile=wide))
        assert abs(m.time_offset.offset_s - true) < tol_ms * 1e-3


def test_sigma_honest_both_ways_on_a_held_out_hand():
    """40 boxes of the held-out `wander` hand, gyro stamps U(-60, 60) ms off and the prior that
    range implies (sigma 34.6 ms): 2-sigma coverage of the sides within [0.85, 0.995] and median
    |err|/sigma within [0.45, 0.95] (0.67 for an honest Gaussian); the offset's posterior holds the
    truth within 3 of its sigmas in >= 95 % of the boxes; where it counts as measured (posterior
    sigma <= 1.5 ms) it is within 3 ms, elsewhere the notice says it was marginalised. Nothing
    here was tuned on `wander`."""
    from phonenav.accuracy.study import true_values

    prof = dataclasses.replace(preset("smartphone"), accel_gyro_offset_sigma=0.0346)
    z, hits, marg_ok, zd = [], [], [], []
    for k in range(40):
        rng = np.random.default_rng([1777, k])
        size = tuple(rng.uniform(0.1, 0.6, 3))
        mot = motion.realistic("box", size, rng=rng, style="wander")
        d = float(rng.uniform(-0.06, 0.06))
        sim = imu_mod.simulate(mot, preset("smartphone"), rng, artefacts=imu_mod.StreamArtefacts(gyro_delay=d))
        m = measure(sim.imu, "box", MeasureConfig(profile=prof))
        tv = true_values("box", size)
        z += [abs(getattr(m, q) - tv[q]) / getattr(m, f"{q}_sigma") for q in ("length", "width", "height")]
        zd.append(abs(m.time_offset.offset_s - d) / m.time_offset.sigma_s)
        if m.time_offset.measured:
            hits.append(abs(m.time_offset.offset_s - d) < 0.003)
        else:
            marg_ok.append("time-offset-marginalised" in m.codes)
    z = np.asarray(z)
    assert 0.85 <= np.mean(z < 2) <= 0.995
    assert 0.45 <= np.median(z) <= 0.95
    assert np.mean(np.asarray(zd) < 3) >= 0.95
    assert all(hits) and all(marg_ok)
