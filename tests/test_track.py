"""The track job on simulated walks and paths: closure honest against its sigma in both directions
(level walks, ramps, long stand-stills, lost packets), rates, gates, innovation monitoring, the CLI,
and real walks when the shared data are there."""

import json
from pathlib import Path

import numpy as np
import pytest

from phonenav.cli.main import main
from phonenav.data import ImuData
from phonenav.io import write_recording
from phonenav.track import CLOSURE_SIGMA, TrackConfig, horizontal_distance, track
from phonenav.walk import simulate_walk

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
if not DATA.exists():
    DATA = Path("/work/shared/data")


def _errors(truth, res):
    d = res.final_displacement - (truth.p[-1] - truth.p[0])
    return np.hypot(d[0], d[1]) / res.closure_sigma, abs(d[2]) / np.sqrt(res.final_cov[2, 2])


def _coverage(z, low=0.85, median=(0.35, 1.3)):
    """Two-sided: not too many outside 2 sigma, and the sigma not simply inflated."""
    z = np.asarray(z)
    assert np.mean(z <= 2.0) >= low, f"{np.mean(z <= 2.0):.2f} within 2 sigma"
    assert median[0] <= np.median(z) <= median[1], f"median |e|/sigma {np.median(z):.2f}"


@pytest.mark.parametrize("kw", [dict(rate_hz=100.0), dict(rate_hz=200.0, slope=0.05), dict(rate_hz=100.0, pause_s=20.0),
                                dict(rate_hz=100.0, lost=0.05)],
                         ids=["level-100Hz", "5%-ramp-200Hz", "20s-pause", "5%-lost-packets"])
def test_closure_honest_both_ways(kw):
    """Horizontal closure (its RMS sigma) and height, default settings, 24 walks of 6 strides."""
    zh, zz = [], []
    for seed in range(24):
        truth, imu = simulate_walk(1000 + seed, n_strides=6, **kw)
        res = track(imu, "foot")
        assert not res.level_floor and res.reliable
        a, b = _errors(truth, res)
        zh.append(a)
        zz.append(b)
    _coverage(zh)
    # an accelerometer sampling points at 100 Hz misses part of each heel strike's impulse (and lost
    # samples hide more): the sampling-error model sees most of it, not all (83 % at 100 Hz)
    _coverage(zz, low=0.8)


def test_level_floor_on_a_ramp_is_confidently_wrong_so_it_is_opt_in():
    """On a 3 % ramp the level-floor aid holds every stance at the first one's height: the height it
    gives is off by many sigma; the default (off) measures the ramp within its sigma."""
    truth, imu = simulate_walk(31, n_strides=8, rate_hz=100.0, slope=0.03)
    rise = truth.p[-1, 2] - truth.p[0, 2]
    on = track(imu, "foot", config=TrackConfig(level_floor="on"))
    assert on.level_floor and "level-floor" in [w.code for w in on.warnings]
    assert abs(on.final_displacement[2] - rise) > 5 * np.sqrt(on.final_cov[2, 2])
    off = track(imu, "foot")
    assert not off.level_floor
    assert abs(off.final_displacement[2] - rise) <= 2.5 * np.sqrt(off.final_cov[2, 2])


def test_level_floor_auto_stays_off_on_stairs():
    truth, imu = simulate_walk(21, n_strides=5, rate_hz=100.0, rise_m=0.34)  # 2 x 17 cm per stride
    res = track(imu, "foot", config=TrackConfig(level_floor="auto"))
    assert not res.level_floor and "level-floor" not in [w.code for w in res.warnings]
    assert res.final_displacement[2] == pytest.approx(5 * 0.34, abs=3 * res.std_p[-1, 2] + 0.01)


def test_shuffles_are_never_silent():
    """A foot sliding without turning looks still to an IMU where it glides at a constant speed;
    where that breaks the model, the result says so."""
    for seed in range(4):
        truth, imu = simulate_walk(2000 + seed, n_strides=8, rate_hz=100.0, shuffles=3)
        codes = {w.code for w in track(imu, "foot").warnings}
        assert codes & {"zupt-drift", "zupt-inconsistent", "swing-inconsistent"}, codes


def test_distance_is_the_horizontal_path_length():
    t = np.linspace(0, 10, 1001)
    p = np.column_stack([np.cos(t * np.pi / 5), np.sin(t * np.pi / 5), 0.3 * t])  # one turn, climbing
    assert horizontal_distance(p, t, step_s=0.01) == pytest.approx(2 * np.pi, rel=1e-3)


def test_works_from_100_to_1000_hz():
    """One walk at 1000 Hz decimated to 250 and 100 Hz (without the swing error, which is white at
    the simulated rate and would be sqrt(10) times denser after decimation)."""
    truth, imu = simulate_walk(7, n_strides=5, rate_hz=1000.0, swing_noise=0.0)
    for step in (1, 4, 10):
        sub = ImuData(imu.t[::step], imu.accel[::step], imu.gyro[::step], meta={"source": "sim"})
        res = track(sub, "foot")
        e = res.final_displacement - (truth.p[-1] - truth.p[0])
        assert np.linalg.norm(e) <= 3 * res.final_sigma
        assert res.distance_m == pytest.approx(truth.meta["distance_m"], rel=0.05)
        assert res.farthest[1] == pytest.approx(np.max(np.hypot(*(truth.p[:, :2] - truth.p[0, :2]).T)), abs=0.3)


def test_gates_flag_a_gyro_in_deg_per_s_and_a_flipped_sensor():
    truth, imu = simulate_walk(9, n_strides=8, rate_hz=100.0)
    assert track(imu, "foot").reliable
    degs = ImuData(imu.t, imu.accel, np.degrees(imu.gyro), meta={"source": "degs"})
    res = track(degs, "foot")
    assert not res.reliable and {"gyro-rate", "swing-velocity", "stance-tilt"} & {w.code for w in res.warnings}
    half = len(imu) // 2
    flip = np.array([1.0, -1.0, -1.0])  # turned over about x mid-recording, without the turn in the gyro
    flipped = ImuData(imu.t, np.vstack([imu.accel[:half], imu.accel[half:] * flip]),
                      np.vstack([imu.gyro[:half], imu.gyro[half:] * flip]), meta={"source": "flipped"})
    res = track(flipped, "foot")
    assert not res.reliable and res.to_json_dict()["reliable"] is False


def test_speed_gate_on_a_clock_ten_times_too_slow():
    """100 Hz samples stamped at 10 Hz: every displacement 100 times too large, every speed 10 times."""
    truth, imu = simulate_walk(10, n_strides=8, rate_hz=100.0)
    slow = ImuData(imu.t * 10.0, imu.accel, imu.gyro, meta={"source": "slow-clock"})
    res = track(slow, "foot")
    assert not res.reliable and "track-speed" in {w.code for w in res.warnings}


def test_an_inconsistent_stance_is_inflated_and_named():
    """A stance model that claims less motion than the foot makes (the sole's give 0.5 mm/s, a
    lever of 3 cm): the ZUPT innovations cannot agree with their sigma; the monitor inflates those
    stances and says so. The default model, fitted to each walk's own innovations, is consistent
    on the whole (stance NIS per degree of freedom near 1); at most a stance or two whose foot
    moved more than the others is inflated, mildly."""
    from phonenav.stance import StanceConfig

    tight = TrackConfig(zupt_sigma=0.0005, stance=StanceConfig(lever_m=0.03, zupt_speed=0.01, tau_s=0.02))
    flagged, default_flagged = 0, 0
    for seed in range(6):
        truth, imu = simulate_walk(3000 + seed, n_strides=6, rate_hz=100.0)
        res = track(imu, "foot", config=tight)
        if {"zupt-inconsistent", "zupt-drift"} & {w.code for w in res.warnings}:
            flagged += 1
            assert res.monitor.inflation.max() > 1.0 and res.to_json_dict()["innovations"]["stances_inflated"] >= 1
        d = track(imu, "foot")
        inn = d.to_json_dict()["innovations"]
        assert 0.5 < inn["stance_nis_per_dof_median"] < 2.0 and inn["stances_inflated"] <= 2
        assert d.monitor.inflation.max() < 2.0
        default_flagged += inn["stances_inflated"] > 0
    assert flagged >= 4 and default_flagged <= 3


def test_table_path_with_stops():
    from phonenav.imu import preset, simulate_imu
    from phonenav.motion import realistic

    pts = [[0, 0, 0], [0.5, 0, 0], [0.5, 0.4, 0], [0.9, 0.4, 0]]
    motion = realistic("path", points=pts, rng=3)
    imu = simulate_imu(motion, preset("smartphone"), 3)
    res = track(imu, "table")
    assert len(res.rests) == 4
    true = np.array(pts[-1], float) - pts[0]
    err = np.linalg.norm(res.final_displacement - true)
    assert err <= 3 * res.final_sigma + 0.002
    assert res.distance_m == pytest.approx(0.5 + 0.4 + 0.4, abs=0.03)
    # measure --shape path is the special case: the same rests, the same sides (to 1.5 mm: its
    # ZUPTs measure the velocity each rest's accelerometer shows above the tremor band's edge)
    from phonenav.measure import MeasureConfig, measure

    m = measure(imu, "path", MeasureConfig(time_align=False))  # track does not align the streams
    k = [(r.i_start + r.i_end - 1) // 2 for r in res.rests]
    sides = np.linalg.norm(np.diff(res.p[k], axis=0), axis=1)
    assert sides == pytest.approx(np.asarray(m.sides), abs=1.5e-3)


def test_hand_path_with_stops():
    from phonenav.imu import preset, simulate_imu
    from phonenav.motion import realistic

    pts = [[0, 0, 0], [0.6, 0.1, 0], [0.6, 0.7, 0.1]]
    motion = realistic("path", points=pts, rng=4)
    imu = simulate_imu(motion, preset("smartphone"), 4)
    res = track(imu, "hand")
    assert len(res.rests) == 3
    err = np.linalg.norm(res.final_displacement - (np.array(pts[-1], float) - pts[0]))
    assert err <= 3 * res.final_sigma + 0.002


def test_cli_track_json_csv_and_bad_input(tmp_path, capsys):
    truth, imu = simulate_walk(11, n_strides=4, rate_hz=100.0)
    rec = tmp_path / "walk.csv"
    write_recording(rec, imu, fmt="phonenav")
    out_json, out_csv = tmp_path / "w.json", tmp_path / "w.csv"
    assert main(["track", str(rec), "--mount", "foot", "--json", str(out_json), "--csv", str(out_csv)]) == 0
    d = json.loads(out_json.read_text())
    for key in ("mount", "duration_s", "n_rests", "rests_s", "distance_m", "final_displacement_m",
                "final_displacement_sigma_m", "closure_sigma_m", "closure_sigma_definition", "farthest_point_m",
                "farthest_point_xyz_m", "reliable", "innovations", "warnings"):
        assert key in d
    assert d["closure_sigma_definition"] == CLOSURE_SIGMA
    em = d["error_model"]  # the closure sigma's parts, in quadrature, add up to it
    parts = [em[k] for k in ("closure_sigma_filter_m", "closure_sigma_gyro_scale_misalignment_m",
                             "closure_sigma_still_point_m")]
    assert min(parts) > 0 and np.hypot.reduce(parts) == pytest.approx(d["closure_sigma_m"], rel=1e-9)
    assert set(em["estimated_from_the_walk"]) == {"sigma0", "share", "swing_density"}
    assert d["mount"] == "foot" and d["n_rests"] == len(truth.rests) and d["reliable"]
    assert abs(d["final_displacement_m"] - np.linalg.norm(truth.p[-1] - truth.p[0])) <= 3 * d["final_displacement_sigma_m"]
    far = np.max(np.hypot(*(truth.p[:, :2] - truth.p[0, :2]).T))
    assert d["farthest_point_m"] == pytest.approx(far, abs=3 * d["final_displacement_sigma_m"])
    header = out_csv.read_text().splitlines()[0].split(",")
    assert header[0] == "t (s)" and "yaw (deg)" in header and "sigma_yaw (deg)" in header and len(header) == 19
    rows = np.loadtxt(out_csv, delimiter=",", skiprows=1)
    assert rows.shape[0] == len(imu)
    assert rows[-1, 1:4] == pytest.approx(np.array(d["final_displacement_xyz_m"]), abs=1e-5)
    capsys.readouterr()
    still = ImuData(np.arange(2000) / 100.0, np.tile([0, 0, 9.81], (2000, 1)) + 0.01 * np.random.default_rng(0).normal(size=(2000, 3)),
                    0.001 * np.random.default_rng(1).normal(size=(2000, 3)), meta={"source": "sim"})
    bad = tmp_path / "still.csv"
    write_recording(bad, still, fmt="phonenav")
    assert main(["track", str(bad), "--mount", "foot"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "still.csv" in err[0] and "not a walk" in err[0]


def test_cli_simulated_walk_and_its_report(tmp_path):
    """simulate --walk writes a recording and its truth; track --report writes index.html with the
    closure, its sigma definition, the farthest point and the five figures."""
    rec, rep = tmp_path / "walk.csv", tmp_path / "rep"
    assert main(["simulate", str(rec), "--walk", "5", "--seed", "2"]) == 0
    truth = json.loads((tmp_path / "walk.truth.json").read_text())
    assert main(["track", str(rec), "--mount", "foot", "--report", str(rep), "--json", str(tmp_path / "w.json")]) == 0
    d = json.loads((tmp_path / "w.json").read_text())
    e = np.array(d["final_displacement_xyz_m"]) - truth["final_displacement_xyz_m"]
    assert np.hypot(e[0], e[1]) <= 3 * d["closure_sigma_m"]
    page = (rep / "index.html").read_text()
    assert "farthest point" in page and "RMS" in page and "closure error" in page
    for name in ("top_view", "height", "speed", "statistic", "innovations"):
        assert (rep / f"{name}.png").stat().st_size > 1000 and f"{name}.png" in page


def test_cli_reads_an_xio_style_csv_with_duplicated_rows_and_a_drop_out(tmp_path):
    """Time (s), gyro in deg/s, accel in g with gravity, repeated rows, 7 samples lost (18 ms at 400 Hz)."""
    truth, imu = simulate_walk(5, n_strides=4, rate_hz=400.0)
    rng = np.random.default_rng(0)
    keep = np.ones(len(imu), bool)
    keep[len(imu) // 2: len(imu) // 2 + 7] = False
    rows = np.column_stack([imu.t, np.degrees(imu.gyro), imu.accel / 9.80665])[keep]
    dup = np.sort(rng.choice(len(rows) - 1, 40, replace=False))
    rows = np.insert(rows, dup + 1, rows[dup], axis=0)
    rec = tmp_path / "long_walk.csv"
    header = ("Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),"
              "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)")
    np.savetxt(rec, rows, delimiter=",", header=header, comments="", fmt="%.9g")
    out = tmp_path / "w.json"
    assert main(["track", str(rec), "--mount", "foot", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["n_rests"] == len(truth.rests)
    err = np.linalg.norm(np.array(d["final_displacement_xyz_m"]) - (truth.p[-1] - truth.p[0]))
    assert err <= 3 * d["final_displacement_sigma_m"]
    assert d["distance_m"] == pytest.approx(truth.meta["distance_m"], rel=0.05)


@pytest.mark.skipif(not (DATA / "xio-long-walk" / "long_walk.csv").exists(), reason="shared data absent")
def test_real_xio_long_walk_closes_within_its_two_sigma():
    from phonenav.io import ReadOptions, read_recording

    imu = read_recording(str(DATA / "xio-long-walk" / "long_walk.csv"), ReadOptions(max_gap=0.05))
    res = track(imu, "foot")
    d = res.final_displacement
    assert np.hypot(d[0], d[1]) <= min(0.2, 2 * res.closure_sigma) and res.reliable
    assert 55.0 < res.distance_m < 62.0


@pytest.mark.skipif(not (DATA / "ipol-gait-s1-3").exists(), reason="shared data absent")
@pytest.mark.parametrize("name", ["1-4_lf", "2-3_rf"])
def test_real_ipol_walks_need_no_rate_and_agree_with_the_reference_stances(name):
    from phonenav.io import read_recording
    from phonenav.stance import stance_agreement

    folder = DATA / "ipol-gait-s1-3"
    imu = read_recording(str(folder / f"{name}.txt"))
    res = track(imu, "foot")
    meta = json.loads((folder / f"{name[:-3]}.json").read_text())
    ev = np.array(meta["LeftFootEvents" if name.endswith("lf") else "RightFootEvents"])
    assert stance_agreement(imu.t, res.rests, ev, 100.0).f1 >= 0.93
    assert res.farthest[1] == pytest.approx(10.0, abs=0.6) and res.reliable


def test_interval_mean_inputs_hold_each_sample_over_its_interval():
    """A rotation whose rate is constant over each interval (what a strapdown-integrating IMU's
    increments say): the interval-mean mechanisation reproduces the product of the increments;
    interpolating between the samples does not."""
    from phonenav.eskf import FilterConfig, run_filter
    from phonenav.frames import so3_exp, so3_log

    rng = np.random.default_rng(4)
    fs, n0, n1 = 100.0, 100, 200
    w = np.zeros((n0 + n1, 3))
    w[n0:] = rng.normal(0.0, 4.0, (n1, 3))  # rad/s, a new rate every interval
    t = np.arange(n0 + n1) / fs
    R = np.eye(3)
    for k in range(n0, n0 + n1):
        R = R @ so3_exp(w[k] / fs)  # sample k: the rate over (t_{k-1}, t_k]
    imu = ImuData(t, np.tile([0.0, 0.0, 9.80665], (n0 + n1, 1)), w)
    errs = {}
    for means in (True, False):
        sol = run_filter(imu, [(0, n0)], None, FilterConfig(interval_means=means, zaru=False), smooth=False)
        errs[means] = np.linalg.norm(so3_log(sol.R[-1].T @ R))
    assert errs[True] < 1e-6 < 1e-2 < errs[False]


def test_interval_mean_walk_with_lost_packets_closes_better_than_interpolated():
    """Simulated strapdown-increment IMU at 100 Hz, 5 % packets lost (the next packet holds the
    lost increment): read as interval means (the meta says so) the closure error is a fraction of
    the interpolating mechanisation's, and the swings end with small velocity errors."""
    e_auto, e_point, swing = [], [], []
    for seed in range(6):
        truth, imu = simulate_walk(200 + seed, n_strides=6, rate_hz=100.0, sample_kind="interval-mean", lost=0.05,
                                   swing_noise=0.0)
        assert imu.meta["sample_kind"] == "interval-mean"
        for cfg, out in ((None, e_auto), (TrackConfig(inputs="point"), e_point)):
            res = track(imu, "foot", config=cfg)
            d = res.final_displacement - (truth.p[-1] - truth.p[0])
            out.append(np.hypot(d[0], d[1]))
            if cfg is None:
                swing.append(np.median(np.linalg.norm(res.monitor.swing_error[1:], axis=1)))
    assert np.median(e_auto) < 0.5 * np.median(e_point)
    assert np.median(swing) < 0.05


def test_drop_outs_of_interval_means_are_held_not_interpolated():
    from phonenav.track import _hold_bridged

    t = np.arange(10) / 100.0
    g = np.arange(30, dtype=float).reshape(10, 3)
    imu = ImuData(t, np.ones((10, 3)), g, bridged=[(t[2], t[5])])
    held, notes = _hold_bridged(imu)
    assert np.array_equal(held.gyro[3:5], np.tile(g[5], (2, 1))) and np.array_equal(held.gyro[:3], g[:3])
    assert held.bridged == [] and [n.code for n in notes] == ["gap-held"]
    assert _hold_bridged(ImuData(t, np.ones((10, 3)), g))[1] == []


@pytest.mark.skipif(not (DATA / "ipol-gait-s1-3").exists(), reason="shared data absent")
def test_real_xsens_walk_with_packets_lost_in_the_swing():
    """1-6_rf loses 248 packets, some at 10 rad/s: held as the interval means they are, the walk
    closes within 0.5 m; interpolated across, its attitude is lost and it ends 1.8 m off."""
    from phonenav.io import ReadOptions, read_recording

    imu = read_recording(str(DATA / "ipol-gait-s1-3" / "1-6_rf.txt"), ReadOptions(max_gap=0.05))
    assert imu.meta["sample_kind"] == "interval-mean"
    held = track(imu, "foot")
    point = track(imu, "foot", config=TrackConfig(inputs="point"))
    assert "gap-held" in {w.code for w in held.warnings}
    assert np.hypot(*held.final_displacement[:2]) < 0.5 < 1.0 < np.hypot(*point.final_displacement[:2])
