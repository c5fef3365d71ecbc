"""The command line speaks one language: the profile a command writes is --profile-out (the old
--profile kept as a deprecated alias), record takes measure's options, characterize --report
writes an index.html."""

from __future__ import annotations

import json

import pytest

from phonenav.cli.main import build_parser, main


@pytest.fixture(scope="module")
def poses(tmp_path_factory):
    d = tmp_path_factory.mktemp("ux")
    assert main(["simulate", "--poses", "12", "--seed", "3", str(d / "poses.zip")]) == 0
    return d


def test_profile_out_and_its_deprecated_alias(poses, capsys):
    capsys.readouterr()
    assert main(["calibrate", str(poses / "poses.zip"), "--profile-out", str(poses / "new.json")]) == 0
    assert "deprecated" not in capsys.readouterr().err and "is now" not in capsys.readouterr().err
    assert main(["calibrate", str(poses / "poses.zip"), "--profile", str(poses / "old.json")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--profile OUT is now --profile-out OUT" in err[0]
    new, old = (json.loads((poses / n).read_text()) for n in ("new.json", "old.json"))
    assert new == old
    for cmd in ("characterize", "calibrate"):
        args = build_parser([cmd, "x.zip", "--profile", "p.json"]).parse_args([cmd, "x.zip", "--profile", "p.json"])
        assert args.profile_out == "p.json"
