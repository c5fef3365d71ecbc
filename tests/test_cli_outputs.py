"""`track` and `record` never write over what they read or save (issue 11, section 1)."""

import zipfile

import numpy as np

from phonenav.cli.main import main

HEADER = "Time (s),Acceleration x (m/s^2),Acceleration y (m/s^2),Acceleration z (m/s^2)," \
         "Gyroscope x (rad/s),Gyroscope y (rad/s),Gyroscope z (rad/s)"


def _still_csv(n=400):
    rng = np.random.default_rng(0)
    rows = np.column_stack([np.arange(n) / 100.0, [0.0, 0.0, 9.81] + 0.01 * rng.standard_normal((n, 3)),
                            0.001 * rng.standard_normal((n, 3))])
    return HEADER + "\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"


def _refused(argv, capsys, match):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err and match in err, err
    return err


def test_track_outputs_onto_or_inside_the_recording_are_refused(tmp_path, capsys):
    z = tmp_path / "walk.zip"
    with zipfile.ZipFile(z, "w") as f:
        f.writestr("walk.csv", _still_csv())
    before = z.read_bytes()
    _refused(["track", str(z), "--mount", "foot", "--csv", str(z)], capsys, "overwrite the input")
    _refused(["track", str(z), "--mount", "foot", "--json", str(z / "out.json")], capsys, "inside the input")
    _refused(["track", str(z), "--mount", "foot", "--report", str(tmp_path)], capsys, "folder holding the input")
    assert z.read_bytes() == before
    d = tmp_path / "walk"
    d.mkdir()
    (d / "Accelerometer.csv").write_text("x")
    _refused(["track", str(d), "--mount", "foot", "--csv", str(d / "Accelerometer.csv")], capsys, "inside the input")
    assert (d / "Accelerometer.csv").read_text() == "x"


def test_track_report_onto_an_existing_file_is_refused(tmp_path, capsys):
    rec = tmp_path / "walk.csv"
    rec.write_text(_still_csv())
    other = tmp_path / "notes.txt"
    other.write_text("mine")
    _refused(["track", str(rec), "--mount", "foot", "--report", str(other)], capsys, "must be a folder")
    assert other.read_text() == "mine"


def test_record_json_onto_the_recording_it_saves_is_refused(tmp_path, capsys):
    out = tmp_path / "new.zip"
    _refused(["record", "--phyphox", "127.0.0.1:9", "--out", str(out), "--json", str(out)], capsys,
             "where the recording goes")
    assert not out.exists()
