"""``phonenav seed``: figures written, and the printed / saved numbers checked independently."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from phonenav.cli.main import main
from phonenav.motion import seed_square

G = 9.81


@pytest.fixture(scope="module")
def seed_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("seed")
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["seed", "--out", str(out)])
    return rc, out, buf.getvalue(), json.loads((out / "summary.json").read_text())


@pytest.mark.slow
def test_figures_exist_and_are_not_blank(seed_run):
    from matplotlib.image import imread

    rc, out, _, summary = seed_run
    assert rc == 0
    names = summary["figures"]
    assert len(names) == 13
    for k in range(1, 11):
        assert any(n.startswith(f"fig_5_{k:02d}_") for n in names)
    for k in range(1, 4):
        assert any(n.startswith(f"fig_6_{k:02d}_") for n in names)
    for n in names:
        img = imread(out / n)
        assert img.shape[0] > 250 and img.shape[1] > 300
        # something is drawn: many distinct colours, not a mostly-white page
        assert np.std(img[..., :3]) > 0.05
        assert len(np.unique(img[..., :3].reshape(-1, 3).round(2), axis=0)) > 20


def test_noise_free_errors_match_independent_computation(seed_run):
    _, _, text, summary = seed_run
    nf = summary["navigation"]["noise_free"]
    truth = seed_square().truth(100.0)
    # Euler with R = I and w = 0: v_k = Ts sum_{j<k} a_j, p_k = Ts sum_{j<k} v_j.
    Ts = 0.01
    v = np.vstack([np.zeros(3), Ts * np.cumsum(truth.a[:-1], axis=0)])
    p = np.vstack([np.zeros(3), Ts * np.cumsum(v[:-1], axis=0)])
    e = np.linalg.norm(p - truth.p, axis=1)
    assert nf["euler"]["max_position_error_m"] == pytest.approx(e.max(), rel=1e-9)
    assert nf["euler"]["max_velocity_error_m_s"] == pytest.approx(np.linalg.norm(v - truth.v, axis=1).max(), rel=1e-9)
    assert 2e-3 < e.max() < 4e-3
    assert nf["high"]["max_position_error_m"] < 1e-5
    # the printed line carries the same numbers
    m = re.search(r"euler: ([0-9.e+-]+) m max", text)
    assert float(m.group(1)) == pytest.approx(e.max(), rel=1e-3)
    m = re.search(r"high: ([0-9.e+-]+) m max", text)
    assert float(m.group(1)) < 1e-5


def test_noisy_drift_is_the_bias_not_the_integrator(seed_run):
    # seed2012 biases on every axis: b_a = 0.001962 m/s^2, b_g = 0.01443 deg/s. With R ~ I the tilt
    # S(b_g t) leaks gravity: dp = [b_g g t^3/6 + b_a t^2/2, -b_g g t^3/6 + b_a t^2/2, b_a t^2/2].
    # White noise adds ~0.08 m (1 sigma) at 16 s.
    _, _, text, summary = seed_run
    t, ba, bg = 16.0, 0.001962, np.radians(0.01443)
    expected = np.linalg.norm([bg * G * t**3 / 6 + ba * t**2 / 2, -bg * G * t**3 / 6 + ba * t**2 / 2, ba * t**2 / 2])
    runs = summary["navigation"]["runs"]
    assert len(runs) == 3
    drifts = []
    for r in runs:
        for m in ("euler", "high"):
            assert r[f"{m}_drift_m"] == pytest.approx(expected, abs=0.35)
        assert r["euler_minus_high_m"] < 0.02 * r["high_drift_m"]
        assert r["bias_drift_estimate_m"] == pytest.approx(expected, rel=1e-6)
        drifts.append(r["high_drift_m"])
        assert f"run {r['run']}: euler {r['euler_drift_m']:.4f} m, high {r['high_drift_m']:.4f} m" in text
    assert len(set(np.round(drifts, 6))) == 3  # three different noise realisations


def test_seeded_and_reproducible(tmp_path, seed_run):
    from phonenav.cli.seed import navigation_experiment

    summary, figures = navigation_experiment(seed=2012)
    assert summary["runs"] == seed_run[3]["navigation"]["runs"]
    other, _ = navigation_experiment(seed=7)
    assert other["runs"][0]["high_drift_m"] != summary["runs"][0]["high_drift_m"]
    assert [n for n, _ in figures] == seed_run[3]["figures"][:10]


def test_filter_experiment_finds_the_square(seed_run):
    """The seed's KF experiment: every rest of the square found, sides within a few mm of 0.3 m,
    and the printed lines carry the same numbers as summary.json."""
    _, _, printed, summary = seed_run
    kf = summary["filter"]
    for key in ("seed_pseudocode", "smoothed_true_rests", "smoothed_detected_rests"):
        r = kf[key]
        assert r["n_rests"] == 4
        np.testing.assert_allclose(r["sides_m"], 0.3, atol=5e-3)
        np.testing.assert_allclose(np.array(r["sides_m"]) - 0.3, r["side_errors_m"], atol=1e-15)
        assert f"RMS {r['side_rms_m'] * 1e3:.2f} mm" in printed
    truth = seed_square()
    detected = np.array(kf["smoothed_detected_rests"]["rest_times_s"])
    np.testing.assert_allclose(detected, truth.rests, atol=0.15)
