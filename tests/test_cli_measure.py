"""``phonenav measure / simulate / demo`` through ``phonenav.cli.main.main``: results against the
simulated truth, the JSON contract, one-line errors (exit 2, file and problem named, no traceback)
for every kind of bad input, and a small seeded Monte Carlo of the whole chain."""

import json
import os
import zipfile

import numpy as np
import pytest

from phonenav.cli.main import main
from phonenav.imu import preset, simulate, simulate_imu
from phonenav.measure import MeasureConfig, measure
from phonenav.motion import realistic
from phonenav.rests import trim_rests
from phonenav.shapes import ShapeError
from phonenav.data import ImuData
from phonenav.io import write_recording

JSON_KEYS = {"shape", "n_rests", "corners_m", "sides_m", "sides_sigma_m", "length_m", "length_sigma_m",
             "width_m", "width_sigma_m", "height_m", "height_sigma_m", "area_m2", "area_sigma_m2",
             "volume_m3", "volume_sigma_m3", "warnings", "rests_s", "frame", "reliable", "reasons",
             "accel_gyro_offset_s", "accel_gyro_offset_sigma_s", "accel_gyro_offset_moves", "time_offset",
             "sigma_budget", "if_calibrated", "metadata", "corner_cov_m2", "corner_labels"}


@pytest.fixture(scope="module")
def box_run(tmp_path_factory):
    """One simulated box (phyphox zip) written by ``phonenav simulate``, with its truth."""
    d = tmp_path_factory.mktemp("box")
    rec = str(d / "box.zip")
    assert main(["simulate", "--shape", "box", "--size", "0.35", "0.25", "0.15", "--seed", "4", rec]) == 0
    truth = json.load(open(d / "box.truth.json"))
    return rec, truth


def expect_fail(capsys, argv, *needles):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    assert err.startswith("phonenav: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err + out
    for n in needles:
        assert n.lower() in err.lower(), (n, err)
    return err


# ---------------------------------------------------------------------------------------------

def test_simulate_writes_recording_and_truth(box_run):
    rec, truth = box_run
    assert zipfile.is_zipfile(rec)
    names = zipfile.ZipFile(rec).namelist()
    assert "Accelerometer.csv" in names and "Gyroscope.csv" in names
    assert truth["length_m"] == pytest.approx(0.35) and truth["height_m"] == pytest.approx(0.15)
    assert truth["volume_m3"] == pytest.approx(0.35 * 0.25 * 0.15)
    assert len(truth["rests_s"]) == 6 and truth["seed"] == 4 and truth["profile"] == "smartphone"
    np.testing.assert_allclose(truth["sides_m"], [0.35, 0.25, 0.35, 0.25, 0.15], atol=1e-12)


def test_measure_box_json_and_summary(box_run, tmp_path, capsys):
    rec, truth = box_run
    out = tmp_path / "m.json"
    assert main(["measure", rec, "--shape", "box", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    for word in ("length", "width", "height", "area", "volume", "+-", "mm", "cm^2", " L ", "rests:"):
        assert word in text, word
    d = json.load(open(out))
    assert set(d) == JSON_KEYS
    assert d["shape"] == "box" and d["n_rests"] == 6 and len(d["corners_m"]) == 6
    for k in ("length_m", "width_m", "height_m"):
        err = d[k] - truth[k]
        assert abs(err) < 4 * d[k.replace("_m", "_sigma_m")] and abs(err) < 0.006, (k, err)
        assert 0.2e-3 < d[k.replace("_m", "_sigma_m")] < 5e-3
    assert abs(d["volume_m3"] / truth["volume_m3"] - 1) < 0.03
    assert abs(d["volume_m3"] - truth["volume_m3"]) < 4 * d["volume_sigma_m3"]
    np.testing.assert_allclose(d["corners_m"][0], 0.0, atol=1e-3)  # n frame starts at corner A


def test_measure_rectangle_from_sensorlogger(tmp_path, capsys):
    rec = str(tmp_path / "rect.zip")
    assert main(["simulate", "--shape", "rectangle", "--size", "0.3", "0.2", "--seed", "2",
                 "--format", "sensorlogger", rec]) == 0
    capsys.readouterr()
    out = tmp_path / "r.json"
    assert main(["measure", rec, "--json", str(out)]) == 0
    d = json.load(open(out))
    assert d["shape"] == "rectangle" and d["n_rests"] == 5
    assert d["height_m"] is None and d["volume_m3"] is None
    assert abs(d["area_m2"] - 0.06) < 4 * d["area_sigma_m2"]


# ---------------------------------------------------------------------------- bad input

def test_empty_file(tmp_path, capsys):
    p = tmp_path / "empty.csv"
    p.write_text("")
    expect_fail(capsys, ["measure", str(p)], str(p), "empty")


def test_truncated_zip(box_run, tmp_path, capsys):
    rec, _ = box_run
    p = tmp_path / "cut.zip"
    p.write_bytes(open(rec, "rb").read()[: os.path.getsize(rec) // 2])
    expect_fail(capsys, ["measure", str(p), "--shape", "box"], str(p))


def test_missing_gyro(box_run, tmp_path, capsys):
    rec, _ = box_run
    d = tmp_path / "acc_only"
    zipfile.ZipFile(rec).extractall(d)
    os.remove(d / "Gyroscope.csv")
    expect_fail(capsys, ["measure", str(d), "--shape", "box"], "Accelerometer.csv", "missing gyroscope")


def test_linear_acceleration_only(tmp_path, capsys):
    fx = os.path.join(os.path.dirname(__file__), "fixtures", "phyphox_linear")
    expect_fail(capsys, ["measure", fx], "phyphox_linear", "linear acceleration")


def _csv(path, t, a, w):
    np.savetxt(path, np.column_stack([t, a, w]), fmt="%.9g", delimiter=",",
               header="time (s),ax (m/s^2),ay (m/s^2),az (m/s^2),gx (rad/s),gy (rad/s),gz (rad/s)", comments="")


def test_magnetometer_as_accelerometer(tmp_path, capsys):
    rng = np.random.default_rng(0)
    t = np.arange(300) / 100
    p = tmp_path / "mag.csv"
    _csv(p, t, [21.5, -4.2, -40.1] + 0.3 * rng.standard_normal((300, 3)), 0.001 * rng.standard_normal((300, 3)))
    expect_fail(capsys, ["measure", str(p)], str(p), "magnetometer")


def test_nans(tmp_path, capsys):
    rng = np.random.default_rng(1)
    t = np.arange(300) / 100
    a = [0, 0, 9.81] + 0.01 * rng.standard_normal((300, 3))
    a[120, 1] = np.nan
    p = tmp_path / "nan.csv"
    _csv(p, t, a, 0.001 * rng.standard_normal((300, 3)))
    expect_fail(capsys, ["measure", str(p)], str(p), "nan")


def test_time_going_backwards(tmp_path, capsys):
    rng = np.random.default_rng(2)
    t = np.arange(300) / 100
    t[[100, 101]] = t[[101, 100]]
    p = tmp_path / "back.csv"
    _csv(p, t, [0, 0, 9.81] + 0.01 * rng.standard_normal((300, 3)), 0.001 * rng.standard_normal((300, 3)))
    expect_fail(capsys, ["measure", str(p)], str(p), "backwards")


def _phonenav_csv(path, imu, i1=None):
    meta = {k: v for k, v in imu.meta.items() if k not in ("streams", "true_errors")}
    sl = slice(0, i1)
    write_recording(str(path), ImuData(imu.t[sl], imu.accel[sl], imu.gyro[sl], None, meta), "phonenav")


@pytest.fixture(scope="module")
def box_imu():
    rng = np.random.default_rng(11)
    motion = realistic("box", (0.3, 0.2, 0.1), rng)
    return motion, simulate_imu(motion, preset("smartphone"), rng)


def test_too_few_rests(box_imu, tmp_path, capsys):
    motion, imu = box_imu
    cut = int(np.searchsorted(imu.t, motion.rests[3, 0] - 0.3))  # stops in the move to corner D
    p = tmp_path / "short.csv"
    _phonenav_csv(p, imu, cut)
    expect_fail(capsys, ["measure", str(p), "--shape", "box"], str(p), "found 3 rest(s)", "needs 6")


def test_too_many_rests_for_rectangle(box_imu, tmp_path, capsys):
    _, imu = box_imu
    p = tmp_path / "box.csv"
    _phonenav_csv(p, imu)
    expect_fail(capsys, ["measure", str(p), "--shape", "rectangle"], str(p), "found 6 rests", "exactly 5")


def test_phone_never_rests(tmp_path, capsys):
    rng = np.random.default_rng(3)
    t = np.arange(1500) / 100
    a = np.column_stack([np.sin(3 * t), np.cos(2.3 * t), 9.81 + 0.5 * np.sin(5 * t)]) + 0.05 * rng.standard_normal((1500, 3))
    w = np.column_stack([0.4 * np.sin(1.7 * t), 0.3 * np.cos(2.1 * t), 0.5 * np.sin(0.9 * t)])
    p = tmp_path / "shaky.csv"
    _csv(p, t, a, w)
    expect_fail(capsys, ["measure", str(p), "--shape", "box"], str(p), "never rests")


def test_unknown_profile_and_missing_file(box_run, tmp_path, capsys):
    rec, _ = box_run
    expect_fail(capsys, ["measure", rec, "--profile", "nosuchphone"], "nosuchphone", "preset")
    expect_fail(capsys, ["measure", str(tmp_path / "nothere.zip")], "nothere.zip")


# ---------------------------------------------------------------------------- report, demo

def test_report_written(box_run, tmp_path, capsys):
    rec, _ = box_run
    rep = tmp_path / "rep"
    assert main(["measure", rec, "--shape", "box", "--report", str(rep)]) == 0
    html = (rep / "index.html").read_text()
    imgs = [s.split('"')[0] for s in html.split('<img src="')[1:]]
    assert {"path.png", "velocity.png", "raw.png", "biases.png", "zupt.png"} <= set(imgs)
    for name in imgs:
        assert (rep / name).stat().st_size > 5000
        assert not os.path.isabs(name)
    assert "± " in html and "volume" in html


def test_demo(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--seed", "3"]) == 0
    text = capsys.readouterr().out
    assert "true" in text and "error" in text and "%" in text
    assert (out / "report" / "index.html").exists() and (out / "truth.json").exists()
    d = json.load(open(out / "measurement.json"))
    t = json.load(open(out / "truth.json"))
    assert abs(d["volume_m3"] / t["volume_m3"] - 1) < 0.03


# ---------------------------------------------------------------------------- the chain

def test_trim_rests_keeps_ends_and_core():
    from phonenav.rests import Rest

    t = np.arange(1000) / 100.0
    rests = [Rest(0.0, 1.99, 0, 200, 1.0), Rest(3.0, 4.99, 300, 500, 1.0), Rest(6.0, 6.19, 600, 620, 1.0)]
    out = trim_rests(rests, t, 0.1)
    assert (out[0].i_start, out[0].i_end) == (0, 190)  # recording start untouched
    assert (out[1].i_start, out[1].i_end) == (310, 490)
    assert out[2].i_start == 605 and out[2].i_end == 620  # short rest keeps its middle; end untouched


@pytest.mark.slow
@pytest.mark.statistical
def test_pipeline_seeded_monte_carlo():
    """30 seeded realistic boxes (0.1-0.6 m, smartphone preset, rests detected): every rest found,
    all 150 normalised errors |z| < 4, and 85-99.5 % of them within 2 sigma (honest sigmas give
    ~95 %; binomial sd ~2 %). The >= 100-run table is benchmarks/bench_accuracy.py."""
    prof = preset("smartphone")
    z = []
    for seed in range(30):
        size = np.random.default_rng([seed, 99]).uniform(0.1, 0.6, 3)
        rng = np.random.default_rng(100 + seed)
        motion = realistic("box", size, rng)
        m = measure(simulate_imu(motion, prof, rng), "box", MeasureConfig(profile=prof))
        mids = np.array([(r.t_start + r.t_end) / 2 for r in m.rests.rests])
        assert np.all((mids > motion.rests[:, 0]) & (mids < motion.rests[:, 1]))
        L, W, H = size
        for q, v in (("length", L), ("width", W), ("height", H), ("area", L * W), ("volume", L * W * H)):
            z.append((getattr(m, q) - v) / getattr(m, q + "_sigma"))
    z = np.array(z)
    assert np.all(np.abs(z) < 4), z
    assert 0.85 <= np.mean(np.abs(z) <= 2) <= 0.995, z


def test_pipeline_shape_errors_before_filtering(box_imu):
    _, imu = box_imu
    with pytest.raises(ShapeError, match="found 6 rests, the rectangle needs exactly 5"):
        measure(imu, "rectangle", MeasureConfig(profile=preset("smartphone")))
    with pytest.raises(ShapeError, match="unknown shape"):
        measure(imu, "sphere", MeasureConfig(profile=preset("smartphone")))


def test_polygon_and_path_through_cli(tmp_path, capsys):
    rec = str(tmp_path / "poly.zip")
    assert main(["simulate", "--shape", "polygon", "--points", "0,0;0.5,0;0.6,0.4;0.1,0.35", "--seed", "5", rec]) == 0
    out = tmp_path / "p.json"
    assert main(["measure", rec, "--shape", "polygon", "--json", str(out)]) == 0
    d, t = json.load(open(out)), json.load(open(tmp_path / "poly.truth.json"))
    assert d["n_rests"] == 5 and d["length_m"] is None
    assert t["area_m2"] == pytest.approx(0.185, abs=1e-12)  # shoelace of the four points
    assert abs(d["area_m2"] - t["area_m2"]) < 4 * d["area_sigma_m2"]
    rec = str(tmp_path / "path.csv")
    assert main(["simulate", "--shape", "path", "--points", "0,0;0.5,0;0.5,0.3,0.1", "--seed", "5",
                 "--format", "phonenav", rec]) == 0
    assert main(["measure", rec, "--shape", "path", "--json", str(out)]) == 0
    d, t = json.load(open(out)), json.load(open(tmp_path / "path.truth.json"))
    assert d["area_m2"] is None and len(d["sides_m"]) == 2
    assert abs(d["length_m"] - t["length_m"]) < 4 * d["length_sigma_m"]
    assert main(["simulate", "--shape", "polygon", rec]) == 2  # needs --points
    assert "--points" in capsys.readouterr().err


def test_progress_bar_goes_to_stderr(box_run, capsys):
    from phonenav.cli.measure import measure_file

    rec, _ = box_run
    m = measure_file(rec, "box", preset("smartphone"), progress=True)
    err = capsys.readouterr().err
    assert m.n_rests == 6 and "%|" in err


def test_rests_running_into_moves_are_refined():
    """Rests that a detector let run 150 ms into the slow ends of the moves (there the phone still
    moves ~0.5-2 mm) are cut back to the still core: the chain stays unbiased and honest
    (without :func:`refine_rests` this shrinks every side by ~8 sigma)."""
    from phonenav.rests import refine_rests
    from phonenav.rests import Rest

    prof = preset("smartphone")
    z, edge = [], []
    for seed in range(8):
        size = np.random.default_rng([seed, 5]).uniform(0.1, 0.6, 3)
        rng = np.random.default_rng(300 + seed)
        motion = realistic("box", size, rng)
        imu = simulate_imu(motion, prof, rng)
        t = imu.t
        rs = []
        for k, (a, b) in enumerate(motion.rests):
            i0 = int(np.searchsorted(t, a - (0.15 if k > 0 else 0)))
            i1 = int(np.searchsorted(t, b + (0.15 if k < len(motion.rests) - 1 else 0)))
            rs.append(Rest(float(t[i0]), float(t[i1 - 1]), i0, i1, 1.0))
        ref = refine_rests(imu, rs)
        edge += [r.t_start - a for r, (a, _) in zip(ref[1:], motion.rests[1:])]
        edge += [b - r.t_end for r, (_, b) in zip(ref[:-1], motion.rests[:-1])]
        m = measure(imu, "box", MeasureConfig(profile=prof), rests=rs)
        L, W, H = size
        for q, v in (("length", L), ("width", W), ("height", H), ("area", L * W), ("volume", L * W * H)):
            z.append((getattr(m, q) - v) / getattr(m, q + "_sigma"))
    z = np.array(z)
    assert np.min(edge) > -0.1  # refined edges at most 100 ms into a move (then trimmed 100 ms more)
    assert np.all(np.abs(z) < 3.5) and abs(z.mean()) < 0.6, z


def test_sensor_error_jacobian_matches_the_filtered_effect():
    """The same run simulated with and without scale/misalignment errors (same noise draw), both
    filtered with the same rests: the corner shifts agree with ``B vec(E)`` of the true E (the
    model behind the unobservable covariance) to within 45 % rms (measured 37 %)."""
    from phonenav import geometry as G
    from phonenav.rests import refine_rests

    base = preset("smartphone").only("white_noise")
    full = preset("smartphone").only("white_noise", "scale_misalignment")
    act, pred = [], []
    for seed in range(6):
        mo = realistic("box", np.random.default_rng([seed, 7]).uniform(0.1, 0.6, 3), np.random.default_rng(seed))
        i0 = simulate_imu(mo, base, np.random.default_rng(1000 + seed))
        sim1 = simulate(mo, full, np.random.default_rng(1000 + seed))
        i1 = sim1.imu
        m0 = measure(i0, "box", MeasureConfig(profile=full))
        m1 = measure(i1, "box", MeasureConfig(profile=full), rests=m0.rests.rests)
        te = sim1.truth.errors
        e = np.r_[(te.accel_matrix() - np.eye(3)).ravel(), (te.gyro_matrix() - np.eye(3)).ravel()]
        zr = trim_rests(refine_rests(i1, m0.rests.rests), i1.t)
        idx = np.array([[r.i_start, r.i_end - 1] for r in zr])
        B = G.sensor_error_jacobian(i1.t, m1.solution.R, i1.accel, i1.gyro, idx)
        act.append(m1.corners - m0.corners)
        pred.append((B @ e).reshape(-1, 3))
    act, pred = np.array(act), np.array(pred)
    miss = np.sqrt(np.sum((act - pred) ** 2) / np.sum(act ** 2))
    assert miss < 0.45, miss


def test_measure_resampled_rate(box_run, tmp_path, capsys):
    rec, truth = box_run
    out = tmp_path / "r.json"
    assert main(["measure", rec, "--shape", "box", "--rate", "50", "--json", str(out)]) == 0
    d = json.load(open(out))
    assert d["n_rests"] == 6
    assert abs(d["volume_m3"] - truth["volume_m3"]) < 4 * d["volume_sigma_m3"]
