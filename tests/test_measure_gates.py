"""Plausibility gates of a hand-held measurement (issue 11), each on simulated data: refused with
exit code 3, or kept with ``"reliable": false`` and the notice codes; numeric options refused."""

import dataclasses
import json

import numpy as np
import pytest

from phonenav.cli.main import main
from phonenav.imu import preset, simulate_imu
from phonenav.io import write_recording
from phonenav.measure import MeasureConfig, NotAMeasurement, measure
from phonenav.motion import box, realistic, scenario

PROF = preset("smartphone")


def _write(tmp_path, motion, seed, name="rec.csv"):
    imu = simulate_imu(motion, PROF, np.random.default_rng(seed))
    path = str(tmp_path / name)
    write_recording(path, imu, "phonenav")
    return path, imu


def test_a_phone_in_a_car_is_refused_with_exit_3(tmp_path, capsys):
    """Two stops 70 s and 3 km apart (peak 80 m/s; cruising looks like a rest to an IMU, so the
    speed gate is what refuses it): no hand moves a phone so, exit 3, one line."""
    motion = scenario([[0, 0, 0], [3000.0, 0, 0], [3000.0, 10.0, 0]], [70.0, 5.0], 2.0)
    path, imu = _write(tmp_path, motion, 1)
    with pytest.raises(NotAMeasurement) as exc:
        measure(imu, "path")
    assert "too-fast" in exc.value.codes
    assert main(["measure", path, "--shape", "path"]) == 3
    err = capsys.readouterr().err
    assert err.startswith("phonenav: refused: ") and err.count("\n") == 1 and "m/s" in err


def test_motion_after_the_last_rest_makes_a_path_unreliable(tmp_path, capsys):
    """Three rests, then 24 s of walking about without a stop (a foot walk measured as a path):
    the number is kept but JSON says reliable false, and the summary says so first."""
    rng = np.random.default_rng(3)
    walk = np.cumsum(rng.uniform(-0.3, 0.3, (24, 3)) * [1, 1, 0.1], axis=0) + [1.0, 0, 0]
    W = np.vstack([[[0, 0, 0], [0.5, 0, 0], [1.0, 0, 0]], walk])
    motion = scenario(W, 1.0, [2.0, 2.0, 2.0] + [0.0] * len(walk))
    path, _ = _write(tmp_path, motion, 4)
    out = tmp_path / "m.json"
    assert main(["measure", path, "--shape", "path", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    d = json.load(open(out))
    codes = [w["code"] for w in d["warnings"]]
    assert "motion-after-last-rest" in codes and d["reliable"] is False and d["reasons"]
    assert text.startswith("NOT A RELIABLE MEASUREMENT: ") and "after the last rest" in text.splitlines()[0]
    assert d["n_rests"] == 3 and len(d["rests_s"]) == 3


def test_an_open_path_measured_as_a_polygon_is_unreliable():
    """The fifth rest 250 mm from A: an area is printed, but not as a measurement."""
    motion = realistic("path", rng=np.random.default_rng(5),
                       points=[[0, 0], [0.5, 0], [0.5, 0.4], [0, 0.4], [0.25, 0.0]])
    m = measure(simulate_imu(motion, PROF, np.random.default_rng(6)), "polygon")
    assert "polygon-not-closed" in m.codes and not m.reliable
    closed = realistic("polygon", rng=np.random.default_rng(5), points=[[0, 0], [0.5, 0], [0.5, 0.4], [0, 0.4]])
    m = measure(simulate_imu(closed, PROF, np.random.default_rng(6)), "polygon")
    assert "polygon-not-closed" not in m.codes and m.reliable


def test_a_path_that_bends_says_so_and_prints_every_rest():
    """An L-shaped slide (20 cm bulge) with no rest at the bend: the straight distance is given
    with a path-bends notice; each rest's position is printed (x = phone's right, z up)."""
    motion = scenario([[0, 0, 0], [0.6, 0, 0]], 2.5, 2.0, bulge=[0.0, 0.2, 0.0])
    m = measure(simulate_imu(motion, PROF, np.random.default_rng(7)), "path")
    assert "path-bends" in m.codes and m.reliable
    text = m.summary()
    assert "positions (x = the phone's right at the first rest, z up)" in text
    assert m.sides[0] == pytest.approx(0.6, abs=0.01)
    straight = measure(simulate_imu(scenario([[0, 0, 0], [0.6, 0, 0]], 2.5, 2.0), PROF,
                                    np.random.default_rng(7)), "path")
    assert "path-bends" not in straight.codes


@pytest.mark.parametrize("first,last", [(60.0, 2.0), (2.0, 600.0)])
def test_a_forgotten_stop_on_the_first_or_last_corner(first, last):
    """60 s on A (A->B was 305 +- 61 mm for 400) or 600 s on the floor corner (height 12.8 m):
    the sides come out right within 4 sigma and 3 mm, and the long rest is not called motion."""
    rng = np.random.default_rng(11)
    rd = rng.uniform(1.6, 3.0, 6)
    rd[0], rd[-1] = first, last
    motion = box(0.4, 0.3, 0.2, move_durations=rng.uniform(1.2, 2.8, 5), rest_durations=rd,
                 wobble=np.radians([2.0, 2.0, 2.0]), wobble_cycles=1.0)
    m = measure(simulate_imu(motion, PROF, rng), "box")
    for q, v in (("length", 0.4), ("width", 0.3), ("height", 0.2)):
        e = getattr(m, q) - v
        assert abs(e) < 4 * getattr(m, q + "_sigma") and abs(e) < 3e-3, (q, e)
    assert m.reliable and not {"motion-after-last-rest", "motion-before-first-rest"} & set(m.codes)


@pytest.mark.parametrize("args,needle", [
    (["--lever-arm", "nan", "nan", "nan"], "3 finite numbers"),
    (["--lever-arm", "1e6", "0", "0"], "within 0.5 m"),
    (["--placement-sigma", "-0.001"], "placement sigma"),
    (["--placement-sigma", "nan"], "placement sigma"),
    (["--rate", "nan"], "--rate"),
    (["--rate", "1e9"], "--rate"),
    (["--rate", "0"], "--rate"),
])
def test_numeric_options_are_checked(tmp_path, capsys, args, needle):
    motion = scenario([[0, 0, 0], [0.3, 0, 0]], 1.5, 2.0)
    path, _ = _write(tmp_path, motion, 2)
    assert main(["measure", path, "--shape", "path", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("phonenav: error: ") and err.count("\n") == 1 and needle in err


def test_a_big_heading_turn_between_corners_is_unreliable():
    """The phone turned 120 deg on the way from B to C: the lever arm and gyro scale errors are no
    longer small, so the rectangle is kept but marked unreliable (heading-turn)."""
    from phonenav.motion import rectangle

    turned = rectangle(0.4, 0.3, heading_changes=np.radians([0.0, 120.0, 0.0, 0.0]))
    m = measure(simulate_imu(turned, PROF, np.random.default_rng(9)), "rectangle")
    assert "heading-turn" in m.codes and not m.reliable
    calm = rectangle(0.4, 0.3, heading_changes=np.radians([0.0, 10.0, 0.0, 0.0]))
    assert "heading-turn" not in measure(simulate_imu(calm, PROF, np.random.default_rng(9)), "rectangle").codes


def test_noise_far_above_the_profile_is_unreliable():
    """An accelerometer 8 times noisier than the profile (limit 5): measured with the adapted noise,
    but marked unreliable; 2 times noisier is only adapted (noise-above-profile)."""
    import dataclasses

    motion = realistic("rectangle", (0.4, 0.3), np.random.default_rng(12))
    codes = {}
    for k in (2.0, 8.0):
        sim = dataclasses.replace(PROF, accel_noise_density=k * PROF.accel_noise_density)
        m = measure(simulate_imu(motion, sim, np.random.default_rng(13)), "rectangle", MeasureConfig(profile=PROF))
        codes[k] = set(m.codes)
    assert "noise-above-profile" in codes[2.0] and "noise-far-above-profile" not in codes[2.0]
    assert "noise-far-above-profile" in codes[8.0]


def test_local_gravity_from_the_rests_or_given():
    from phonenav.frames import local_gravity
    from phonenav.imu import preset, simulate_imu
    from phonenav.measure import MeasureConfig, measure, rests_gravity
    from phonenav.motion import realistic

    rng = np.random.default_rng(5)
    mot = realistic("box", (0.4, 0.3, 0.2), rng)
    imu = simulate_imu(mot, preset("smartphone"), rng)
    res = measure(imu, "box", MeasureConfig(profile="smartphone"))
    g = rests_gravity(res.recording, res.rests.zupt_rests)
    assert g == pytest.approx(9.81, abs=0.1)  # the simulated 9.81 plus the vertical bias (a few mg)
    default = measure(imu, "box", MeasureConfig(profile="smartphone", gravity=9.81))
    assert default.height == res.height  # an uncalibrated profile: the default g, not |f| (it holds the bias)
    identity = {"accel_bias": [0.0] * 3, "accel_matrix": np.eye(3).tolist(), "gyro_bias": [0.0] * 3,
                "accel_bias_sigma": [1e-3] * 3, "accel_matrix_sigma": np.full((3, 3), 1e-4).tolist(),
                "gyro_bias_sigma": [1e-4] * 3, "g": 9.81}
    calibrated = dataclasses.replace(preset("smartphone"), calibration=identity)
    own = measure(imu, "box", MeasureConfig(profile=calibrated))
    g_own = rests_gravity(own.recording, own.rests.zupt_rests)
    same = measure(imu, "box", MeasureConfig(profile=calibrated, gravity=g_own))
    assert same.height == own.height  # a calibrated profile: the rests' own g
    other = measure(imu, "box", MeasureConfig(profile=calibrated, gravity=9.81))
    assert other.height != own.height
    given = measure(imu, "box", MeasureConfig(profile="smartphone", gravity=local_gravity(60.0, 100.0)))
    # a 0.1 % different g is taken up by the vertical accelerometer bias: the box barely moves
    assert abs(given.height - res.height) < 0.5 * res.height_sigma
    with pytest.raises(ValueError, match="9.7-9.9"):
        MeasureConfig(gravity=98.1)
