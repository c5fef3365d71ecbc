"""The public API in ``phonenav/__init__.py``: every promised name, and the README's one call
``phonenav.measure("box.zip", shape="box").summary()`` on a simulated phyphox export."""

import json

import numpy as np
import pytest

import phonenav
from phonenav.cli.main import main

PUBLIC = ("read_recording", "ImuData", "SensorProfile", "preset", "simulate", "detect_rests", "run_filter",
          "measure", "MeasureConfig", "MeasureResult", "characterize", "calibrate", "StudyConfig", "run_study", "track", "TrackResult")


def test_public_names_are_the_functions_even_after_their_modules_load():
    import phonenav.characterize  # noqa: F401  (a submodule import must not replace the function)
    import phonenav.measure  # noqa: F401

    for name in PUBLIC:
        assert name in phonenav.__all__ and getattr(phonenav, name) is not None, name
    assert callable(phonenav.measure) and phonenav.measure.__module__ == "phonenav.measure"
    assert callable(phonenav.characterize) and phonenav.characterize.__module__ == "phonenav.api"
    with pytest.raises(AttributeError):
        phonenav.no_such_name  # noqa: B018


def test_measure_a_file_in_one_call(tmp_path, capsys):
    rec = str(tmp_path / "box.zip")
    assert main(["simulate", "--shape", "box", "--size", "0.4", "0.3", "0.2", "--seed", "7", rec]) == 0
    truth = json.load(open(tmp_path / "box.truth.json"))
    result = phonenav.measure(rec, shape="box")
    text = result.summary()
    assert text.startswith(f"{rec}: box, 6 rests") and "volume" in text
    for q in ("length", "width", "height"):
        assert abs(getattr(result, q) - truth[f"{q}_m"]) < 4 * getattr(result, f"{q}_sigma")
    d = result.to_dict()
    assert json.loads(result.to_json()) == json.loads(json.dumps(d)) and result.to_json_dict() == d
    assert f"length {result.length * 1e3:.1f} +- {result.length_sigma * 1e3:.1f} mm" in repr(result)
    assert d["reliable"] is True and d["length_m"] == result.length and len(d["rests_s"]) == 6
    np.testing.assert_allclose(d["rests_s"], truth["rests_s"], atol=0.3)
    assert "<table>" in result._repr_html_()


def test_config_refuses_non_physical_options():
    with pytest.raises(ValueError, match="3 finite numbers"):
        phonenav.MeasureConfig(lever_arm=(float("nan"),) * 3)
    with pytest.raises(ValueError, match="within 0.5 m"):
        phonenav.MeasureConfig(lever_arm=(1e6, 0, 0))
    with pytest.raises(ValueError, match="placement sigma"):
        phonenav.MeasureConfig(placement_sigma=-0.001)
    with pytest.raises(ValueError, match="unknown shape"):
        phonenav.MeasureConfig(shape="sphere")


def test_characterize_calibrate_and_track_take_a_path(tmp_path):
    import os
    import pathlib

    import phonenav
    from phonenav.cli.main import main

    still, poses, walk = tmp_path / "still.zip", tmp_path / "poses.zip", tmp_path / "walk.csv"
    assert main(["simulate", "--still", "2", str(still)]) == 0
    assert main(["simulate", "--poses", "12", str(poses)]) == 0
    assert main(["simulate", "--walk", "6", str(walk)]) == 0
    c = phonenav.characterize(os.fsencode(still))  # bytes
    assert isinstance(c, phonenav.Characterization) and c.gyro_kind in ("raw", None)
    d = c.to_dict()
    assert json.loads(c.to_json()) == json.loads(json.dumps(d)) and c.to_json_dict() == d
    assert "accel_noise_density_mps2_rthz" in repr(c) or "accel_bias_mps2" in repr(c)
    cal = phonenav.calibrate(pathlib.Path(poses))  # PathLike
    assert isinstance(cal, phonenav.Calibration) and cal.n_poses == 12
    assert cal.to_dict()["n_poses"] == 12 and "n_poses=12" in repr(cal)
    t = phonenav.track(str(walk), mount="foot")
    truth = json.load(open(tmp_path / "walk.truth.json"))
    assert isinstance(t, phonenav.TrackResult)
    assert abs(t.distance_m - truth["distance_m"]) < 0.05 * truth["distance_m"]
    assert f"distance_m={t.distance_m:.4g}" in repr(t) and t.to_dict()["distance_m"] == t.distance_m
    import phonenav.track  # noqa: F401  (the submodule import must not replace the function)

    assert callable(phonenav.track) and phonenav.track.__module__ == "phonenav.api"
    for name in ("find_rests", "RestResult", "FilterConfig", "Solution", "TrackConfig"):
        assert getattr(phonenav, name).__name__ == name
