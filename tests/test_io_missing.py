"""Samples the device skipped (steps of 2-5 intervals, too short to be gaps) are reported, once."""

import numpy as np

from phonenav.io import read_recording

HEADER = "Time (s),Acceleration x (m/s^2),Acceleration y (m/s^2),Acceleration z (m/s^2)," \
         "Gyroscope x (rad/s),Gyroscope y (rad/s),Gyroscope z (rad/s)"


def _write(path, t):
    rng = np.random.default_rng(0)
    rows = np.column_stack([t, [0.0, 0.0, 9.81] + 0.01 * rng.standard_normal((t.size, 3)),
                            0.001 * rng.standard_normal((t.size, 3))])
    path.write_text(HEADER + "\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n")


def test_skipped_samples_are_counted_in_one_notice(tmp_path):
    t = np.arange(2000) / 400.0
    skip = np.r_[np.arange(101, 102), np.arange(501, 503), np.arange(1201, 1204)]  # 1, 2 and 3 samples
    p = tmp_path / "rec.csv"
    _write(p, np.delete(t, skip))
    notes = [n for n in read_recording(p).notices if n.code == "samples-missing"]
    assert len(notes) == 1 and notes[0].severity == "info"
    assert "3 step(s) of the accelerometer and gyroscope data skip 1-3 sample(s) (6 samples" in notes[0].message
    assert "longest 10.0 ms at a 2.50 ms interval" in notes[0].message


def test_uniform_or_jittered_stamps_say_nothing(tmp_path):
    rng = np.random.default_rng(1)
    t = np.cumsum(0.01 * (1 + 0.05 * rng.uniform(-1, 1, 1000)))
    p = tmp_path / "rec.csv"
    _write(p, t)
    assert "samples-missing" not in [n.code for n in read_recording(p).notices]
