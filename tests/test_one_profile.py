"""One default profile: every command that measures uses ``uncalibrated-phone`` unless told
otherwise, and the profile is named where its numbers are printed. Each command runs on the same
simulated file and their numbers are compared."""

from __future__ import annotations

import json

import pytest

from phonenav.cli.main import build_parser, main
from phonenav.imu import DEFAULT_PROFILE


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    d = tmp_path_factory.mktemp("one-profile")
    assert main(["simulate", "--shape", "box", "--size", "0.4", "0.3", "0.2", "--seed", "5", str(d / "f.zip")]) == 0
    return d


def _validate(path, command):
    """The output at ``path`` against its JSON Schema (skipped without jsonschema)."""
    jsonschema = pytest.importorskip("jsonschema")
    from referencing import Registry, Resource

    from phonenav.provenance import schema_path

    schemas = [json.loads(open(schema_path(n)).read()) for n in ("metadata", command)]
    registry = Registry().with_resources((s["$id"], Resource.from_contents(s)) for s in schemas)
    jsonschema.Draft202012Validator(schemas[1], registry=registry).validate(json.loads(path.read_text()))


def _measure_json(d, rec, *extra):
    out = d / f"m{len(list(d.glob('m*.json')))}.json"
    assert main(["measure", str(rec), "--shape", "box", "--json", str(out), *extra]) == 0
    return json.loads(out.read_text())


def test_the_default_is_the_uncalibrated_phone():
    assert DEFAULT_PROFILE == "uncalibrated-phone"
    for argv in (["measure", "x.zip"], ["record", "--phyphox", "h:1"]):
        assert build_parser(argv).parse_args(argv).profile == DEFAULT_PROFILE
    from phonenav.measure import MeasureConfig

    assert MeasureConfig().profile == DEFAULT_PROFILE


def test_measure_and_accuracy_truth_give_the_same_numbers(box, capsys):
    m = _measure_json(box, box / "f.zip")
    out = capsys.readouterr().out
    assert out.splitlines()[0].endswith(f"6 rests, profile {DEFAULT_PROFILE}")
    assert main(["accuracy", "--truth", "0.4", "0.3", "0.2", str(box / "f.zip"), "--json", str(box / "a.json")]) == 0
    assert f"profile '{DEFAULT_PROFILE}'" in capsys.readouterr().out
    run = json.loads((box / "a.json").read_text())["accuracy"]["runs"][0]
    for q in ("length", "width", "height"):
        assert run["value"][q] == m[f"{q}_m"] and run["sigma"][q] == m[f"{q}_sigma_m"]


def test_demo_measures_as_measure_does(box, capsys):
    from phonenav.cli.demo import LEVER_ARM

    assert main(["demo", "--out", str(box / "demo")]) == 0
    printed = capsys.readouterr().out
    assert f"profile {DEFAULT_PROFILE}" in printed
    demo = json.loads((box / "demo" / "measurement.json").read_text())
    _validate(box / "demo" / "measurement.json", "measure")
    _validate(box / "demo" / "truth.json", "simulate")
    assert demo["metadata"]["command"] == "demo" and demo["metadata"]["inputs"][0]["path"].endswith("box.zip")
    m = _measure_json(box, box / "demo" / "box.zip", "--lever-arm", *map(str, LEVER_ARM))
    for q in ("length", "width", "height", "volume"):
        unit = "m3" if q == "volume" else "m"
        assert demo[f"{q}_{unit}"] == m[f"{q}_{unit}"] and demo[f"{q}_sigma_{unit}"] == m[f"{q}_sigma_{unit}"]
    capsys.readouterr()


def test_track_names_its_profile(box, capsys):
    assert main(["track", str(box / "f.zip"), "--mount", "hand", "--json", str(box / "t.json")]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    name = json.loads((box / "t.json").read_text())["profile"]
    assert first.endswith(f"profile {name}") and name
