"""Boxes measured with the phone held by hand on each corner (issue 10): 0.3-1 mm tremor at
5-10 Hz and a 1 mm slow drift per rest (the simulator's :class:`phonenav.motion.RestTremor`).

The rest's ZUPTs measure the tremor velocity from the accelerometer (``v = R_nb u``) instead of
allowing it as white noise, so a hand-held rest tells the filter about tilt and accelerometer bias
almost as much as a still one; the first rest levels on the specific force minus the tremor's mean
acceleration."""

import numpy as np
import pytest

from phonenav.accuracy.study import StudyConfig, build_run, simulate_run
from phonenav.artefacts import parse_artefacts
from phonenav.imu import simulate
from phonenav.rests import find_rests

CONFIG = StudyConfig(shape="box", size_range=(0.1, 0.6), seed=11,
                     artefacts=parse_artefacts(["tremor=0.3..1mm", "drift=1mm"]))
SIDES = ("length", "width", "height")


def test_tremor_velocity_reference_is_the_phones_velocity():
    """Per detected hand-held rest, ``u`` (body frame) against the true body-frame velocity: the
    residual rms is < 12 % of the tremor's (a rectangle-rule integral lagging half a sample left
    ~25 %), and its mean per axis within 4 of the stated mean-velocity sigmas."""
    n = 0
    for i in range(2):
        _, mot, rng = build_run(CONFIG, i)
        sim = simulate(mot, CONFIG.artefacts.sensor(CONFIG.profile), rng, artefacts=CONFIG.artefacts.stream())
        r = find_rests(sim.imu, profile=CONFIG.sensor_for_filter, n_expected=6, exact=True)
        tr = mot.sample(sim.imu.t)
        for z, ref in zip(r.zupt_rests, r.zupt_velocity):
            assert ref is not None
            u, s = ref
            vb = np.einsum("kji,kj->ki", tr.R[z.i_start:z.i_end], tr.v[z.i_start:z.i_end])
            d = vb - u
            assert np.sqrt((d**2).mean()) < 0.12 * np.sqrt((vb**2).mean()), i
            assert np.all(np.abs(d.mean(axis=0)) < 4.0 * s), i
            assert 1e-4 < s < 5e-3
            n += 1
    assert n == 12


@pytest.mark.slow
@pytest.mark.statistical
def test_hand_held_boxes_measure_to_a_few_mm_with_honest_sigmas():
    """Eight seeded hand-held boxes through detection and ``measure``: median |side error| <= 3 mm
    (1.14 mm measured) and the sigmas judged both ways on the 24 sides: >= 85 % within 2 sigma, and
    median |e|/sigma within 0.674 +- 3 x 0.16 (an honest Gaussian's median and the sd of a median
    of 24, 1/(2 f(0.674) sqrt(24))). Measured: 100 % within 1 sigma, median 0.37: on hand-held
    boxes the sigmas are ~1.8x too large, inside what 24 sides can resolve at 3 sd."""
    err, z = [], []
    for i in range(8):
        rec = simulate_run(CONFIG, i)
        assert rec["ok"], rec["error"]
        for q in SIDES:
            e = rec["value"][q] - rec["truth"][q]
            err.append(abs(e))
            z.append(abs(e) / rec["sigma"][q])
    err, z = np.array(err), np.array(z)
    assert np.median(err) <= 3.0e-3, np.median(err)
    assert np.mean(z <= 2.0) >= 0.85, np.mean(z <= 2.0)
    assert 0.19 <= np.median(z) <= 1.16, np.median(z)
