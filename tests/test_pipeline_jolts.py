"""A jolt while the phone lies on a corner (a tap on the screen to start or stop the logger)
splits that rest in two; the pipeline must use it as one corner, not refuse the recording."""

from types import SimpleNamespace

import numpy as np
import pytest

from phonenav.imu import preset, simulate_imu
from phonenav.motion import realistic
from phonenav.pipeline import JOLT_MAX_S, group_jolts, measure_imu
from phonenav.recording import ImuData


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
    return motion, prof, imu, measure_imu(imu, "rectangle", prof)


@pytest.mark.parametrize("where", ["start", "end"])
def test_tap_on_a_corner_is_one_corner(run, where):
    motion, prof, imu, clean = run
    t_tap = 0.9 if where == "start" else motion.rests[-1][1] - 1.2
    m = measure_imu(with_tap(imu, t_tap), "rectangle", prof)
    assert len(m.details["rest_list"]) == 6  # the detector sees the split rest ...
    assert m.n_rests == 5  # ... the measurement uses five corners
    # the knock costs a little of the rest's information, far less than the reported uncertainty
    assert np.all(np.abs(np.array(m.sides) - clean.sides) < 0.3 * np.array(clean.sides_sigma))
    assert any("jolt" in w for w in m.warnings)
    assert not any("moved the phone" in w for w in m.warnings)
