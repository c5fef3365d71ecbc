"""Tests for phonenav.timealign: the accelerometer-gyro time offset recovered from a realistic box."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.signal import butter, group_delay, lfilter

from phonenav import imu as imu_mod
from phonenav import motion
from phonenav.data import align_streams
from phonenav.timealign import apply_time_offset, estimate_time_offset


def _streams(seed: int, wobble_deg=(1.0, 5.0)):
    """Raw streams of a hand-held box: accelerometer 100 Hz, gyro 59 Hz (the issue's phone)."""
    rng = np.random.default_rng(seed)
    mot = motion.realistic("box", rng=rng, wobble_deg=wobble_deg)
    prof = imu_mod.preset("smartphone")
    prof.accel_rate_hz, prof.gyro_rate_hz = 100.0, 59.0
    st = imu_mod.simulate(mot, prof, rng).truth.streams
    return {"t_accel": st.t_accel, "accel": st.accel, "t_gyro": st.t_gyro, "gyro": st.gyro}


def _recording(s, gyro_late_s=0.0, accel=None):
    return align_streams(s["t_accel"], s["accel"] if accel is None else accel, s["t_gyro"] + gyro_late_s,
                         s["gyro"], rate_hz=100.0, meta={"source": "sim"})


@pytest.fixture(scope="module")
def box_streams():
    return [_streams(seed) for seed in (11, 12)]


@pytest.mark.parametrize("offset_ms", [-50, -30, -10, 0, 10, 20, 35, 50])
def test_offset_recovered_within_2ms(box_streams, offset_ms):
    for s in box_streams:
        est = estimate_time_offset(_recording(s, offset_ms * 1e-3))
        assert est.observable
        assert abs(est.offset_s - offset_ms * 1e-3) < 0.002
        assert 0.0 < est.sigma_s < 0.003


def test_accelerometer_low_pass_is_a_negative_offset(box_streams):
    """A 2nd-order 20 Hz Butterworth on the accelerometer only delays it by its group delay."""
    b, a = butter(2, 20.0 / 50.0)
    tau = float(group_delay((b, a), w=[1.0], fs=100.0)[1][0]) / 100.0  # s, at 1 Hz
    assert 0.009 < tau < 0.012
    for s in box_streams:
        f0 = s["accel"][0]
        filtered = lfilter(b, a, s["accel"] - f0, axis=0) + f0
        est = estimate_time_offset(_recording(s, accel=filtered))
        assert abs(est.offset_s + tau) < 0.002


def test_applied_offset_removes_itself(box_streams):
    s = box_streams[0]
    late = _recording(s, 0.03)
    fixed = apply_time_offset(late, 0.03)
    assert np.array_equal(fixed.t, late.t)  # same samples: rest indices stay valid
    assert abs(estimate_time_offset(fixed).offset_s) < 0.002
    ref = _recording(s)
    ref_w = np.column_stack([np.interp(fixed.t, ref.t, ref.gyro[:, k]) for k in range(3)])
    i = slice(10, len(fixed) - 10)
    # re-interpolating an interpolated 59 Hz stream: agrees with the unshifted one to its curvature
    assert np.max(np.abs(fixed.gyro[i] - ref_w[i])) < 0.02


def test_shift_from_raw_streams_is_exact():
    s = _streams(13)
    imu = _recording(s, 0.02)
    imu.meta["streams"] = dict(s, t_gyro=s["t_gyro"] + 0.02)
    fixed = apply_time_offset(imu, 0.02)
    assert np.array_equal(fixed.t, imu.t)
    true_w = np.column_stack([np.interp(fixed.t, s["t_gyro"], s["gyro"][:, k]) for k in range(3)])
    assert np.allclose(fixed.gyro[5:-5], true_w[5:-5], atol=1e-12)


def test_without_tilt_rotation_not_observable():
    """Moves with no wobble (only small heading turns about the vertical) carry (almost) no
    information: the sigma says so (far above the 5 ms of an observable offset), and the estimate
    stays within about 2 of its sigmas of the truth."""
    s = _streams(14, wobble_deg=(0.0, 0.0))
    est = estimate_time_offset(_recording(s, 0.02))
    assert not est.observable
    assert est.sigma_s > 0.02
    assert abs(est.offset_s - 0.02) < 2.5 * est.sigma_s


def test_offset_corner_jacobian_analytic():
    """A tilt rate ramping as alpha*tau about x under gravity: dp_y = -g alpha T^3 / 12 per unit offset."""
    from phonenav.corner_errors import offset_corner_jacobian

    fs, T, g, alpha = 1000.0, 2.0, 9.81, 0.3
    t = np.arange(0, 1.0 + T + 1.0, 1 / fs)
    tau = np.clip(t - 1.0, 0, None)
    moving = (t >= 1.0) & (t <= 1.0 + T)
    gyro = np.zeros((t.size, 3))
    gyro[moving, 0] = alpha * tau[moving]
    accel = np.tile([0.0, 0.0, g], (t.size, 1))
    R = np.tile(np.eye(3), (t.size, 1, 1))
    i1, i2 = int(round(1.0 * fs)), int(round((1.0 + T) * fs))
    J = offset_corner_jacobian(t, R, accel, gyro, np.array([[0, i1], [i2, t.size - 1]]))
    assert np.allclose(J[:3], 0.0)
    # w x f = (alpha tau, 0, 0) x (0, 0, g) = (0, -alpha tau g, 0); da = +alpha tau g on y
    assert J[4] == pytest.approx(-g * alpha * T**3 / 12.0, rel=2e-3)
    assert abs(J[3]) < 1e-12 and abs(J[5]) < 1e-12


@pytest.mark.parametrize("delay_s, lowpass_hz", [(0.02, 0.0), (-0.035, 0.0), (0.0, 20.0)])
def test_simulator_artefacts_recovered(delay_s, lowpass_hz):
    """The simulator's own gyro delay / accelerometer low-pass (accel 100 Hz, gyro 59 Hz): the
    estimate matches the truth's accel_gyro_offset within 2 ms."""
    from phonenav.imu.stream import StreamArtefacts

    rng = np.random.default_rng(21)
    mot = motion.realistic("box", rng=rng)
    art = StreamArtefacts(gyro_delay=delay_s, accel_rate_hz=100.0, gyro_rate_hz=59.0, accel_lowpass_hz=lowpass_hz)
    sim = imu_mod.simulate(mot, imu_mod.preset("smartphone"), rng, artefacts=art)
    est = estimate_time_offset(sim.imu)
    assert est.observable and abs(est.offset_s - sim.truth.accel_gyro_offset) < 0.002


def test_measure_reports_and_removes_the_offset():
    from phonenav.imu.stream import StreamArtefacts
    from phonenav.measure import MeasureConfig, measure

    rng = np.random.default_rng(22)
    mot = motion.realistic("box", rng=rng)
    art = StreamArtefacts(gyro_delay=0.02, accel_rate_hz=100.0, gyro_rate_hz=59.0)
    prof = imu_mod.preset("smartphone")
    sim = imu_mod.simulate(mot, prof, rng, artefacts=art)
    wide = dataclasses.replace(prof, accel_gyro_offset_sigma=0.03)  # the phone's offset is not known beforehand
    d = measure(sim.imu, "box", MeasureConfig(profile=wide)).to_dict()
    assert abs(d["accel_gyro_offset_s"] - 0.02) < 0.002 and 0 < d["accel_gyro_offset_sigma_s"] < 0.003
    assert "time-offset" in [w["code"] for w in d["warnings"]]
    true_sides = np.linalg.norm(np.diff(sim.truth.corners, axis=0), axis=1)
    err = np.abs(np.asarray(d["sides_m"]) - true_sides)
    assert np.all(err < 3 * np.asarray(d["sides_sigma_m"]) + 1e-4)
