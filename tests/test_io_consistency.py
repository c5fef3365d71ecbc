"""Confident wrong answers the reader catches (phonenav.io.consistency): axes that contradict each
other, a gyro unit the rests contradict, a time column in another unit than its header says.

Recordings are simulated (seeded), written in the app layouts, then damaged as a user's file would
be: a header relabelled, a time column in ms. Without the damage the same recordings read clean,
and so do the fixtures and (when ../shared/data is there) the real walks.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest

from phonenav.data import RecordingError
from phonenav.imu import preset, simulate_imu
from phonenav.io import read_recording, write_recording
from phonenav.io.consistency import axis_fit, time_unit_factor
from phonenav.motion import DEV_STYLES, realistic
from phonenav.motion.calibration import poses
from phonenav.walk import simulate_walk

FIX = os.path.join(os.path.dirname(__file__), "fixtures")
DATA = next((d for d in (os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data"), "/work/shared/data")
             if os.path.isdir(d)), "")
CAUGHT = {"units-corrected"}


def _box(tmp_path, seed=1, style="turn", name="box"):
    imu = simulate_imu(realistic("box", rng=seed, style=style), preset("smartphone"), np.random.default_rng(seed))
    path = tmp_path / name
    write_recording(path, imu, "phyphox")
    return path, imu


def _edit(path, fn):
    text = open(path).read()
    with open(path, "w") as fh:
        fh.write(fn(text))


def _relabel(path, names):
    """The header of a CSV with its axis names replaced (``names``: old -> new), the data unchanged."""
    def fn(text):
        head, _, body = text.partition("\n")
        for k, old in enumerate(names):
            head = head.replace(old, f"\0{k}\0")
        for k, new in enumerate(names.values()):
            head = head.replace(f"\0{k}\0", new)
        return head + "\n" + body
    _edit(path, fn)


def test_phyphox_accelerometer_header_with_x_and_z_swapped_is_refused(tmp_path):
    path, _ = _box(tmp_path)
    _relabel(path / "Accelerometer.csv", {"Acceleration x": "Acceleration z", "Acceleration z": "Acceleration x"})
    with pytest.raises(RecordingError, match=r"accelerometer and the gyroscope disagree: .*gyro read as \(-z, -y, -x\)"):
        read_recording(path)


def test_the_same_recording_unswapped_reads_clean(tmp_path):
    path, imu = _box(tmp_path)
    d = read_recording(path)
    assert not {n.code for n in d.notices} & CAUGHT
    np.testing.assert_allclose(d.gyro[10], imu.gyro[10], atol=1e-6)


def test_sensor_logger_zyx_header_relabelled_xyz_is_refused(tmp_path):
    """Both files relabelled alike: the handedness flips (the gyro fits as (-x, -y, -z)); the turns
    between the 6 faces of a calibration recording show it."""
    imu = simulate_imu(poses(6), preset("smartphone"), np.random.default_rng(2))
    path = tmp_path / "sl"
    write_recording(path, imu, "sensorlogger")
    for f in ("TotalAcceleration.csv", "Gyroscope.csv"):
        _edit(path / f, lambda t: t.replace("time,seconds_elapsed,z,y,x", "time,seconds_elapsed,x,y,z", 1))
    with pytest.raises(RecordingError, match=r"disagree: .*\(-x, -y, -z\)"):
        read_recording(path)
    write_recording(tmp_path / "sl_clean", imu, "sensorlogger")
    assert not {n.code for n in read_recording(tmp_path / "sl_clean").notices} & CAUGHT  # untouched: clean


def test_accelerometer_time_in_ms_under_a_seconds_header_is_converted(tmp_path):
    path, _ = _box(tmp_path)
    clean = read_recording(path)

    def ms(text):
        head, _, body = text.partition("\n")
        rows = [r.split(",") for r in body.strip().split("\n")]
        return head + "\n" + "".join(",".join([repr(float(r[0]) * 1000.0)] + r[1:]) + "\n" for r in rows)

    _edit(path / "Accelerometer.csv", ms)
    d = read_recording(path)
    note = [n for n in d.notices if n.code == "units-corrected"]
    assert len(note) == 1 and "its time is in ms, not s" in note[0].message and "1000 times as long" in note[0].message
    assert len(d) == len(clean)
    np.testing.assert_allclose(d.t, clean.t, atol=1e-6)
    np.testing.assert_allclose(d.accel, clean.accel, atol=1e-6)


def test_gyro_in_deg_per_s_under_a_rad_per_s_header_is_converted(tmp_path):
    path, imu = _box(tmp_path, seed=2, style="cycles")

    def deg(text):
        head, _, body = text.partition("\n")
        rows = [r.split(",") for r in body.strip().split("\n")]
        return head + "\n" + "".join(",".join([r[0]] + [repr(float(np.degrees(float(v)))) for v in r[1:]]) + "\n"
                                     for r in rows)

    _edit(path / "Gyroscope.csv", deg)
    d = read_recording(path)
    note = [n for n in d.notices if n.code == "units-corrected"]
    assert len(note) == 1 and "deg/s read as rad/s" in note[0].message and d.meta["units"]["gyro"] == "deg/s"
    np.testing.assert_allclose(d.gyro, read_recording(_box(tmp_path, 2, "cycles", "clean")[0]).gyro, atol=1e-9)


@pytest.mark.parametrize("style", DEV_STYLES)
def test_no_false_alarm_on_simulated_boxes_and_a_walk(tmp_path, style):
    for seed in range(3):
        path, _ = _box(tmp_path, seed=seed, style=style, name=f"{style}{seed}")
        assert not {n.code for n in read_recording(path).notices} & CAUGHT
    _, walk = simulate_walk(3, n_strides=6, rate_hz=100.0)
    fit = axis_fit(walk.t, walk.accel, walk.t, walk.gyro)
    assert fit is None or not fit.inconsistent


def test_no_false_alarm_on_the_fixtures():
    for name in ("phyphox_ios", "phyphox_android_tabcomma", "sensorlogger_android", "sensorlogger_ios",
                 "sensorlogger.json", "generic_units.csv", "matlab", "msepoch", "androsensor.csv",
                 "physicstoolbox.csv", "xsens_ipol.txt", "xsens_mtmanager.txt", "ximu"):
        assert not {n.code for n in read_recording(os.path.join(FIX, name)).notices} & CAUGHT, name


@pytest.mark.slow
@pytest.mark.skipif(not DATA, reason="the real walks are not here")
def test_no_false_alarm_on_the_real_walks_and_a_swap_is_caught_on_most():
    files = sorted(glob.glob(os.path.join(DATA, "ipol-gait-s1-3", "*_?f.txt"))) + [
        os.path.join(DATA, "xio-long-walk", "long_walk.csv")]
    caught = deg_caught = 0
    for f in files:
        d = read_recording(f)
        assert not {n.code for n in d.notices} & CAUGHT, f
        fit = axis_fit(d.t, d.accel[:, [2, 1, 0]], d.t, d.gyro)
        caught += bool(fit is not None and fit.inconsistent)
        deg = axis_fit(d.t, d.accel, d.t, np.degrees(d.gyro))  # deg/s values under a rad/s label
        deg_caught += bool(deg.unit_inconsistent and deg.unit == "deg/s read as rad/s")
        assert not (deg.unit_inconsistent and deg.unit != "deg/s read as rad/s"), f
    assert caught >= 0.6 * len(files)  # 23 of 33 when measured: the U-turn shows the swap, unless it falls between far rests
    assert deg_caught >= 0.7 * len(files)  # 26 of the 33 walks when measured


def test_time_unit_factor_names_the_stream_and_the_factor():
    assert time_unit_factor(30000.0, 0.1, 30.0, 100.0) == ("accelerometer", 1e-3)
    assert time_unit_factor(30.0, 100.0, 0.03, 1e5) == ("gyroscope", 1e3)
    assert time_unit_factor(30.0, 100.0, 3.0e10, 1e-7) == ("gyroscope", 1e-9)
    assert time_unit_factor(30.0, 100.0, 29.5, 100.0) is None  # same unit
    assert time_unit_factor(30.0, 100.0, 0.03, 100.0) is None  # both rates plausible: ambiguous
