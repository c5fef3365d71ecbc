"""Time stamps as real apps write them (issue 10, reader part): clumps re-timed from the sample count,
short drop-outs bridged and listed on ImuData.bridged, duplicate rows dropped, longer gaps refused with
a remedy that works."""

from __future__ import annotations

import numpy as np
import pytest

from phonenav.data import RecordingError
from phonenav.io import read_recording
from phonenav.io.timing import bridge, retime_clumps

HEADER = ("Time (s),Accelerometer X (m/s^2),Accelerometer Y (m/s^2),Accelerometer Z (m/s^2),"
          "Gyroscope X (rad/s),Gyroscope Y (rad/s),Gyroscope Z (rad/s)")
RATE = 400.0


def moving(n=4000, rate=RATE):
    """(N, 7) rows with smooth, known signals: f_z = 9.81 + 0.5 sin(2 pi 0.7 t), w_x = 0.3 sin(2 pi 0.5 t)."""
    t = np.arange(n) / rate
    a = np.column_stack([0.1 * np.cos(2 * np.pi * 0.3 * t), np.zeros(n), 9.81 + 0.5 * np.sin(2 * np.pi * 0.7 * t)])
    w = np.column_stack([0.3 * np.sin(2 * np.pi * 0.5 * t), 0.01 * np.ones(n), np.zeros(n)])
    return np.column_stack([t, a, w])


def write(path, rows):
    path.write_text(HEADER + "\n" + "\n".join(",".join(f"{v:.12g}" for v in r) for r in rows) + "\n")
    return path


def clump(t, size=5, step=1e-4):
    """Arrival-time stamps: each batch of ``size`` samples stamped ``step`` apart after its last sample."""
    out = t.copy()
    for k in range(0, t.size, size):
        last = min(k + size, t.size) - 1
        out[k:last + 1] = t[last] + step * np.arange(last + 1 - k)
    return out


def test_clumped_stamps_retimed_on_a_uniform_clock(tmp_path):
    rows = moving()
    true_t = rows[:, 0].copy()
    rows[:, 0] = clump(true_t)
    d = read_recording(write(tmp_path / "clumps.csv", rows))
    assert d.has_notice("timestamps-clumped") and not d.bridged
    assert len(d) == len(rows)
    np.testing.assert_allclose(np.diff(d.t), 1 / RATE, rtol=1e-5)
    # each clump's earliest stamp is its last sample's instant: the re-timed clock is the true one
    np.testing.assert_allclose(d.t, true_t, atol=1e-6)
    np.testing.assert_allclose(d.accel, rows[:, 1:4], atol=1e-9)


@pytest.mark.parametrize("size,rate", [(6, 100.0), (10, 50.0)])
def test_long_clumps_at_a_low_rate_are_retimed(tmp_path, size, rate):
    """A clump of 10 samples at 50 Hz spans 180 ms: the re-timing moves its first sample that far."""
    rows = moving(1500, rate)
    true_t = rows[:, 0].copy()
    rows[:, 0] = clump(true_t, size)
    d = read_recording(write(tmp_path / "clumps.csv", rows))
    assert d.has_notice("timestamps-clumped") and not d.bridged
    np.testing.assert_allclose(d.t, true_t, atol=1e-5)  # the first clump's head runs back at the fitted period


def test_clumps_measure_like_the_unclumped_recording(tmp_path):
    rows = moving()
    ref = read_recording(write(tmp_path / "ref.csv", rows))
    rows[:, 0] = clump(rows[:, 0])
    d = read_recording(write(tmp_path / "clumps.csv", rows))
    assert d.duration == pytest.approx(ref.duration, abs=1e-4)
    np.testing.assert_allclose(d.gyro, ref.gyro)


def test_retimed_stamps_follow_a_wandering_sensor_clock():
    """Simulated clocks wander (5 % interval jitter accumulates to ~10 ms rms over the run): the
    re-timed stamps of each stream stay within ~1 ms of the true sample instants (interpolation
    between clump anchors 5 samples apart: rms ~ 0.05 T sqrt(5) / 2 ~ 0.5 ms at 100 Hz), where a
    uniform clock fitted through all stamps is 20 ms late on average and several ms off in rms."""
    from phonenav.accuracy.study import StudyConfig, build_run
    from phonenav.artefacts import parse_artefacts
    from phonenav.imu import simulate

    art = parse_artefacts(["clump=5"])
    cfg = StudyConfig(size_range=(0.1, 0.6), seed=0, artefacts=art)
    size, mot, rng = build_run(cfg, 0)
    sim = simulate(mot, art.sensor(cfg.profile), rng, artefacts=art.stream())
    s, tr = sim.truth.streams, sim.truth
    for name, t, true in (("accelerometer", s.t_accel, tr.t_accel_true), ("gyroscope", s.t_gyro, tr.t_gyro_true)):
        out, note = retime_clumps(t, "x", name)
        assert note is not None and note.code == "timestamps-clumped"
        err = out - true
        assert np.sqrt(np.mean(err ** 2)) < 1e-3 and np.abs(err).max() < 5e-3 and abs(err.mean()) < 2e-4
        k = np.arange(t.size)
        uniform = np.polyval(np.polyfit(k, t, 1), k) - true  # the least-squares line through all stamps
        assert uniform.std() > 3 * err.std()


def test_retime_leaves_uniform_stamps_alone():
    t = np.arange(1000) / 100.0 + 0.001 * np.random.default_rng(1).standard_normal(1000) * 0.01
    out, note = retime_clumps(t, "x", "accelerometer")
    assert note is None and out is t


def test_short_dropout_bridged_and_listed(tmp_path):
    rows = moving()
    cut = np.s_[2000:2007]  # 7 samples = 17.5 ms missing
    kept = np.delete(rows, cut, axis=0)
    d = read_recording(write(tmp_path / "drop.csv", kept))
    assert d.has_notice("gap-bridged")
    msg = next(n.message for n in d.notices if n.code == "gap-bridged")
    assert "4.997 s (20 ms)" in msg  # from the last sample before (4.9975 s) to the first after: 8 intervals
    assert d.bridged == [(pytest.approx(rows[1999, 0]), pytest.approx(rows[2007, 0]))]
    assert len(d) == len(rows)
    np.testing.assert_allclose(d.t, rows[:, 0], atol=1e-9)
    # linear interpolation across 20 ms of a 0.7 Hz sine: error <= (2 pi 0.7)^2 0.5 (0.02)^2 / 8
    np.testing.assert_allclose(d.accel[cut], rows[cut, 1:4], atol=(2 * np.pi * 0.7) ** 2 * 0.5 * 0.02 ** 2 / 8 + 1e-9)


def test_long_gap_refused_and_the_suggested_remedy_works(tmp_path):
    rows = moving(6000)
    kept = np.delete(rows, np.s_[2000:2200], axis=0)  # 0.5 s missing
    p = write(tmp_path / "gap.csv", kept)
    with pytest.raises(RecordingError) as ei:
        read_recording(p)
    msg = str(ei.value)
    assert "gap of 0.50" in msg and "--gaps longest" in msg and "\n" not in msg
    d = read_recording(p, gaps="longest")
    assert d.has_notice("gaps-longest-piece")
    assert d.t[0] == pytest.approx(rows[2200, 0]) and d.t[-1] == pytest.approx(rows[-1, 0])


def test_gaps_longest_through_the_cli(tmp_path, capsys):
    from phonenav.cli.main import main

    rows = moving(24000)
    rng = np.random.default_rng(5)
    rows[:, 1:4] = [0.0, 0.0, 9.81] + 0.01 * rng.standard_normal((len(rows), 3))  # a still, noisy phone
    rows[:, 4:7] = 0.001 * rng.standard_normal((len(rows), 3))
    p = write(tmp_path / "gap.csv", np.delete(rows, np.s_[2000:2200], axis=0))
    assert main(["characterize", str(p)]) == 2
    err = capsys.readouterr().err
    assert "--gaps longest" in err
    rc = main(["characterize", str(p), "--gaps", "longest"])
    err = capsys.readouterr().err
    assert "gap of" not in err and "--gaps" not in err, (rc, err)


def test_bridge_limit_is_an_option(tmp_path):
    rows = moving()
    p = write(tmp_path / "drop.csv", np.delete(rows, np.s_[2000:2007], axis=0))
    with pytest.raises(RecordingError, match="gap of 0.020 s"):
        read_recording(p, bridge_gap_s=0.0)
    assert read_recording(p, bridge_gap_s=0.05).bridged


def test_duplicate_rows_dropped_with_one_notice(tmp_path):
    rows = moving(1000)
    dup = np.insert(rows, [100, 500, 500], rows[[100, 500, 500]], axis=0)
    d = read_recording(write(tmp_path / "dup.csv", dup))
    notes = [n for n in d.notices if n.code == "duplicate-rows"]
    assert len(notes) == 1 and "3 exact duplicate" in notes[0].message
    np.testing.assert_array_equal(d.t, rows[:, 0])


def test_bridge_inserts_at_the_median_interval():
    t = np.array([0.0, 0.1, 0.2, 0.6, 0.7])
    x = np.column_stack([t, 2 * t, -t])
    tb, xb = bridge(t, x, np.array([2]))
    np.testing.assert_allclose(tb, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    np.testing.assert_allclose(xb[:, 1], 2 * tb)


def test_xio_walk_reads_with_its_duplicates_and_dropout():
    import os

    path = "/work/shared/data/xio-long-walk/long_walk.csv"
    if not os.path.exists(path):
        pytest.skip("x-io walk not available")
    d = read_recording(path)
    assert d.has_notice("duplicate-rows") and d.has_notice("gap-bridged")
    assert len(d.bridged) == 1 and 0.015 < d.bridged[0][1] - d.bridged[0][0] < 0.02
    assert d.duration > 70


def test_clumps_with_a_dropout_retimed_per_piece_and_bridged(tmp_path):
    rows = moving(6000)
    true_t = rows[:, 0].copy()
    rows[:, 0] = clump(true_t)
    kept = np.delete(rows, np.s_[3000:3010], axis=0)  # two whole clumps (25 ms) lost
    d = read_recording(write(tmp_path / "clumps_drop.csv", kept))
    assert d.has_notice("timestamps-clumped") and d.has_notice("gap-bridged")
    assert len(d.bridged) == 1 and d.bridged[0][1] - d.bridged[0][0] == pytest.approx(11 / RATE, abs=1e-4)
    np.testing.assert_allclose(np.diff(d.t), 1 / RATE, rtol=1e-3)
    assert len(d) == len(rows)


def test_simulated_clumps_and_dropouts_read_back(tmp_path):
    """The simulator's clump and drop-out artefacts, written as a Sensor Logger export, read back on a
    uniform clock at the profile's rate with the drop-outs bridged."""
    from phonenav.cli.main import main

    out = tmp_path / "art.zip"
    assert main(["simulate", str(out), "--format", "sensorlogger", "--artefact", "clump=5",
                 "--artefact", "dropout=7", "--seed", "2"]) == 0
    d = read_recording(out)
    assert d.has_notice("timestamps-clumped") and d.bridged
    assert d.rate_hz == pytest.approx(100.0, rel=0.01)
    assert all(b - a < 0.3 for a, b in d.bridged)  # each stream's gaps <= 0.2 s; the two streams' merged


def test_irregular_stamps_refused_not_bridged_everywhere(tmp_path):
    rows = moving(4000)
    rng = np.random.default_rng(9)
    rows[:, 0] = np.cumsum(np.where(rng.random(4000) < 0.1, 0.02, 0.0005))  # every 10th step 40x the usual
    with pytest.raises(RecordingError, match="irregular"):
        read_recording(write(tmp_path / "irregular.csv", rows))
