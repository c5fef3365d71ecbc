"""CLI tests for ``phonenav characterize`` and ``phonenav calibrate`` through our own file format."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from phonenav.characterize import Calibration
from phonenav.cli.main import main
from phonenav.data import ImuData
from phonenav.io import read_profile, write_recording

FS = 100.0
G = 9.81
NA, NG = 1.5e-3, 1e-4
KEYS = [
    "duration_s", "rate_hz", "gyro_file", "gyro_kind", "accel_bias_mps2", "gyro_bias_radps", "accel_noise_density_mps2_rthz",
    "gyro_noise_density_radps_rthz", "accel_bias_instability_mps2", "gyro_bias_instability_radps",
    "accel_rate_random_walk_mps3_rthz", "gyro_rate_random_walk_radps2_rthz", "cleaning", "before_cleaning", "temperature",
    "warnings",
]


def _still(static_phone, seed, seconds, temperature=False, bias=(0.03, -0.02, 0.01)):
    n = int(seconds * FS)
    t = np.arange(n) / FS
    temp = 25 + 5 * np.sin(2 * np.pi * t / t[-1]) if temperature else None
    return static_phone(n, np.random.default_rng(seed), FS, NA * math.sqrt(FS), NG * math.sqrt(FS), bias, (1e-3,) * 3,
                        G, temp, 2e-3, "sim")


@pytest.fixture(scope="module")
def static_file(tmp_path_factory, static_phone):
    p = tmp_path_factory.mktemp("rec") / "still.csv"
    write_recording(str(p), _still(static_phone, 1, 600, temperature=True))
    return str(p)


def test_characterize_cli_writes_json_profile_and_figures(static_file, tmp_path, capsys):
    out = tmp_path / "c.json"
    rep = tmp_path / "report"
    rc = main(["characterize", static_file, "--g", str(G), "--json", str(out), "--report", str(rep)])
    assert rc == 0
    d = json.loads(out.read_text())
    assert list(d) == ["metadata"] + KEYS
    assert np.allclose(d["accel_noise_density_mps2_rthz"], NA, rtol=0.1)
    assert np.allclose(d["gyro_noise_density_radps_rthz"], NG, rtol=0.1)
    assert np.allclose(d["accel_bias_mps2"], [0.03, -0.02, 0.01], atol=5e-4)
    assert d["temperature"]["accel_significant"] == [True, False, False]
    assert abs(d["temperature"]["accel_coeff_mps2_per_k"][0] - 2e-3) < 3 * d["temperature"]["accel_coeff_sigma_mps2_per_k"][0]
    prof = read_profile(str(rep / "profile.json"))
    assert prof.sources["accel_noise_density"] == "measured"
    assert abs(prof.accel_noise_density / NA - 1) < 0.1
    for f in ("allan.png", "psd.png", "histograms.png", "integrated_spread.png", "temperature.png", "characterization.json"):
        assert (rep / f).stat().st_size > 1000, f
    # the metadata block holds the command line's option names (their units are in --help)
    _keys_carry_units({k: v for k, v in d.items() if k != "metadata"})
    _keys_carry_units({k: v for k, v in json.loads((rep / "characterization.json").read_text()).items() if k != "metadata"})
    text = capsys.readouterr().out
    assert "noise density (ug/sqrt(Hz))" in text and "temperature" in text
    assert "as recorded" not in text and "left out of the estimates" not in text  # a clean record: nothing left out


UNIT_SUFFIX = ("_s", "_hz", "_mps2", "_radps", "_rthz", "_per_k", "_c", "_mps", "_rad", "_mg", "_ug", "_dph", "_rth")
DIMENSIONLESS = {"n", "edf", "n_samples", "spike_samples", "n_windows"}


def _keys_carry_units(d, where=""):
    """Every key whose value holds numbers names its unit (or is a count)."""
    def numeric(v):
        if isinstance(v, bool) or v is None:
            return False
        if isinstance(v, (int, float)):
            return True
        return isinstance(v, list) and any(numeric(x) for x in v)

    if isinstance(d, list):
        for x in d:
            _keys_carry_units(x, where)
        return
    if not isinstance(d, dict):
        return
    for k, v in d.items():
        if numeric(v):
            assert k in DIMENSIONLESS or k.endswith(UNIT_SUFFIX), f"{where}{k}"
        _keys_carry_units(v, f"{where}{k}.")


def test_characterize_cli_moving_record_fails_cleanly(tmp_path, capsys, static_phone):
    imu = _still(static_phone, 2, 120)
    a = imu.accel.copy()
    a[6000:, :] = a[6000:, [0, 2, 1]]  # turned on its side half-way
    p = tmp_path / "moved.csv"
    write_recording(str(p), ImuData(imu.t, a, imu.gyro, None, {}))
    rc = main(["characterize", str(p)])
    err = capsys.readouterr().err
    assert rc == 2 and "moved" in err and "Traceback" not in err and err.count("\n") == 1


def test_characterize_cli_too_short(tmp_path, capsys, static_phone):
    p = tmp_path / "short.csv"
    write_recording(str(p), _still(static_phone, 3, 4))
    assert main(["characterize", str(p)]) == 2
    assert "too short" in capsys.readouterr().err


def test_characterize_cli_without_temperature_is_fine(tmp_path, capsys, static_phone):
    p = tmp_path / "notemp.csv"
    write_recording(str(p), _still(static_phone, 4, 120))
    out = tmp_path / "o.json"
    assert main(["characterize", str(p), "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["temperature"] is None and d["accel_rate_random_walk_mps3_rthz"] is None
    assert "short-record" in [w["code"] for w in d["warnings"]]
    assert capsys.readouterr().out.count("no temperature channel") == 1


def _poses(seed, Rs, s, b, bg):
    rng = np.random.default_rng(seed)
    A, W = [], []
    for R in Rs:
        f = R.T @ np.array([0, 0, G])
        A += [f * (1 + s) + b + NA * 10 * rng.standard_normal((400, 3)), f + 1.5 * rng.standard_normal((100, 3))]
        W += [bg + NG * 10 * rng.standard_normal((400, 3)), rng.standard_normal((100, 3))]
    a, w = np.vstack(A), np.vstack(W)
    return ImuData(np.arange(len(a)) / FS, a, w, None, {})


FACES = [Rotation.from_euler("x", a, degrees=True).as_matrix() for a in (0, 90, 180, 270)] + [
    Rotation.from_euler("y", a, degrees=True).as_matrix() for a in (90, -90)
]


def test_calibrate_cli(tmp_path, capsys):
    s, b, bg = np.array([0.01, -0.02, 0.005]), np.array([0.05, -0.03, 0.08]), np.array([0.002, 0.0, -0.001])
    rec = tmp_path / "six.csv"
    write_recording(str(rec), _poses(5, FACES, s, b, bg))
    cj, pj, cor = tmp_path / "cal.json", tmp_path / "prof.json", tmp_path / "fixed.csv"
    rc = main(["calibrate", str(rec), "--g", str(G), "--json", str(cj), "--profile-out", str(pj), "--corrected", str(cor)])
    assert rc == 0
    cal = Calibration.from_dict(json.loads(cj.read_text()))
    assert np.allclose(cal.accel_bias, b, atol=2e-3)
    assert np.allclose(np.diag(cal.accel_T), 1 / (1 + s), atol=3e-4)
    assert np.allclose(cal.gyro_bias, bg, atol=2e-4)
    assert read_profile(str(pj)).sources["accel_scale_sigma"].startswith("measured (calibration")
    from phonenav.io import read_recording

    fixed = read_recording(str(cor))
    assert abs(np.linalg.norm(fixed.accel[50:350].mean(axis=0)) - G) < 3e-3
    assert "misalignment not observable" in capsys.readouterr().out


def test_calibrate_cli_too_few_poses(tmp_path, capsys):
    rec = tmp_path / "four.csv"
    write_recording(str(rec), _poses(6, FACES[:4], np.zeros(3), np.zeros(3), np.zeros(3)))
    assert main(["calibrate", str(rec)]) == 2
    assert "found 4 orientations" in capsys.readouterr().err


def test_calibrate_one_orientation_says_so(tmp_path, capsys):
    rec = tmp_path / "flat.csv"
    write_recording(str(rec), _poses(7, FACES[:1] * 3, np.zeros(3), np.zeros(3), np.zeros(3)))
    assert main(["calibrate", str(rec), "--g", str(G)]) == 2
    err = capsys.readouterr().err.strip()
    assert "found 1 orientation (" in err and "need >= 6" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("opts, named", [
    (["--min-rest", "nan"], "--min-rest"), (["--min-rest", "0"], "--min-rest"), (["--min-rest", "-1"], "--min-rest"),
    (["--min-rest", "inf"], "--min-rest"), (["--g", "nan"], "--g"), (["--g", "98.1"], "--g"),
    (["--latitude", "91"], "--latitude"), (["--latitude", "nan"], "--latitude"),
    (["--latitude", "45", "--height", "1e9"], "--height"), (["--height", "100"], "--height"),
    (["--g", "9.81", "--latitude", "45"], "--latitude")])
def test_calibrate_bad_numbers_one_line_exit_2(tmp_path, capsys, opts, named):
    rec = tmp_path / "six.csv"
    write_recording(str(rec), _poses(8, FACES, np.zeros(3), np.zeros(3), np.zeros(3)))
    assert main(["calibrate", str(rec), *opts]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err and "Traceback" not in err


def test_calibrate_refuses_to_overwrite_the_recording(tmp_path, capsys):
    rec = tmp_path / "six.csv"
    write_recording(str(rec), _poses(9, FACES, np.zeros(3), np.zeros(3), np.zeros(3)))
    before = rec.read_bytes()
    assert main(["calibrate", str(rec), "--corrected", str(rec)]) == 2
    assert rec.read_bytes() == before
    assert "--corrected" in capsys.readouterr().err


def test_calibrate_latitude_sets_gravity(tmp_path, capsys):
    """The scale is fitted against WGS-84 normal gravity at the given latitude and height."""
    from phonenav.frames import local_gravity

    g = local_gravity(52.0, 300.0)
    rec = tmp_path / "six.csv"
    imu = _poses(10, FACES, np.zeros(3), np.zeros(3), np.zeros(3))
    imu.accel *= g / G
    write_recording(str(rec), imu)
    cj = tmp_path / "cal.json"
    assert main(["calibrate", str(rec), "--latitude", "52", "--height", "300", "--json", str(cj)]) == 0
    cal = Calibration.from_dict(json.loads(cj.read_text()))
    assert abs(cal.g - g) < 1e-9 and cal.g_sigma == 1e-3
    assert np.allclose(np.diag(cal.accel_T), 1.0, atol=3e-4)


def _research_logger(folder, n=200, raw=2e-3, cal=1e-3, calibrated_file=True):
    """A research logger's layout: accelerometer.txt, gyroscope.txt (7 columns: rate without drift
    compensation, then the drift estimate) and gyroscope-calibrated.txt (the compensated rate)."""
    t = np.arange(n) / FS
    np.savetxt(folder / "accelerometer.txt", np.column_stack([t, np.tile([0.0, 0.0, G], (n, 1))]), fmt="%.9g")
    np.savetxt(folder / "gyroscope.txt", np.column_stack([t, np.full((n, 3), raw), np.full((n, 3), raw - cal)]), fmt="%.9g")
    if calibrated_file:
        np.savetxt(folder / "gyroscope-calibrated.txt", np.column_stack([t, np.full((n, 3), cal)]), fmt="%.9g")


@pytest.mark.parametrize("choice, value, used", [(None, 1e-3, "gyroscope-calibrated.txt"), ("raw", 2e-3, "gyroscope.txt"),
                                                 ("calibrated", 1e-3, "gyroscope-calibrated.txt")])
def test_reader_takes_the_gyro_file_asked_for_and_says_which(tmp_path, choice, value, used):
    from phonenav.io import ReadOptions, read_recording

    _research_logger(tmp_path)
    d = read_recording(tmp_path, ReadOptions(gyro=choice))
    np.testing.assert_allclose(d.gyro, value)
    assert d.meta["gyro_file"] == used and d.meta["gyro_kind"] == ("raw" if value == 2e-3 else "calibrated")
    said = [n for n in d.notices if n.code == "gyro-file"]
    assert len(said) == 1 and said[0].message.startswith(f"gyro read from {used}") and said[0].severity == "info"


@pytest.mark.parametrize("choice, value", [(None, 1e-3), ("raw", 2e-3)])
def test_reader_tells_an_uncalibrated_gyro_file_by_its_name(tmp_path, choice, value):
    from phonenav.io import ReadOptions, read_recording

    t = np.arange(300) / FS
    for name, v in (("Accelerometer.csv", [0.0, 0.0, G]), ("Gyroscope.csv", [1e-3] * 3), ("GyroscopeUncalibrated.csv", [2e-3] * 3)):
        np.savetxt(tmp_path / name, np.column_stack([t, np.tile(v, (300, 1))]), fmt="%.8g", delimiter=",", header="t,x,y,z",
                   comments="")
    d = read_recording(tmp_path, ReadOptions(gyro=choice))
    np.testing.assert_allclose(d.gyro, value)
    assert d.meta["gyro_kind"] == ("raw" if choice else "calibrated")


def test_reader_says_when_the_wanted_gyro_file_is_not_there(tmp_path):
    from phonenav.io import ReadOptions, read_recording

    _research_logger(tmp_path, calibrated_file=False)
    d = read_recording(tmp_path, ReadOptions(gyro="calibrated"))
    np.testing.assert_allclose(d.gyro, 2e-3)
    assert [n.message for n in d.notices if n.code == "gyro-file"] == [
        "no calibrated gyro file; gyro read from gyroscope.txt (kind not told by its name)"]
    with pytest.raises(Exception, match="gyro must be 'raw' or 'calibrated'"):
        read_recording(tmp_path, ReadOptions(gyro="os"))


def test_characterize_cli_prefers_the_raw_gyro_and_says_so(tmp_path, capsys):
    rec = tmp_path / "rec"
    rec.mkdir()
    rng = np.random.default_rng(12)
    n = int(30 * FS)
    t = np.arange(n) / FS
    acc = np.array([0.0, 0.0, G]) + 2e-3 * rng.standard_normal((n, 3))
    raw = 2e-3 + 1e-4 * rng.standard_normal((n, 3))
    np.savetxt(rec / "accelerometer.txt", np.column_stack([t, acc]), fmt="%.9g")
    np.savetxt(rec / "gyroscope.txt", np.column_stack([t, raw, np.full((n, 3), 1e-3)]), fmt="%.9g")
    np.savetxt(rec / "gyroscope-calibrated.txt", np.column_stack([t, raw - 1e-3]), fmt="%.9g")
    for opt, used, bias in (([], "gyroscope.txt", 2e-3), (["--gyro", "calibrated"], "gyroscope-calibrated.txt", 1e-3)):
        out = tmp_path / f"c{len(opt)}.json"
        assert main(["characterize", str(rec), "--g", str(G), "--json", str(out), *opt]) == 0
        d = json.loads(out.read_text())
        assert d["gyro_file"] == used and np.allclose(d["gyro_bias_radps"], bias, atol=1e-4)
        text = capsys.readouterr().out
        assert f"gyro read from {used} (" in text.splitlines()[2]


def test_characterize_cli_shows_both_figures_where_cleaning_changed_them(tmp_path, capsys):
    from test_characterize import NG5, nexus_like

    imu, _ = nexus_like(0)
    p = tmp_path / "nexus.csv"
    write_recording(str(p), imu)
    out, prof = tmp_path / "n.json", tmp_path / "p.json"
    assert main(["characterize", str(p), "--g", str(G), "--json", str(out), "--profile-out", str(prof)]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.strip().startswith("noise density (deg/s/sqrt(Hz))"))
    assert lines[k + 1].strip().startswith("as recorded (deg/s/sqrt(Hz))")
    cleaned = [float(v) for v in lines[k].split(")")[-1].split()]
    recorded = [float(v) for v in lines[k + 1].split(")")[-1].split()]
    assert np.all(np.abs(np.array(cleaned) / np.degrees(NG5) - 1) < 0.1) and max(np.array(recorded) / cleaned) > 1.15
    assert "split at 1 bias step(s)" in text and text.count("      bias ") == 2  # the bias of each piece
    d = json.loads(out.read_text())
    assert d["before_cleaning"] is not None and d["cleaning"]["gyro"]["spike_samples"] == 6
    assert read_profile(str(prof)).sources["gyro_noise_density"].startswith("measured (after cleaning: 6 spike sample(s)")
