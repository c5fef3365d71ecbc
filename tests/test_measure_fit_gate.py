"""A fit far outside its own model is no measurement: ``reliable: false`` with the reason first, for
any shape and degrees of freedom (the limit is the chi2(dof) quantile of a 5-sigma event); it does
not fire on honest hand-held runs (dev seeds and dev motion styles); a path leg whose track goes
out beyond its end and back says so."""

import numpy as np
import pytest
from scipy import stats

from phonenav.cli.main import main
from phonenav.gates import fit_gate
from phonenav.imu import preset, simulate_imu
from phonenav.io import write_recording
from phonenav.measure import MeasureConfig, measure
from phonenav.motion import realistic, scenario
from phonenav.shapes import get_shape

PROF = preset("smartphone")


def _measure_path_run(points, shape, seed, tmp_path, capsys):
    motion = realistic("path", rng=np.random.default_rng(seed), points=points)
    rec = tmp_path / "rec.zip"
    write_recording(rec, simulate_imu(motion, PROF, np.random.default_rng(seed + 1)), "phyphox")
    js = tmp_path / "m.json"
    assert main(["measure", str(rec), "--shape", shape, "--json", str(js)]) == 0
    out = capsys.readouterr().out
    import json

    return json.load(open(js)), out


def test_a_rectangle_with_corner_d_skipped_is_not_a_measurement(tmp_path, capsys):
    """A, B, C, then a rest in the middle instead of D, then A: five rests, so the count passes."""
    d, out = _measure_path_run([[0, 0], [0.4, 0], [0.4, 0.3], [0.2, 0.15], [0, 0]], "rectangle", 3, tmp_path, capsys)
    assert d["reliable"] is False and "fit-far-outside-model" in [w["code"] for w in d["warnings"]]
    assert out.startswith("NOT A RELIABLE MEASUREMENT: the corners are not those of a rectangle")
    assert "chi2 = " in out and "7 degrees of freedom" in out


def test_a_box_measured_with_vertical_moves_only_is_not_a_measurement(tmp_path, capsys):
    pts = [[0, 0, 0], [0, 0, 0.2], [0, 0, 0], [0, 0, 0.2], [0, 0, 0], [0, 0, -0.2]]
    d, out = _measure_path_run(pts, "box", 3, tmp_path, capsys)
    assert d["reliable"] is False and out.startswith("NOT A RELIABLE MEASUREMENT")
    assert "fit-far-outside-model" in [w["code"] for w in d["warnings"]]


@pytest.mark.parametrize("shape, dof", [("rectangle", 7), ("box", 9), ("rectangle", 200)])
def test_the_limit_is_the_5_sigma_quantile_for_any_dof(shape, dof):
    """Just inside the limit: no notice; just outside: unreliable. The limit moves with dof."""
    from types import SimpleNamespace

    sh, cfg = get_shape(shape), MeasureConfig(shape=shape)
    limit = stats.chi2.isf(5.7e-7, dof)
    assert fit_gate(sh, cfg, SimpleNamespace(chi2=0.999 * limit, dof=dof)) == []
    [n] = fit_gate(sh, cfg, SimpleNamespace(chi2=1.001 * limit, dof=dof))
    assert n.code == "fit-far-outside-model" and n.severity == "unreliable"
    assert fit_gate(sh, cfg, SimpleNamespace(chi2=None, dof=None)) == []  # a path or polygon has no fit model


def test_honest_hand_held_runs_raise_no_alarm():
    """Dev seeds (< 1000), dev motion (the realistic wobble), sizes 0.1-0.6 m: no fit gate, all reliable."""
    rng = np.random.default_rng(0)
    for k in range(6):
        size = rng.uniform(0.1, 0.6, 3)
        motion = realistic("box", size, np.random.default_rng(100 + k))
        m = measure(simulate_imu(motion, PROF, np.random.default_rng(200 + k)), "box")
        assert "fit-far-outside-model" not in m.codes and m.reliable, (k, m.chi2, m.codes)


def test_a_path_leg_out_and_back_says_so():
    """The phone goes 0.36 m out along the leg and comes back to 22 mm from A: the leg is the
    22 mm between the rests, and the notice says the track went beyond its end."""
    motion = scenario([[0, 0, 0], [0.022, 0, 0]], 3.0, 2.0, bulge=[0.34, 0.0, 0.0])
    m = measure(simulate_imu(motion, PROF, np.random.default_rng(7)), "path")
    [n] = [n for n in m.warnings if n.code == "path-bends"]
    assert "beyond an end of the straight line" in n.message and m.sides[0] == pytest.approx(0.022, abs=0.005)
    straight = measure(simulate_imu(scenario([[0, 0, 0], [0.3, 0, 0]], 2.0, 2.0), PROF,
                                    np.random.default_rng(7)), "path")
    assert "path-bends" not in straight.codes
