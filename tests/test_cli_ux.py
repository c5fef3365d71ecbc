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


def test_record_takes_measures_options(tmp_path, capsys):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from phyphox_fakeserver import FakePhone, FakePhyphoxServer, simulated_box

    from phonenav.cli.measure import add_measure_options

    # one definition: record's measurement options are measure's, with the same defaults
    import argparse

    ref = argparse.ArgumentParser()
    add_measure_options(ref)
    names = {a.dest: a.default for a in ref._actions if a.dest != "help"}
    for cmd in (["record", "--phyphox", "h:1"], ["measure", "x.zip"]):
        got = vars(build_parser(cmd).parse_args(cmd))
        assert {k: got[k] for k in names} == names
    streams, _ = simulated_box(seed=4)
    out, js, rep = tmp_path / "rec.zip", tmp_path / "live.json", tmp_path / "rep"
    with FakePhyphoxServer(FakePhone(streams, step_s=0.2)) as srv:
        code = main(["record", "--phyphox", srv.address, "--out", str(out), "--poll", "0", "--timeout", "0.3",
                     "--give-up", "10", "--shape", "box", "--json", str(js), "--report", str(rep),
                     "--lever-arm", "0.03", "0.05", "0", "--placement-sigma", "0.002", "--g", "9.81"])
    text = capsys.readouterr().out
    assert code == 0 and (rep / "index.html").stat().st_size > 1000 and f"wrote {rep / 'index.html'}" in text
    live = json.loads(js.read_text())
    opts = live["metadata"]["options"]
    assert opts["lever_arm"] == [0.03, 0.05, 0.0] and opts["placement_sigma"] == 0.002 and opts["g"] == 9.81
    assert main(["measure", str(out), "--shape", "box", "--json", str(tmp_path / "off.json"),
                 "--lever-arm", "0.03", "0.05", "0", "--placement-sigma", "0.002", "--g", "9.81"]) == 0
    off = json.loads((tmp_path / "off.json").read_text())
    assert live["length_sigma_m"] == off["length_sigma_m"] and live["corners_m"] == off["corners_m"]
    # a bad option is refused before the phone is contacted
    assert main(["record", "--phyphox", "127.0.0.1:9", "--out", str(tmp_path / "r2.zip"), "--placement-sigma", "-1"]) == 2
    assert "placement" in capsys.readouterr().err


def test_characterize_report_has_an_index_page(tmp_path, capsys):
    still = tmp_path / "still.zip"
    assert main(["simulate", "--still", "2", "--seed", "1", str(still)]) == 0
    rep = tmp_path / "rep"
    assert main(["characterize", str(still), "--report", str(rep), "--json", str(tmp_path / "c.json")]) == 0
    assert f"{rep / 'index.html'}" in capsys.readouterr().out
    page = (rep / "index.html").read_text()
    d = json.loads((tmp_path / "c.json").read_text())
    # the page shows the numbers of the JSON (in datasheet units), every figure written and the notices
    nd = d["accel_noise_density_mps2_rthz"][0] / 9.80665 * 1e6
    assert f"<td>{nd:.4g}</td>" in page
    for png in rep.glob("*.png"):
        assert f'src="{png.name}"' in page
    for w in d["warnings"]:
        assert f"<code>{w['code']}</code>" in page


def test_a_signal_inside_an_extension_import_ends_as_the_signal(monkeypatch, capsys):
    from phonenav.cli import main as cli_main

    def broken(args):
        try:
            raise cli_main.Terminated()
        except KeyboardInterrupt:
            raise ImportError("initialization failed")  # what a pybind11 module says when a signal cuts its init

    monkeypatch.setattr(cli_main, "_main", lambda argv: broken(None))
    assert cli_main.main(["measure", "x.zip"]) == 143
    assert capsys.readouterr().err.strip() == "phonenav: terminated"

    def other(argv):
        raise ImportError("no module named nothing")

    monkeypatch.setattr(cli_main, "_main", other)
    with pytest.raises(ImportError):
        cli_main.main(["measure", "x.zip"])
