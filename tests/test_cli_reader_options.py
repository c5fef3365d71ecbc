"""``measure`` passes the reader's options through: a headerless plain CSV in g and deg/s,
described only by --columns and --units, measures the same as the original recording."""

import json

import numpy as np

from phonenav.cli.main import main
from phonenav.io import read_recording


def test_plain_csv_with_columns_and_units_matches_original(tmp_path, capsys):
    rec = str(tmp_path / "box.zip")
    assert main(["simulate", "--shape", "rectangle", "--size", "0.3", "0.2", "0.1", "--seed", "3", rec]) == 0
    imu = read_recording(rec)
    plain = tmp_path / "plain.csv"
    cols = np.column_stack([imu.t * 1e3, imu.gyro[:, ::-1] * 180 / np.pi, imu.accel / 9.80665])
    np.savetxt(plain, cols, delimiter=",", fmt="%.12g")
    capsys.readouterr()

    ref_json, plain_json = tmp_path / "ref.json", tmp_path / "plain.json"
    assert main(["measure", rec, "--json", str(ref_json)]) == 0
    assert main(["measure", str(plain), "--columns", "t,gz,gy,gx,ax,ay,az",
                 "--units", "accel=g,gyro=deg/s,time=ms", "--json", str(plain_json)]) == 0
    ref, got = json.load(open(ref_json)), json.load(open(plain_json))
    np.testing.assert_allclose(got["sides_m"], ref["sides_m"], atol=2e-4)
    assert abs(got["area_m2"] - ref["area_m2"]) < 1e-4


def test_plain_csv_without_units_is_refused_or_warned(tmp_path, capsys):
    plain = tmp_path / "plain.csv"
    t = np.arange(500) / 100.0
    np.savetxt(plain, np.column_stack([t, np.zeros((500, 3)), np.tile([0, 0, 1.0], (500, 1))]), delimiter=",")
    code = main(["measure", str(plain), "--columns", "t,gx,gy,gz,ax,ay,az", "--units", "accel=m/s^2"])
    err = capsys.readouterr().err
    assert code == 2 and "plain.csv" in err and "Traceback" not in err


def test_version_and_help_exit_cleanly(capsys):
    import pytest

    from phonenav import __version__

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"phonenav {__version__}"
    assert main([]) == 2
    assert "measure" in capsys.readouterr().out
