"""Snapshots of real recordings through the reader and ``track``: numbers pinned when they were
measured, so that a change of behaviour shows. Skipped when the shared recordings are absent (a
user's clone); nothing from them is in the repository.

The reader is deterministic: counts, spans, rates and means are pinned to rounding. ``track`` is
pinned where a changed stance detector, filter or reader moves it: the walked distance to 1 %,
the stances to one, the farthest point from the start to 2 %; the closure is judged against its
own sigma (its size is the error model's business, tested with the walks)."""

from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
if not DATA.exists():
    DATA = Path("/work/shared/data")

#: name: (path, read options, samples, span s, rate Hz, accel mean m/s^2, gyro mean rad/s,
#: reader notice codes, walked m, stances, farthest m)
CASES = {
    "xio-long-walk": ("xio-long-walk/long_walk.csv", {"max_gap": 0.05}, 27880, 70.73208332, 398.5461038122966,
                      [-5.772989, 4.991672, 8.854922], [0.02700952, -0.00766079, -0.014885],
                      ["duplicate-rows", "samples-missing"], 57.5636, 37, 16.421),
    "ipol-1-1-left": ("ipol-gait-s1-3/1-1_lf.txt", {}, 2919, 29.98, 100.0,
                      [7.316614, 0.361375, 9.171969], [0.12318024, 0.02727135, -0.20712496],
                      ["gap-bridged", "samples-missing"], 20.3414, 16, 10.110),
    "ipol-2-1-right": ("ipol-gait-s1-3/2-1_rf.txt", {}, 2925, 29.24, 100.0,
                       [6.620663, 0.975304, 8.723984], [-0.07688232, -0.00901371, -0.12406268],
                       [], 19.9639, 17, 10.040),
}


def _read(path, opts):
    from phonenav.io import ReadOptions, read_recording

    return read_recording(str(DATA / path), ReadOptions(**opts)) if opts else read_recording(str(DATA / path))


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_real_recording_snapshot(name):
    path, opts, n, span, rate, acc, gyr, codes, walked, stances, farthest = CASES[name]
    if not (DATA / path).exists():
        pytest.skip("shared data absent")
    from phonenav.track import track

    imu = _read(path, opts)
    assert len(imu) == n
    assert imu.t[-1] - imu.t[0] == pytest.approx(span, abs=1e-9)
    assert imu.rate_hz == pytest.approx(rate, rel=1e-9)
    assert imu.accel.mean(axis=0) == pytest.approx(acc, abs=1e-6)
    assert imu.gyro.mean(axis=0) == pytest.approx(gyr, abs=1e-8)
    assert [x.code for x in imu.notices] == codes
    res = track(imu, "foot")
    assert res.reliable
    assert res.distance_m == pytest.approx(walked, rel=0.01)
    assert abs(len(res.rests) - stances) <= 1
    assert res.farthest[1] == pytest.approx(farthest, rel=0.02)
    d = res.final_displacement
    assert np.hypot(d[0], d[1]) <= 2.0 * res.closure_sigma
