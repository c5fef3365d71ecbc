"""The measuring chain on recordings that do not match the sensor profile or the protocol exactly:
a jolt on a corner (a tap on the screen to start or stop the logger) splits a rest; a phone noisier
than its profile; a large accelerometer bias turning with the phone."""

import dataclasses

from types import SimpleNamespace

import numpy as np
import pytest

from phonenav.imu import preset, simulate_imu
from phonenav.motion import realistic
from phonenav.measure import MeasureConfig, measure
from phonenav.rests import RestConfig, group_jolts
from phonenav.shapes import ShapeError
from phonenav.data import ImuData

JOLT_MAX_S = RestConfig().jolt_max_s


def rest(a, b):
    return SimpleNamespace(t_start=a, t_end=b)


def test_group_jolts_merges_only_short_gaps():
    rests = [rest(0, 2), rest(2 + JOLT_MAX_S / 2, 3), rest(4.5, 6), rest(6 + 2 * JOLT_MAX_S, 8)]
    assert group_jolts(rests) == [[0, 1], [2], [3]]


def with_tap(imu: ImuData, t0: float, T: float = 0.08, h: float = 5e-4) -> ImuData:
    """Add a knock: the phone pressed down by ``h`` and back, ``z = -h sin^2(pi u)`` over ``T`` s,
    with a little roll rate; it ends where it started."""
    a, w = imu.accel.copy(), imu.gyro.copy()
    u = (imu.t - t0) / T
    on = (u >= 0) & (u <= 1)
    a[on, 2] -= h * 2 * np.pi**2 / T**2 * np.cos(2 * np.pi * u[on])
    w[on, 0] += 0.05 * np.sin(2 * np.pi * u[on])
    return ImuData(imu.t, a, w, None, dict(imu.meta))


@pytest.fixture(scope="module")
def run():
    rng = np.random.default_rng(5)
    motion = realistic("rectangle", (0.4, 0.3, 0.0), rng)
    prof = preset("smartphone")
    imu = simulate_imu(motion, prof, rng)
    return motion, prof, imu, measure(imu, "rectangle", MeasureConfig(profile=prof))


@pytest.mark.parametrize("where", ["start", "end"])
def test_tap_on_a_corner_is_one_corner(run, where):
    motion, prof, imu, clean = run
    t_tap = 0.9 if where == "start" else motion.rests[-1][1] - 1.2
    m = measure(with_tap(imu, t_tap), "rectangle", MeasureConfig(profile=prof))
    assert len(m.rests.rests) == 6  # the detector sees the split rest ...
    assert m.n_rests == 5  # ... the measurement uses five corners
    # the knock costs a little of the rest's information, far less than the reported uncertainty
    assert np.all(np.abs(np.array(m.sides) - clean.sides) < 0.3 * np.array(clean.sides_sigma))
    assert "jolt-on-corner" in m.codes
    assert "jolt-moved-phone" not in m.codes


def test_matching_profile_is_left_alone(run):
    _, prof, imu, clean = run
    assert "noise-above-profile" not in clean.codes
    assert clean.profile.accel_noise_density == prof.accel_noise_density


def test_noisier_phone_than_profile_is_measured_with_its_own_noise():
    """Accelerometer 2x and gyro 3x noisier than the smartphone profile says: without adapting,
    the full-rate detector finds no rest (only some, on the low-passed data: the box is refused);
    with it, every run measures, the adapted densities are the true ones within 15 %, and the
    sigmas stay honest (RMS of error/sigma over 8 boxes x 3 sides < 1.5)."""
    prof = preset("smartphone")
    sim = dataclasses.replace(prof, accel_noise_density=2 * prof.accel_noise_density,
                              gyro_noise_density=3 * prof.gyro_noise_density)
    z = []
    for s in range(8):
        rng = np.random.default_rng(300 + s)
        motion = realistic("box", (0.4, 0.3, 0.2), rng)
        imu = simulate_imu(motion, sim, rng)
        m = measure(imu, "box", MeasureConfig(profile=prof))
        used = m.profile
        assert used.accel_noise_density == pytest.approx(sim.accel_noise_density, rel=0.15)
        assert used.gyro_noise_density == pytest.approx(sim.gyro_noise_density, rel=0.15)
        assert m.codes.count("noise-above-profile") == 2
        z += [(m.length - 0.4) / m.length_sigma, (m.width - 0.3) / m.width_sigma, (m.height - 0.2) / m.height_sigma]
    assert np.sqrt(np.mean(np.square(z))) < 1.5
    with pytest.raises(ShapeError, match="never rests|the box needs 6"):
        measure(imu, "box", MeasureConfig(profile=prof, noise_from_data=False))


def test_large_accelerometer_bias_rest_kept_by_the_local_velocity_check():
    """A 66 mg accelerometer bias turning with the phone made the velocity check drop the rest
    at D (seeded case) when it compared each rest with the last accepted one; the local check
    keeps it (D agrees with its other neighbour), so nothing is dropped or retried."""
    prof = preset("smartphone")
    sim = dataclasses.replace(prof, accel_bias_sigma=6 * prof.accel_bias_sigma)
    rng = np.random.default_rng(202)
    motion = realistic("box", (0.4, 0.3, 0.2), rng)
    imu = simulate_imu(motion, sim, rng)
    m = measure(imu, "box", MeasureConfig(profile=prof))
    assert m.n_rests == 6
    found = m.rests
    assert found.velocity_check and not found.rejected
    np.testing.assert_allclose(m.rests_s, motion.rests, atol=0.15)
    assert abs(m.height - 0.2) < 4 * m.height_sigma


def test_lever_arm_puts_the_imu_off_the_contact_point():
    """Motion: at rest k the IMU is at ``w_k + R_nb,k r_b``; the contact points are the waypoints."""
    from phonenav.motion import rectangle

    r_b = np.array([0.03, -0.06, 0.01])
    m = rectangle(0.4, 0.3, heading_changes=np.radians([5, -8, 3, 4]), lever_arm=r_b)
    truth = m.sample(m.rests.mean(axis=1))
    contact = np.array(m.meta["contact_points"])
    np.testing.assert_allclose(truth.p, contact + truth.R @ r_b, atol=1e-12)
    np.testing.assert_allclose(contact[:4], [[0, 0, 0], [0.4, 0, 0], [0.4, 0.3, 0], [0, 0.3, 0]], atol=1e-12)


def test_contact_points_and_heading_spread_analytic():
    from phonenav.frames import rot_z
    from phonenav.measure import contact_points, heading_spread

    R = rot_z(np.radians([0.0, 10.0, -4.0]))
    r_b = np.array([0.05, 0.02, 0.0])
    p = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]]) + R @ r_b
    np.testing.assert_allclose(contact_points(p, R, r_b), [[0, 0, 0], [1, 0, 0], [1, 1, 0]], atol=1e-15)
    assert heading_spread(R) == pytest.approx(np.radians(10.0))


@pytest.mark.slow
@pytest.mark.statistical
def test_lever_arm_correction_restores_accuracy_and_honest_sigmas():
    """12 seeded boxes, headings changing by up to 10 deg a move, IMU 6.7 cm from the contact
    corner: told the lever arm, the errors are those of a centred IMU and error/sigma has RMS ~1;
    not told, the errors double and the output warns about it."""
    prof = preset("smartphone")
    r_b = np.array([0.03, -0.06, 0.0])
    e_with, e_without, z = [], [], []
    for s in range(12):
        rng = np.random.default_rng(400 + s)
        motion = realistic("box", (0.4, 0.3, 0.2), rng, heading_deg=10.0, lever_arm=r_b)
        imu = simulate_imu(motion, prof, rng)
        a = measure(imu, "box", MeasureConfig(profile=prof, lever_arm=r_b))
        b = measure(imu, "box", MeasureConfig(profile=prof))
        true = np.array([0.4, 0.3, 0.2])
        e_with.append(np.array([a.length, a.width, a.height]) - true)
        e_without.append(np.array([b.length, b.width, b.height]) - true)
        z.append(e_with[-1] / np.array([a.length_sigma, a.width_sigma, a.height_sigma]))
        assert "lever-arm-unknown" not in a.codes
        assert "lever-arm-unknown" in b.codes
    rms = lambda x: float(np.sqrt(np.mean(np.square(x))))  # noqa: E731
    assert rms(e_with) < 0.7 * rms(e_without)
    assert rms(z) < 1.4


def test_too_short_recording_says_so():
    t = np.arange(60) / 100.0
    imu = ImuData(t, np.tile([0.0, 0.0, 9.81], (60, 1)), np.zeros((60, 3)), None, {"source": "short.csv"})
    with pytest.raises(ShapeError, match=r"only 0.59 s long: the box needs 6 rests"):
        measure(imu, "box", MeasureConfig(profile=preset("smartphone")))


def test_placement_sigma_adds_to_each_side_exactly(run):
    """Independent placement error sigma_p per corner and axis adds 2 sigma_p^2 to the variance of
    every corner-to-corner distance (u' (s^2 I) u for each end)."""
    motion, prof, imu, _ = run
    sp = 0.002
    # without the nuisances' update from the fit (it reweighs with the placement), the corners stay put
    clean = measure(imu, "rectangle", MeasureConfig(profile=prof, time_align=False))
    m = measure(imu, "rectangle", MeasureConfig(profile=prof, placement_sigma=sp, time_align=False))
    np.testing.assert_allclose(m.sides, clean.sides, atol=1e-12)
    np.testing.assert_allclose(np.square(m.sides_sigma), np.square(clean.sides_sigma) + 2 * sp**2, rtol=1e-9)
    assert m.area_sigma > clean.area_sigma
