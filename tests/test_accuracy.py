"""Tests of phonenav.accuracy: determinism across worker counts, statistics against numpy, rest
matching, the error budget's one-source-on configurations, a small seeded Monte Carlo, the CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from phonenav import accuracy as acc
from phonenav.imu import SOURCES, simulate_imu

FAST = dict(move_range=(1.0, 1.5), rest_range=(1.4, 2.0))


def _json(result):
    return json.dumps(result.to_json_dict(), sort_keys=True)


# ------------------------------------------------------------------------------ determinism


@pytest.mark.slow
def test_same_seed_same_results_whatever_the_worker_count():
    cfg = acc.StudyConfig(n_runs=6, seed=11, size_range=(0.1, 0.5), motion=FAST)
    one = acc.run_study(cfg, workers=1)
    two = acc.run_study(cfg, workers=2)
    assert _json(one) == _json(two)
    # a run depends on (seed, index) only: the first 3 runs of a 3-run study are the same runs
    three = acc.run_study(dataclasses.replace(cfg, n_runs=3), workers=1)
    assert json.dumps(three.runs) == json.dumps(one.runs[:3])
    # and a different seed gives different sizes
    other = acc.run_study(dataclasses.replace(cfg, n_runs=2, seed=12), workers=1)
    assert other.runs[0]["size"] != one.runs[0]["size"]


def test_run_rngs_are_the_spawned_children():
    ss = np.random.SeedSequence(5).spawn(4)[3]
    want = [np.random.default_rng(c).standard_normal(3) for c in ss.spawn(3)]
    got = acc.run_rngs(5, 3)
    for k, w in zip(("size", "motion", "sensor"), want):
        np.testing.assert_array_equal(got[k].standard_normal(3), w)


# ------------------------------------------------------------------------------ statistics


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 300))
def test_error_stats_against_numpy(seed, n):
    rng = np.random.default_rng(seed)
    e = rng.standard_t(3, size=n) * 0.01
    s = rng.uniform(0.002, 0.03, size=n)
    got = acc.error_stats(e, s)
    a = np.abs(e)
    assert got["n"] == n
    assert got["median_abs"] == pytest.approx(np.median(a), rel=1e-12)
    assert got["p95_abs"] == pytest.approx(np.percentile(a, 95), rel=1e-12)
    assert got["rms"] == pytest.approx(np.sqrt(np.mean(e * e)), rel=1e-12)
    assert got["mean"] == pytest.approx(np.mean(e), rel=1e-12, abs=1e-15)
    assert got["coverage_1sigma"] == np.count_nonzero(a <= s) / n
    assert got["coverage_2sigma"] == np.count_nonzero(a <= 2 * s) / n


def test_error_stats_drops_nans_and_gaussian_coverage():
    rng = np.random.default_rng(0)
    s = rng.uniform(0.5, 2.0, size=20000)
    e = s * rng.standard_normal(s.size)
    e[:10] = np.nan
    got = acc.error_stats(e, s)
    assert got["n"] == s.size - 10
    # honest Gaussian sigmas: 0.6827 and 0.9545, binomial sd ~0.003
    assert abs(got["coverage_1sigma"] - 0.6827) < 0.012
    assert abs(got["coverage_2sigma"] - 0.9545) < 0.006
    empty = acc.error_stats([np.nan, np.nan], [1.0, 1.0])
    assert empty["n"] == 0 and np.isnan(empty["rms"])


def test_study_result_errors_and_pooled_sides():
    truth = acc.true_values("box", (0.4, 0.3, 0.2))
    runs = []
    for k, d in enumerate([0.001, -0.002, 0.003]):
        val = {q: truth[q] + d for q in truth}
        runs.append({"truth": truth, "value": val, "sigma": {q: 0.0025 for q in truth}, "ok": True,
                     "error": None, "n_true": 6, "n_detected": 6, "missed": 0, "invented": 0, "index": k})
    runs.append({"truth": truth, "value": {q: np.nan for q in truth}, "sigma": {q: np.nan for q in truth},
                 "ok": False, "error": "ShapeError: found 5", "n_true": 6, "n_detected": 5, "missed": 1,
                 "invented": 0, "index": 3})
    r = acc.StudyResult(None, runs, shape="box")
    np.testing.assert_allclose(r.errors("length")[:3], [0.001, -0.002, 0.003], atol=1e-15)
    assert np.isnan(r.errors("length")[3])
    assert r.errors("sides").shape == (12,)
    st_ = r.stats("sides")
    assert st_["n"] == 9
    assert st_["rms"] == pytest.approx(np.sqrt(np.mean(np.array([1, 4, 9]) * 1e-6)), rel=1e-9)
    assert st_["coverage_1sigma"] == pytest.approx(2 / 3)
    rel = r.stats("volume", relative=True)
    assert rel["mean"] == pytest.approx(np.mean([0.001, -0.002, 0.003]) / 0.024, rel=1e-9)
    s = r.summary()
    assert s["n_failed"] == 1 and s["rests"]["missed"] == 1 and s["rests"]["runs_with_wrong_count"] == 1
    assert "found 5" in r.format_table()


def test_match_rests():
    true = [[0, 2], [4, 6], [8, 10]]
    assert acc.match_rests(true, [[0.1, 1.9], [4.2, 5.8], [8.0, 9.9]]) == (3, 0, 0)
    # one missed, one invented (mid-move), one split in two (the second half is invented)
    assert acc.match_rests(true, [[0.1, 1.9], [2.9, 3.3], [8.0, 8.9], [9.0, 9.9]]) == (2, 1, 2)
    # one detected rest spanning two true ones pairs with at most one of them
    assert acc.match_rests(true, [[0, 6]]) == (1, 2, 0)
    assert acc.match_rests(true, []) == (0, 3, 0)


# ------------------------------------------------------------------------------ budget


def test_budget_switches_exactly_one_source_on():
    cfg = acc.StudyConfig(n_runs=2, seed=3, motion={"wobble_deg": (2.0, 4.0)})
    full = cfg.profile
    pairs = acc.budget_studies(cfg)
    names = [n for n, _ in pairs]
    sensor = [s for s in acc.BUDGET_SENSOR_SOURCES if s in full.active_sources()]
    assert names == ["none"] + sensor + ["hand_wobble", "tilt", "all_calm", "all"]
    assert "scale_misalignment" in sensor and "white_noise" in sensor and "jitter" in sensor
    base_size, base_motion, _ = acc.build_run(pairs[0][1], 1)
    for name, c in pairs:
        assert c.sensor_for_filter is full  # the filter always assumes the full profile
        assert c.true_rests and c.seed == cfg.seed and c.n_runs == cfg.n_runs
        wob, tilt = c.motion["wobble_deg"], c.motion["tilt_deg"]
        if name in sensor:
            assert c.profile.active_sources() == (name,)
            for f in SOURCES[name]:  # the switched-on source keeps the full profile's values
                assert getattr(c.profile, f) == getattr(full, f)
            assert max(wob) == 0 and tilt == 0
        elif name == "hand_wobble":
            assert c.profile.active_sources() == () and tuple(wob) == (2.0, 4.0) and tilt == 0
        elif name == "tilt":
            assert c.profile.active_sources() == () and max(wob) == 0 and tilt == acc.BUDGET_TILT_DEG
        elif name == "none":
            assert c.profile.active_sources() == () and max(wob) == 0 and tilt == 0
        elif name == "all_calm":
            assert c.profile is full and max(wob) == 0 and tilt == 0
        else:
            assert c.profile is full and tuple(wob) == (2.0, 4.0) and tilt == acc.BUDGET_TILT_DEG
        # same seed: same sizes and timings (the motion sources change only wobble / tilt)
        size, mot, _ = acc.build_run(c, 1)
        assert size == base_size
        np.testing.assert_allclose(mot.rests, base_motion.rests, atol=0)
        np.testing.assert_allclose(mot.duration, base_motion.duration, atol=0)
        # and the sensor realisation of one source is the full profile's for that source
    rng_a = acc.build_run(pairs[1][1], 0)[2]
    rng_b = acc.build_run(pairs[-1][1], 0)[2]
    assert rng_a.bit_generator.state == rng_b.bit_generator.state


@pytest.mark.slow
def test_budget_of_a_tiny_study_has_sensible_ordering():
    cfg = acc.StudyConfig(n_runs=4, seed=2, motion=FAST)
    b = acc.run_budget(cfg, workers=2, sources=["white_noise", "scale_misalignment", "tilt"])
    rms = b.rms()
    # noise-free chain floor is far below the white-noise error; a tilted table costs ~nothing
    for q in ("length", "width", "height"):
        assert rms["none"][q] < 0.2 * rms["white_noise"][q]
        assert rms["tilt"][q] < 2 * rms["none"][q] + 1e-5
    assert set(b.dominant().values()) <= {"white_noise", "scale_misalignment"}
    text = b.format()
    assert "scale_misalignment: do the ZUPTs observe it? NO" in text and "calibrate" in text


# ------------------------------------------------------------------------------ small Monte Carlo


@pytest.mark.slow
@pytest.mark.statistical
def test_small_monte_carlo_accuracy_and_coverage():
    cfg = acc.StudyConfig(n_runs=30, seed=7, motion=FAST)
    r = acc.run_study(cfg, workers=2)
    s = r.summary()
    assert s["n_failed"] == 0 and s["rests"]["missed"] == 0 and s["rests"]["invented"] == 0
    sides = r.stats("sides")
    # smartphone profile, 0.4 x 0.3 x 0.2 m box: ~1.5 mm RMS per side in longer studies
    assert 0.2e-3 < sides["rms"] < 5e-3
    assert abs(sides["mean"]) < 2e-3
    # honest sigmas, judged both ways on the 90 side errors: an honest Gaussian gives 1-sigma
    # coverage 0.683 (binomial sd 0.049), 2-sigma 0.954 (sd 0.022) and median |e|/sigma 0.674 (sd
    # of the sample median 1/(2 f(0.674) sqrt(90)) = 0.083); bands +-3 sd. Sigmas 2x too large
    # (coverage 0.95, median 0.34) or too small (0.38, 1.35) fail. Measured 0.733, 0.978, 0.605.
    z = np.abs(r.errors("sides") / r.sigma("sides"))
    assert z.size == 90 and np.all(np.isfinite(z))
    assert 0.54 <= sides["coverage_1sigma"] <= 0.83
    assert 0.89 <= sides["coverage_2sigma"] <= 1.0
    assert 0.425 <= float(np.median(z)) <= 0.92
    assert r.stats("volume", relative=True)["rms"] < 0.05


@pytest.mark.slow
def test_known_geometry_mode_matches_the_simulation_records():
    cfg = acc.StudyConfig(n_runs=2, seed=4, motion=FAST)
    imus, recs = [], []
    for i in range(2):
        size, mot, rng = acc.build_run(cfg, i)
        imus.append(simulate_imu(mot, cfg.profile, rng))
        recs.append(acc.simulate_run(cfg, i))
    known = acc.measure_known(imus, cfg.size, profile=cfg.profile, names=["a", "b"])
    assert known.shape == "box" and known.mode == "known_geometry"
    for k in range(2):
        assert known.runs[k]["value"] == recs[k]["value"]
    np.testing.assert_array_equal(known.errors("volume"), acc.run_study(cfg, workers=1).errors("volume"))
    assert "from the rest count" in known.format_table()
    rect = acc.measure_known(imus[:1], (0.4, 0.3, 0.2), shape="box")
    assert rect.quantities == acc.QUANTITIES["box"]


# ------------------------------------------------------------------------------ CLI


def test_cli_simulation_json_and_usage_errors(tmp_path, capsys):
    from phonenav.cli.main import main

    out = tmp_path / "acc.json"
    code = main(["accuracy", "--runs", "3", "--workers", "1", "--seed", "5", "--move-time", "1.0", "1.5",
                 "--rest-time", "1.4", "2.0", "--json", str(out), "--no-progress"])
    assert code == 0
    text = capsys.readouterr().out
    assert "all sides" in text and "|e|<=1s" in text
    d = json.loads(out.read_text())["accuracy"]
    assert d["n_runs"] == 3 and len(d["runs"]) == 3 and d["config"]["seed"] == 5
    cfg = acc.StudyConfig(n_runs=3, seed=5, motion={"move_range": (1.0, 1.5), "rest_range": (1.4, 2.0),
                                                   "wobble_deg": (1.0, 5.0), "tilt_deg": 0.0})
    direct = acc.run_study(cfg, workers=1)
    assert d["stats"]["sides"]["rms"] == pytest.approx(direct.stats("sides")["rms"], rel=1e-12)

    assert main(["accuracy", "--truth", "0.4", "0.3", "0.2"]) == 2
    assert main(["accuracy", "--size", "0.4", "0.3"]) == 2
    assert main(["accuracy", "--size", "0.4", "0.3", "0.2", "--size-range", "0.1", "0.5"]) == 2
    assert main(["accuracy", "--runs", "0"]) == 2
    assert main(["accuracy", "--truth", "0.4", "0.3", "0.2", str(tmp_path / "missing.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("phonenav: error:") == 5 and "Traceback" not in err


@pytest.mark.slow
def test_report_figures(tmp_path):
    from phonenav.io.figures import save_figures
    from phonenav.plots.accuracy import figures, plot_error_histograms

    cfg = acc.StudyConfig(n_runs=5, seed=9, motion=FAST)
    r = acc.run_study(cfg, workers=1)
    fig = plot_error_histograms(r)
    counts = [sum(p.get_height() for p in ax.patches) for ax in fig.axes]
    assert counts == [r.ok.sum()] * len(r.quantities)  # every measured run in every histogram
    assert fig.axes[0].get_xlabel() == "length error (mm)"
    b = acc.run_budget(cfg, workers=1, sources=["bias"])
    paths = save_figures(tmp_path / "rep", figures(r, budget=b), dpi=110)
    assert sorted(p.rsplit("/", 1)[1] for p in paths) == ["budget.png", "error_vs_side.png",
                                                          "errors_histogram.png", "sigma_vs_error.png"]
    for p in paths:
        assert open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n"


def test_cli_known_geometry_on_written_recordings(tmp_path, capsys):
    from phonenav.cli.main import main
    from phonenav.io import read_recording, write_recording

    cfg = acc.StudyConfig(n_runs=2, seed=21, motion=FAST)
    paths = []
    for i in range(2):
        _, mot, rng = acc.build_run(cfg, i)
        path = tmp_path / f"box{i}.csv"
        write_recording(str(path), simulate_imu(mot, cfg.profile, rng), "phonenav")
        paths.append(str(path))
    out = tmp_path / "known.json"
    assert main(["accuracy", "--truth", "0.4", "0.3", "0.2", *paths, "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "2 recording(s) of a box 0.4 x 0.3 x 0.2 m" in text
    d = json.loads(out.read_text())["accuracy"]
    assert d["mode"] == "known_geometry" and d["recordings"] == paths and d["n_failed"] == 0
    direct = acc.measure_known([read_recording(p) for p in paths], (0.4, 0.3, 0.2))
    assert d["stats"]["volume"]["rms"] == pytest.approx(direct.stats("volume")["rms"], rel=1e-12)
    assert d["stats"]["sides"]["rms"] < 5e-3


def test_cli_known_geometry_exits_non_zero_when_a_recording_fails(tmp_path, capsys):
    from phonenav.cli.main import main
    from phonenav.data import ImuData
    from phonenav.io import write_recording

    cfg = acc.StudyConfig(n_runs=1, seed=21, motion=FAST)
    _, mot, rng = acc.build_run(cfg, 0)
    good = tmp_path / "box.csv"
    write_recording(str(good), simulate_imu(mot, cfg.profile, rng), "phonenav")
    t = np.arange(0, 12, 0.01)
    still = ImuData(t, np.tile([0.0, 0.0, 9.81], (t.size, 1)) + 1e-3 * np.random.default_rng(1).standard_normal((t.size, 3)),
                    1e-4 * np.random.default_rng(2).standard_normal((t.size, 3)))
    bad = tmp_path / "still.csv"
    write_recording(str(bad), still, "phonenav")
    out = tmp_path / "known.json"
    assert main(["accuracy", "--truth", "0.4", "0.3", "0.2", str(good), str(bad), "--json", str(out)]) == 1
    captured = capsys.readouterr()
    assert "failed: " in captured.out and "still.csv" in captured.out
    assert "1 of 2 recording(s) could not be measured" in captured.err
    assert json.loads(out.read_text())["accuracy"]["n_failed"] == 1


# ------------------------------------------------------------------------------ artefacts


def test_artefact_options_parse_with_units_and_refuse_nonsense():
    from phonenav.artefacts import ARTEFACTS, parse_artefacts

    a = parse_artefacts(["gyro_delay=20ms", "gyro_rate=59Hz,accel_lowpass=20", "tremor=0.3..1mm",
                         "accel_bias=50mg", "accel_scale=1%", "move_time=3-5s", "clump=5", "calibrate=12"])
    assert a.get("gyro_delay") == pytest.approx(0.020)
    assert a.stream().gyro_rate_hz == 59.0 and a.stream().accel_lowpass_hz == 20.0 and a.stream().clump == 5
    kw = a.motion_kwargs()
    assert kw["tremor_m"] == pytest.approx((0.3e-3, 1e-3)) and kw["move_range"] == (3.0, 5.0)
    assert a.sensor(acc.StudyConfig().profile).accel_bias_sigma == pytest.approx(0.05 * 9.80665)
    assert a.calibrate_poses == 12
    assert parse_artefacts(["gyro_delay=-0.05"]).get("gyro_delay") == pytest.approx(-0.05)
    assert not parse_artefacts([])
    for bad, word in (("nope=1", "unknown artefact"), ("gyro_delay=20kg", "unit"), ("gyro_delay", "NAME=VALUE"),
                      ("clump=2.5", "whole number"), ("calibrate=7", "6 or 12"), ("tremor=1..0.3mm", "LO <= HI"),
                      ("accel_lowpass=0", "> 0"), ("gyro_delay=nanms", "cannot read")):
        with pytest.raises(ValueError, match=word):
            parse_artefacts([bad])
    assert all(k.doc and k.unit is not None for k in ARTEFACTS.values())


@pytest.mark.slow
def test_artefact_study_goes_through_the_reader_and_reports_refusals():
    """Clumped stamps reach the reader as a phyphox export: whatever it does with them (refuse as a
    gap, or re-time) is what the study counts; the same boxes without artefacts all measure."""
    from phonenav.artefacts import parse_artefacts

    cfg = acc.StudyConfig(n_runs=1, seed=3, size_range=(0.2, 0.4), motion=FAST)
    clean = acc.run_study(cfg, workers=1)
    assert clean.summary()["n_refused"] == 0 and clean.ok.all()
    clumped = acc.run_study(dataclasses.replace(cfg, artefacts=parse_artefacts(["clump=5"])), workers=1)
    s = clumped.summary()
    assert s["n_measured"] + s["n_failed"] == 1
    for r in clumped.runs:
        if r["refused"]:
            assert "RecordingError" in r["error"]
    # the same boxes: identical sizes, and the artefacts appear in the JSON config
    assert [r["size"] for r in clumped.runs] == [r["size"] for r in clean.runs]
    assert clumped.to_json_dict()["config"]["artefacts"]["clump"] == 5


def test_cli_accuracy_artefact_option(capsys):
    from phonenav.cli.main import main

    assert main(["accuracy", "--runs", "1", "--workers", "1", "--no-progress", "--move-time", "1.0", "1.5",
                 "--rest-time", "1.4", "2.0", "--artefact", "tremor=0.3..1mm", "--artefact", "drift=1mm"]) == 0
    out = capsys.readouterr().out
    assert "artefacts tremor=0.0003..0.001 m drift=0.001 m" in out and "1 runs" in out
    assert main(["accuracy", "--runs", "1", "--artefact", "gyro_delay=1parsec"]) == 2
    assert "gyro_delay" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.statistical
def test_clumped_stamps_measure_like_the_unclumped_recording():
    """The same boxes, sensor values identical, once with clumped stamps. Re-timed from the
    clumps' earliest stamps they measure like the clean recordings, judged per side (paired):
    the rms of the clumped-minus-clean side errors over the rms of the clean ones is 0.27 on these
    6 boxes (18 sides), bootstrap sd over the boxes 0.034; the band is +-4 sd, 0.13-0.41. Below it
    the clumps did nothing (the artefact was not applied), above it the re-timing fails (the old
    least-squares clock through all stamps: ~2x the clean median). The median ratio of the two
    (0.93 here) has a bootstrap sd of 0.20 over 6 boxes: too wide to judge; over 100 boxes
    (``phonenav accuracy --runs 100 --size-range 0.1 0.6 --seed 0 --artefact clump=5``) the
    clumped median is 1.04 mm (clean 0.965 mm)."""
    from phonenav.artefacts import parse_artefacts

    cfg = acc.StudyConfig(n_runs=6, seed=0, size_range=(0.1, 0.6), motion=FAST)
    clean = acc.run_study(cfg, workers=2)
    clumped = acc.run_study(dataclasses.replace(cfg, artefacts=parse_artefacts(["clump=5"])), workers=2)
    assert clumped.summary()["n_measured"] == clean.summary()["n_measured"] == 6
    e_clean = clean.errors("sides")
    d = clumped.errors("sides") - e_clean
    ratio = float(np.sqrt(np.mean(d**2)) / np.sqrt(np.mean(e_clean**2)))
    assert 0.13 < ratio < 0.41, ratio
