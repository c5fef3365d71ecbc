"""Every JSON output carries the metadata block and validates against its JSON Schema
(``phonenav/data_files/schema``): real outputs of each command on small simulated recordings."""

from __future__ import annotations

import hashlib
import json

import pytest

from phonenav import provenance
from phonenav.cli.main import main

jsonschema = pytest.importorskip("jsonschema")
referencing = pytest.importorskip("referencing")


def _validator(name):
    from referencing import Registry, Resource

    schemas = {n: json.loads(open(provenance.schema_path(n)).read()) for n in ("metadata", name)}
    registry = Registry().with_resources((s["$id"], Resource.from_contents(s)) for s in schemas.values())
    cls = jsonschema.validators.validator_for(schemas[name])
    cls.check_schema(schemas[name])
    return cls(schemas[name], registry=registry)


def _check(path, command, inputs=(), outputs=()):
    d = json.loads(path.read_text())
    _validator(command).validate(d)
    meta = d["metadata"]
    assert list(d)[0] == "metadata"
    assert meta["schema_version"] == provenance.SCHEMA_VERSION
    import phonenav

    assert meta["phonenav_version"] == phonenav.__version__
    for role, f in inputs:
        ref = next(r for r in meta["inputs"] if r["role"] == role)
        assert ref["path"] == str(f) and ref["sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()
    for role, f in outputs:
        ref = next(r for r in meta["outputs"] if r["role"] == role)
        assert ref["sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()
    for k in ("json", "report", "out", "func"):
        assert k not in meta["options"]
    return d


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("schema")


def test_simulate_measure_and_accuracy_outputs_validate(work):
    rec = work / "box.zip"
    assert main(["simulate", "--shape", "box", "--seed", "4", str(rec)]) == 0
    _check(work / "box.truth.json", "simulate", outputs=[("recording", rec)])
    assert main(["measure", str(rec), "--shape", "box", "--placement-sigma", "0.001", "--json", str(work / "m.json")]) == 0
    d = _check(work / "m.json", "measure", inputs=[("recording", rec)])
    meta = d["metadata"]
    assert meta["command"] == "measure" and meta["profile"] == {"name": "uncalibrated-phone", "source": "preset", "sha256": None}
    assert meta["options"]["shape"] == "box" and meta["options"]["placement_sigma"] == 0.001
    import numpy as np

    C = np.array(d["corner_cov_m2"])
    K = d["n_rests"]
    assert C.shape == (3 * K, 3 * K) and np.allclose(C, C.T) and np.linalg.eigvalsh(C).min() > -1e-12
    # the sides' sigmas are the joint covariance pushed through the side lengths
    P = np.array(d["corners_m"])
    for k, s in enumerate(d["sides_sigma_m"][:3]):
        u = (P[k + 1] - P[k]) / np.linalg.norm(P[k + 1] - P[k])
        J = np.zeros(3 * K)
        J[3 * k:3 * k + 3], J[3 * k + 3:3 * k + 6] = -u, u
        assert np.sqrt(J @ C @ J) == pytest.approx(s, rel=0.02)
    assert main(["accuracy", "--truth", "0.4", "0.3", "0.2", str(rec), "--json", str(work / "a.json")]) == 0
    _check(work / "a.json", "accuracy", inputs=[("recording", rec)])


def test_a_profile_file_is_named_and_hashed(work, tmp_path):
    from phonenav.imu import preset
    from phonenav.io import write_profile

    prof = tmp_path / "p.json"
    write_profile(prof, preset("smartphone"))
    rec = tmp_path / "r.zip"
    assert main(["simulate", "--shape", "rectangle", "--seed", "2", "--profile", str(prof), str(rec)]) == 0
    d = _check(tmp_path / "r.truth.json", "simulate", outputs=[("recording", rec)])
    assert d["metadata"]["profile"] == {"name": "smartphone", "source": str(prof),
                                        "sha256": hashlib.sha256(prof.read_bytes()).hexdigest()}


def test_track_output_validates(work):
    rec = work / "walk.csv"
    assert main(["simulate", "--walk", "6", str(rec)]) == 0
    truth = _check(work / "walk.truth.json", "simulate", outputs=[("recording", rec)])
    assert truth["metadata"]["options"] == {"seed": 0, "walk": 6, "walk_rate": 100.0}
    assert main(["track", str(rec), "--mount", "foot", "--json", str(work / "t.json")]) == 0
    _check(work / "t.json", "track", inputs=[("recording", rec)])


def test_characterize_and_calibrate_outputs_validate(work):
    still, poses = work / "still.zip", work / "poses.zip"
    assert main(["simulate", "--still", "2", str(still)]) == 0
    assert main(["characterize", str(still), "--json", str(work / "c.json"), "--report", str(work / "crep")]) == 0
    _check(work / "c.json", "characterize", inputs=[("recording", still)])
    _check(work / "crep" / "characterization.json", "characterize", inputs=[("recording", still)])
    assert main(["simulate", "--poses", "12", str(poses)]) == 0
    assert main(["calibrate", str(poses), "--json", str(work / "cal.json")]) == 0
    _check(work / "cal.json", "calibrate", inputs=[("recording", poses)])


def test_a_folder_digest_covers_every_file(tmp_path):
    from phonenav.cli.common import file_sha256

    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.csv").write_bytes(b"1,2\n")
    (tmp_path / "a" / "y.csv").write_bytes(b"3,4\n")
    h = file_sha256(tmp_path / "a")
    want = provenance.folder_digest([("x.csv", hashlib.sha256(b"1,2\n").hexdigest()),
                                     ("y.csv", hashlib.sha256(b"3,4\n").hexdigest())])
    assert h == want
    (tmp_path / "a" / "y.csv").write_bytes(b"3,5\n")
    assert file_sha256(tmp_path / "a") != h
    assert file_sha256(tmp_path / "missing") is None


def test_the_schema_rejects_an_output_without_metadata():
    with pytest.raises(jsonschema.ValidationError):
        _validator("measure").validate({"shape": "box"})
    block = provenance.metadata("measure", options=provenance.options_dict({"x": float("nan"), "f": print, "p": (1, 2)}))
    _validator("metadata").validate(block)
    assert block["options"] == {"p": [1, 2], "x": None}
