"""Randomised artefact families, the held-out split, the low-pass orders and the accelerometer front ends."""

import math

import numpy as np
import pytest
from scipy import signal

from phonenav import accuracy, imu
from phonenav import motion as mo
from phonenav.accuracy import families as fam
from phonenav.artefacts import Artefacts
from phonenav.frames import GRAVITY, gravity_n
from phonenav.imu.model import interval_mean
from phonenav.units import G0

N_DRAWS = 400


def _draws(name, n=N_DRAWS, seed=0):
    rng = np.random.default_rng(seed)
    return [dict(fam.draw_family(name, rng).values) for _ in range(n)]


def _covers(x, lo, hi, log=False, frac=0.1):
    """All of x in [lo, hi] and both ends reached to within frac of the (log) span."""
    x = np.asarray(x, float)
    assert np.all((x >= lo - 1e-15) & (x <= hi + 1e-15)), (x.min(), x.max(), lo, hi)
    f = np.log if log else (lambda v: v)
    span = f(hi) - f(lo)
    assert f(x.min()) - f(lo) < frac * span and f(hi) - f(x.max()) < frac * span


def test_splits_share_neither_a_seed_nor_a_style():
    dev, held = accuracy.SPLITS["dev"], accuracy.SPLITS["held_out"]
    assert not set(dev.styles) & set(held.styles)
    assert set(dev.styles) | set(held.styles) == set(mo.STYLES)
    assert dev.owns_seed(dev.seed) and not held.owns_seed(dev.seed)
    assert held.owns_seed(held.seed) and not dev.owns_seed(held.seed)
    assert dev.owns_seed(999) and held.owns_seed(1000) and not dev.owns_seed(1000)
    for name in accuracy.FAMILIES:
        d, h = fam.family_config(name, "dev", 3), fam.family_config(name, "held_out", 3)
        assert d.seed != h.seed and not set(d.motion["style"]) & set(h.motion["style"])
    with pytest.raises(ValueError, match="held_out seed"):
        fam.family_config("clean", "held_out", 3, seed=5)
    with pytest.raises(ValueError, match="dev seed"):
        fam.family_config("clean", "dev", 3, seed=1000)


def test_offset_and_rate_draws_cover_their_ranges():
    d = _draws("time_offset")
    _covers([x["gyro_delay"] for x in d], *fam.OFFSET_S)
    assert np.mean([x["gyro_delay"] < 0 for x in d]) == pytest.approx(0.5, abs=0.1)
    for k in ("accel_rate", "gyro_rate"):
        _covers([x[k] for x in d], *fam.RATE_HZ, log=True)
    r = _draws("rates")
    # log-uniform: half the draws below the geometric mean
    assert np.mean([x["accel_rate"] < math.sqrt(50 * 500) for x in r]) == pytest.approx(0.5, abs=0.08)


def test_lowpass_draws_orders_streams_and_cut_offs():
    d = _draws("lowpass")
    cuts = [v for x in d for k, v in x.items() if k.endswith("_lowpass")]
    _covers(cuts, *fam.LOWPASS_HZ, log=True)
    orders = [v for x in d for k, v in x.items() if k.endswith("_order")]
    assert sorted(set(orders)) == [1, 2, 3, 4]
    kinds = [("accel_lowpass" in x, "gyro_lowpass" in x) for x in d]
    for k in ((True, False), (False, True), (True, True)):
        assert kinds.count(k) / len(d) == pytest.approx(1 / 3, abs=0.08)
    for x in d:  # a cut-off above 0.4 x the stream's rate raises that rate; never above Nyquist
        for s in ("accel", "gyro"):
            if f"{s}_lowpass" in x:
                assert x[f"{s}_lowpass"] <= 0.4 * x.get(f"{s}_rate", 100.0) + 1e-9
        Artefacts(tuple(x.items())).stream()  # a valid stream model
    m = _draws("mixture", 600)
    for x in m:
        for s in ("accel", "gyro"):
            if f"{s}_lowpass" in x and f"{s}_rate" in x:
                assert x[f"{s}_lowpass"] <= 0.4 * x[f"{s}_rate"] + 1e-9


def test_hand_clack_clump_dropout_and_calibration_draws():
    h = _draws("hand")
    _covers([x["tremor"][0] for x in h], *fam.TREMOR_M, log=True)
    assert np.mean([x["tremor"][0] < 1e-4 for x in h]) == pytest.approx(0.5, abs=0.08)  # 2 decades, log-uniform
    _covers([x["drift"] for x in h], *fam.DRIFT_M)
    assert all(x["tremor_hz"] == fam.TREMOR_HZ for x in h)
    c = _draws("clack")
    _covers([x["clack"] for x in c], *fam.CLACK_DROP_M, log=True)
    _covers([x["clack_contact"] for x in c], *fam.CLACK_CONTACT_S, log=True)
    ranges = [x["accel_range"] for x in c]
    assert set(ranges) == {0.0, 4.0, 8.0, 16.0} and ranges.count(0.0) / len(c) == pytest.approx(0.5, abs=0.08)
    assert {x["accel_frontend"] for x in c} == {"point", "mean"}
    assert {x["clump"] for x in _draws("clumps")} == set(range(2, 11))
    dd = _draws("dropouts")
    _covers([x["dropout"] / 100.0 for x in dd], 0.01, 0.1, log=True, frac=0.15)
    assert {x["dropout_count"] for x in dd} == {1, 2, 3, 4, 5}
    u = _draws("uncalibrated")
    for k, rng in (("accel_scale", fam.ACCEL_SCALE), ("accel_misalignment", fam.ACCEL_MISALIGNMENT),
                   ("accel_bias", fam.ACCEL_BIAS), ("gyro_bias", fam.GYRO_BIAS)):
        _covers([x[k] for x in u], *rng, log=True)
    assert {x["calibrate"] for x in _draws("calibrated")} == {6, 12}


def test_mixture_has_at_least_two_parts_each_half_the_time():
    rng = np.random.default_rng(1)
    parts = [fam.mixture_parts(rng) for _ in range(3000)]
    assert min(len(p) for p in parts) == 2 and max(len(p) for p in parts) == len(fam.MIXTURE_PARTS)
    # P(part | >= 2 of 7 present) = (1/2)(1 - 2^-6) / (1 - 8/128) = 0.525
    want = 0.5 * (1 - 2.0**-6) / (1 - 8 / 128)
    for name in fam.MIXTURE_PARTS:
        assert np.mean([name in p for p in parts]) == pytest.approx(want, abs=0.03)
    for x in _draws("mixture", 300):
        if "accel_scale" in x:
            assert x["calibrate"] in (6, 12)  # the uncalibrated phone is always calibrated first
        if "clack" in x:  # a soft clack
            assert x["clack"] <= fam.SOFT_CLACK_DROP_M[1] and x["clack_contact"] >= fam.SOFT_CLACK_CONTACT_S[0]


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_butterworth_group_delay_at_dc_is_analytic(order):
    """tau = 1 / (wc sin(pi / 2n)), n = 1..4: the sum over the poles of -Re(p) / |p|^2."""
    fc, fs = 12.0, 200.0
    wc = 2 * math.pi * fc
    tau = imu.lowpass_group_delay(fc, order)
    poles = wc * np.exp(1j * np.pi * (2 * np.arange(1, order + 1) + order - 1) / (2 * order))
    assert tau == pytest.approx(float(np.sum(-poles.real / np.abs(poles) ** 2)), rel=1e-12)
    assert tau == pytest.approx({1: 1.0, 2: math.sqrt(2), 3: 2.0, 4: 2.6131259}[order] / wc, rel=1e-6)
    b, a = imu.butterworth(fc, fs, order)
    assert np.sum(b) / np.sum(a) == pytest.approx(1.0, rel=1e-9)
    _, gd = signal.group_delay((b, a), w=[0.05, 0.2], fs=fs)
    np.testing.assert_allclose(gd / fs, tau, rtol=2e-3)
    # 3 dB at the (un-prewarped) cut-off mapped through the bilinear transform
    fd = fs / math.pi * math.atan(math.pi * fc / fs)
    _, h = signal.freqz(b, a, worN=[fd], fs=fs)
    assert abs(h[0]) == pytest.approx(1 / math.sqrt(2), rel=1e-6)


def test_simulated_lowpass_delays_the_stream_by_its_group_delay():
    t = np.arange(0, 8, 0.002)
    m = mo.realistic("rectangle", (0.3, 0.2), np.random.default_rng(4), style="hump")
    prof = imu.preset("ideal")
    ref = imu.simulate(m, prof, 1).truth.streams
    for order in (1, 4):
        art = imu.StreamArtefacts(gyro_lowpass_hz=8.0, gyro_lowpass_order=order)
        sim = imu.simulate(m, prof, 1, artefacts=art)
        tau = imu.lowpass_group_delay(8.0, order)
        assert sim.truth.accel_gyro_offset == pytest.approx(tau)
        # lag that best aligns the filtered gyro with the unfiltered one
        lags = np.arange(0.0, 0.08, 1e-4)
        g0, g1 = ref.gyro[:, 0], sim.truth.streams.gyro[:, 0]
        cost = [np.sum((np.interp(ref.t_gyro, ref.t_gyro + L, g0) - g1) ** 2) for L in lags]
        assert lags[int(np.argmin(cost))] == pytest.approx(tau, abs=2e-3)
    del t


def test_integrating_front_end_is_the_boxcar_integral_of_the_analytic_signal():
    """Without rotation f_b = R^T (a - g_n) and R is constant, so the mean over [t - dt/2, t + dt/2]
    is R^T ((v(t + dt/2) - v(t - dt/2)) / dt - g_n) exactly, impacts included."""
    m = mo.realistic("box", (0.4, 0.3, 0.2), np.random.default_rng(1), style="none",
                     clack_lift_m=0.01, clack_contact_s=0.003)
    fs = 200.0
    dt = 1.0 / fs
    prof = imu.SensorProfile(accel_rate_hz=fs, gyro_rate_hz=fs, output_rate_hz=fs, accel_full_scale=0.0)
    sim = imu.simulate(m, prof, 0, artefacts=imu.StreamArtefacts(accel_frontend="mean"))
    t = sim.truth.streams.t_accel
    lo, hi = m.sample(t - dt / 2), m.sample(t + dt / 2)
    exact = np.einsum("nji,nj->ni", m.sample(t).R, (hi.v - lo.v) / dt - gravity_n(GRAVITY))
    np.testing.assert_allclose(sim.truth.streams.accel, exact, atol=1e-9)
    near = np.zeros(t.size, bool)
    for a, b in m.impact_windows:
        near |= (t + dt / 2 > a) & (t - dt / 2 < b)
    assert near.sum() >= len(m.impact_windows)
    # a point-sampling front end misses what a 3 ms impact does between its samples
    pt = imu.simulate(m, prof, 0, artefacts=imu.StreamArtefacts(accel_frontend="point")).truth.streams.accel
    assert np.abs(pt[near] - exact[near]).max() > 10.0


def test_integrating_front_end_with_rotation_and_clipping_matches_fine_quadrature():
    m = mo.realistic("box", (0.4, 0.3, 0.2), np.random.default_rng(2), style="wander",
                     clack_lift_m=0.015, clack_contact_s=0.002)
    fs, full = 100.0, 4 * G0
    dt = 1 / fs
    t = np.arange(0, m.duration, dt)
    f = interval_mean(m, t, dt, GRAVITY, full)
    pick = np.unique(np.concatenate([np.arange(0, t.size, 97)] + [np.flatnonzero(np.abs(t - c) < dt)
                                                                  for c in m.impact_windows.ravel()]))
    for i in pick:
        x = np.linspace(t[i] - dt / 2, t[i] + dt / 2, 40001)
        ref = np.clip(m.sample(x).specific_force(GRAVITY), -full, full)
        ref = np.trapezoid(ref, x, axis=0) / dt
        np.testing.assert_allclose(f[i], ref, atol=2e-3)


def test_clack_contact_time_sets_the_pulse():
    for h, tau in ((0.002, 0.03), (0.02, 0.002), (0.01, 0.01)):
        c = mo.Clack(np.array([[0.0, 1.0]]), np.array([[1.0, 3.0]]), h, mo.Clack.peak_for_contact(h, tau))
        assert c.pulse_s == pytest.approx(tau, rel=1e-12)
        assert c.delta == pytest.approx(c.impact_speed * tau / 2, rel=1e-12)


def test_family_run_measures_one_recording_with_both_profiles():
    cfg = fam.family_config("calibrated", "dev", 2)
    rec = accuracy.simulate_run(cfg, 0)
    by = rec["by_profile"]
    assert set(by) == {"matching", "default"}
    assert by["default"]["profile"] == "uncalibrated-phone"
    assert "uncalibrated" in by["matching"]["profile"] and by["matching"]["profile"] != "uncalibrated-phone"
    assert rec["style"] in accuracy.SPLITS["dev"].styles and any(a.startswith("calibrate=") for a in rec["artefacts"])
    for r in by.values():
        assert r["ok"] and len(r["rest_errors_s"]) == 6 and "reliable" in r
        assert r["truth"] == by["matching"]["truth"]
    # the same box, simulated once: the same rest boundaries are scored for both
    res = accuracy.StudyResult(cfg, [by["matching"]])
    m = accuracy.family_metrics(res)
    assert m["rests_true"] == 6 and m["boxes"] == 1 and "offset_median_ms" not in m


def test_effective_offset_is_the_simulated_one_and_the_prior_its_spread():
    m = mo.realistic("rectangle", (0.2, 0.1), np.random.default_rng(0), move_range=(1.0, 1.0), rest_range=(1.0, 1.0))
    rng = np.random.default_rng(3)
    for _ in range(6):
        art = fam.draw_family("mixture", rng)
        values = dict(art.values)
        sim = imu.simulate(m, imu.preset("ideal"), 0, artefacts=art.stream())
        assert fam.effective_offset(values) == pytest.approx(sim.truth.accel_gyro_offset, abs=1e-15)
    mean, std = fam.offset_prior("time_offset")
    assert abs(mean) < 2e-3 and std == pytest.approx(0.12 / math.sqrt(12), rel=0.05)  # U(-60, 60) ms
    assert fam.offset_prior("clean") == (0.0, 0.0)
