"""Every script in examples/ runs (fast settings) and prints / returns what it promises."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_example_is_tested():
    tested = {"measure_box", "characterize_phone", "seed_experiment", "custom_trajectory",
              "platform_models", "accuracy_study"}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_measure_box(capsys):
    out = load("measure_box").main()
    assert "6 rests found" in capsys.readouterr().out
    for q in ("length", "width", "height"):
        val, sig, true = out[q]
        assert abs(val - true) < max(4 * sig, 2e-3)
        assert 1e-4 < sig < 1e-2
    val, sig, true = out["volume"]
    assert abs(val - true) / true < 0.05


def test_characterize_phone(capsys):
    out = load("characterize_phone").main(fast=True)
    assert "ug/sqrt(Hz)" in capsys.readouterr().out
    # 2 min at 100 Hz: white noise from the Allan deviation within ~10 % (gyro includes the LSB's share)
    assert out["accel_noise_density"] == pytest.approx(out["true_accel_noise_density"], rel=0.1)
    assert out["gyro_noise_density"] == pytest.approx(out["true_gyro_noise_density"], rel=0.12)
    assert out["profile"].name == "my-phone"


def test_seed_experiment(capsys):
    out = load("seed_experiment").main(fast=True)
    assert "Euler" in capsys.readouterr().out
    assert out["noise_free_high_m"] < 1e-6 < out["noise_free_euler_m"] < 0.02  # RK4 exact-ish, Euler O(dt)
    assert out["noisy_euler_m"] > 0.2  # free inertial drift of the seed's biases over 16 s
    assert max(out["zupt_corner_errors_m"]) < 5e-3  # ZUPTs: millimetres


def test_custom_trajectory(capsys):
    out = load("custom_trajectory").main(fast=True)
    assert "4 rests found (true 4)" in capsys.readouterr().out
    np.testing.assert_allclose(out["distances"], out["true_distances"], atol=3e-3)
    assert out["free_inertial_error"] > 0.1


def test_platform_models(capsys):
    out = load("platform_models").main(fast=True)
    assert "three_axis" in capsys.readouterr().out
    for name in ("one_axis", "two_axis", "three_axis"):
        actual, predicted = out[name]
        np.testing.assert_allclose(actual, out["analytic"], rtol=1e-3)
        np.testing.assert_allclose(predicted, out["analytic"], rtol=1e-5)  # linear: exact to O(dth^2)


def test_accuracy_study(capsys):
    out = load("accuracy_study").main(fast=True)
    text = capsys.readouterr().out
    assert "all sides" in text and "error budget" in text
    assert out["summary"]["n_runs"] == 8 and out["summary"]["n_failed"] == 0
    assert out["summary"]["stats"]["sides"]["rms"] < 5e-3
    assert set(out["dominant"].values()) <= {"white_noise", "bias", "scale_misalignment"}
