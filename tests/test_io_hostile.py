"""Hostile and broken inputs (issue 11, sections 1 and 4): each is refused with one line naming the file
(exit 2 through the CLI), or read with a notice code; never a traceback. Fixtures are built here."""

from __future__ import annotations

import bz2
import json
import os
import sqlite3
import zipfile

import numpy as np
import pytest

from phonenav.cli.main import main
from phonenav.data import ImuData, RecordingError
from phonenav.imu import preset
from phonenav.io import read_profile, read_recording, write_json, write_profile, write_recording
from phonenav.io.files import MAX_RATIO
from phonenav.io.options import MAX_RATE_HZ

HEADER = ("Time (s),Accelerometer X (m/s^2),Accelerometer Y (m/s^2),Accelerometer Z (m/s^2),"
          "Gyroscope X (rad/s),Gyroscope Y (rad/s),Gyroscope Z (rad/s)")


def still(n=400, rate=100.0, seed=0):
    """(N, 7) rows of a still phone: t, f = [0, 0, 9.81] + noise, w = noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    a = np.array([0.0, 0.0, 9.81]) + 0.01 * rng.standard_normal((n, 3))
    w = 0.001 * rng.standard_normal((n, 3))
    return np.column_stack([t, a, w])


def csv_text(rows, header=HEADER, fmt="%.9g"):
    return header + "\n" + "\n".join(",".join(fmt % v for v in r) for r in rows) + "\n"


def refused(path, match, **kw):
    with pytest.raises(RecordingError) as ei:
        read_recording(path, **kw)
    msg = str(ei.value)
    assert "\n" not in msg and match.lower() in msg.lower(), msg
    return msg


def cli_refuses(argv, capsys, match):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err and match.lower() in err.lower(), err
    return err


# ----------------------------------------------------------------------------------- zip bombs


def test_zip_bomb_by_ratio_refused_before_inflating(tmp_path):
    p = tmp_path / "bomb.zip"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_BZIP2) as z:
        z.writestr("Accelerometer.csv", b"0" * (32 << 20))  # 32 MiB of one byte: ~100000:1
    info = zipfile.ZipFile(p).infolist()[0]
    assert info.file_size / info.compress_size > MAX_RATIO
    msg = refused(p, "zip bomb")
    assert "Accelerometer.csv" in msg and str(p) in msg


def test_zip_member_declared_too_large_refused(tmp_path, monkeypatch):
    import phonenav.io.files as files

    monkeypatch.setattr(files, "MAX_MEMBER_BYTES", 1 << 20)
    p = tmp_path / "big.zip"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_STORED) as z:
        z.writestr("data.csv", csv_text(still(30000)))
    refused(p, "expands to")


def test_zip_bomb_memory_stays_bounded_in_a_subprocess(tmp_path):
    """A 256 MiB deflate member (about 1 MB on disk): refused; the reading process stays under 600 MB (1 GB allowed)."""
    import subprocess
    import sys

    p = tmp_path / "bomb2.zip"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        with z.open("Gyroscope.csv", "w", force_zip64=True) as fh:
            block = b"1,2,3\n" * ((16 << 20) // 6)
            for _ in range((256 << 20) // len(block)):
                fh.write(block)
    assert p.stat().st_size < 4 << 20
    code = ("from phonenav.io import read_recording\n"
            "from phonenav.data import RecordingError\n"
            f"try:\n    read_recording({str(p)!r})\nexcept RecordingError as e:\n    print('refused', e)\n"
            "print(next(ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    lines = out.stdout.strip().splitlines()
    assert lines[0].startswith("refused") and "zip bomb" in lines[0], out.stdout + out.stderr
    assert int(lines[-1]) * 1024 < 600 << 20  # VmHWM, kB: this process's own peak


def test_two_zip_members_with_the_same_name_refused(tmp_path):
    p = tmp_path / "dup.zip"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("rec.csv", csv_text(still()))
        with pytest.warns(UserWarning):
            z.writestr("rec.csv", csv_text(still(seed=1)))
    refused(p, "two members named 'rec.csv'")


def test_corrupt_compressed_member_is_one_line(tmp_path):
    p = tmp_path / "c.zip"
    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("rec.csv", csv_text(still(2000)))
    data = bytearray(p.read_bytes())
    data[200:260] = b"\xff" * 60
    p.write_bytes(bytes(data))
    with pytest.raises(RecordingError) as ei:
        read_recording(p)
    assert "\n" not in str(ei.value) and str(p) in str(ei.value)


# ----------------------------------------------------------------------------------- rates


@pytest.mark.parametrize("rate", ["nan", "0", "-5", "1e9", "inf"])
def test_rate_option_validated(tmp_path, capsys, rate):
    p = tmp_path / "rec.csv"
    rows = still()
    p.write_text(csv_text(rows[:, [1, 2, 3, 4, 5, 6]], HEADER.split(",", 1)[1]))
    with pytest.raises(RecordingError) as ei:
        read_recording(p, rate_hz=float(rate))
    assert "sample rate" in str(ei.value) and "\n" not in str(ei.value)
    cli_refuses(["measure", str(p), "--rate", rate], capsys, "sample rate")


def test_rate_at_the_bound_reads(tmp_path):
    p = tmp_path / "norate.csv"
    p.write_text(csv_text(still()[:, 1:], HEADER.split(",", 1)[1]))
    d = read_recording(p, rate_hz=MAX_RATE_HZ)
    assert d.rate_hz == pytest.approx(MAX_RATE_HZ)


def test_profile_output_rate_bounded(tmp_path, capsys):
    prof = preset("smartphone").to_dict()
    prof["output_rate_hz"] = 1e7
    p = tmp_path / "fast.json"
    p.write_text(json.dumps(prof))
    with pytest.raises(RecordingError, match="output_rate_hz"):
        read_profile(p)
    cli_refuses(["simulate", str(tmp_path / "o.zip"), "--profile", str(p)], capsys, "output_rate_hz = 1e+07")


@pytest.mark.parametrize("field,value", [("accel_bias_tau", 1e-3), ("gyro_noise_density", 1.0),
                                         ("accel_bias_sigma", 1e300)])
def test_implausible_profile_values_refused_at_load(tmp_path, capsys, field, value):
    prof = preset("smartphone").to_dict()
    prof[field] = value
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(prof))
    with pytest.raises(RecordingError) as ei:
        read_profile(p)
    msg = str(ei.value)
    assert field in msg and f"{value:g}" in msg and "\n" not in msg
    rec = tmp_path / "rec.csv"
    rec.write_text(csv_text(still()))
    cli_refuses(["measure", str(rec), "--profile", str(p)], capsys, field)


def test_written_presets_read_back(tmp_path):
    for name in ("smartphone", "seed2012", "ideal"):
        write_profile(tmp_path / f"{name}.json", preset(name))
        assert read_profile(tmp_path / f"{name}.json").to_dict() == preset(name).to_dict()


# ----------------------------------------------------------------------------------- tracebacks -> one line


def test_sensorlogger_ns_time_resaved_as_float_uses_seconds_elapsed(tmp_path):
    d = tmp_path / "sl"
    d.mkdir()
    rows = still(300)
    ns = 1_700_000_000_000_000_000 + np.round(rows[:, 0] * 1e9).astype(np.int64)
    for name, cols in (("TotalAcceleration", rows[:, 1:4]), ("Gyroscope", rows[:, 4:7])):
        body = "\n".join(f"{float(k):.6e},{float(t) + 0.05!r},{float(c[2])!r},{float(c[1])!r},{float(c[0])!r}"
                         for k, t, c in zip(ns, rows[:, 0], cols))
        (d / f"{name}.csv").write_text("time,seconds_elapsed,z,y,x\n" + body + "\n")
    imu = read_recording(d)
    assert imu.has_notice("time-column-rounded")
    np.testing.assert_allclose(np.diff(imu.t), 0.01, atol=1e-9)
    np.testing.assert_allclose(imu.accel, rows[:, 1:4], atol=1e-12)


def test_time_column_without_precision_refused(tmp_path):
    p = tmp_path / "rounded.csv"
    rows = still(300)
    rows[:, 0] = 1.7e9 + np.floor(rows[:, 0])  # three distinct stamps in 300 rows
    p.write_text(csv_text(rows, fmt="%.6e"))
    refused(p, "lost its precision")


def test_deeply_nested_json_recording_and_profile(tmp_path, capsys):
    deep = "[" * 100_000 + "]" * 100_000
    p = tmp_path / "deep.json"
    p.write_text(deep)
    with pytest.raises(RecordingError) as ei:
        read_recording(p)
    assert "\n" not in str(ei.value)
    with pytest.raises(RecordingError, match="nested more than"):
        read_profile(p)
    deep_sl = '[{"sensor": "Gyroscope", "x": ' + "[" * 50_000 + "]" * 50_000 + "}]"
    q = tmp_path / "sl.json"
    q.write_text(deep_sl)
    refused(q, "nested more than")
    rec = tmp_path / "rec.csv"
    rec.write_text(csv_text(still()))
    cli_refuses(["measure", str(rec), "--profile", str(p)], capsys, "nested")


def test_one_huge_cell_named_with_its_line(tmp_path):
    rows = still()
    p = tmp_path / "huge.csv"
    text = csv_text(rows).splitlines()
    cells = text[101].split(",")
    cells[3] = "1e308"
    text[101] = ",".join(cells)
    p.write_text("\n".join(text) + "\n")
    msg = refused(p, "beyond any sensor's range")
    assert "line 102" in msg and "1e+308" in msg


@pytest.mark.parametrize("codec", ["utf-16", "utf-16-le", "utf-16-be", "utf-8-sig"])
def test_utf16_and_bom_files_read(tmp_path, codec):
    rows = still()
    ref = tmp_path / "ref.csv"
    ref.write_text(csv_text(rows))
    p = tmp_path / f"{codec}.csv"
    p.write_bytes(csv_text(rows).encode(codec))
    a, b = read_recording(ref), read_recording(p)
    np.testing.assert_array_equal(a.accel, b.accel)
    np.testing.assert_array_equal(a.t, b.t)


def test_json_to_dev_full_names_the_file(tmp_path):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with pytest.raises(RecordingError) as ei:
        write_json("/dev/full", {"a": 1})
    assert str(ei.value).startswith("/dev/full: cannot write") and "\n" not in str(ei.value)


def test_report_onto_an_existing_file_refused(tmp_path, capsys):
    rec = tmp_path / "rec.csv"
    rec.write_text(csv_text(still()))
    other = tmp_path / "notes.txt"
    other.write_text("keep me")
    cli_refuses(["measure", str(rec), "--report", str(other)], capsys, "must be a folder")
    assert other.read_text() == "keep me"


def test_sqlite_table_name_with_quotes(tmp_path):
    p = tmp_path / "export.sqlite"
    rows = still(200)
    ns = 1_700_000_000_000_000_000 + np.round(rows[:, 0] * 1e9).astype(np.int64)
    con = sqlite3.connect(p)
    for name, cols in (("TotalAcceleration", rows[:, 1:4]), ("Gyroscope", rows[:, 4:7]), ('we"ird', rows[:, 4:7])):
        q = '"' + name.replace('"', '""') + '"'
        con.execute(f"CREATE TABLE {q} (time INTEGER, seconds_elapsed REAL, z REAL, y REAL, x REAL)")
        con.executemany(f"INSERT INTO {q} VALUES (?,?,?,?,?)",
                        [(int(k), float(t), float(c[2]), float(c[1]), float(c[0])) for k, t, c in zip(ns, rows[:, 0], cols)])
    con.commit()
    con.close()
    imu = read_recording(p)
    np.testing.assert_allclose(imu.accel, rows[:, 1:4], atol=1e-12)


def test_messages_carry_no_numpy_reprs(tmp_path):
    rows = still()
    text = csv_text(rows).splitlines()
    text[50] = text[50].replace(text[50].split(",")[2], "abc", 1)
    p = tmp_path / "junk.csv"
    p.write_text("\n".join(text) + "\n")
    msg = refused(p, "non-numeric value 'abc'")
    assert "np.str_" not in msg and "np.float" not in msg


def test_fifo_and_device_are_reported_as_such(tmp_path, capsys):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    refused(fifo, "FIFO")
    refused("/dev/zero", "device file")
    cli_refuses(["measure", "/dev/zero"], capsys, "device file")


def test_dangling_symlink_does_not_refuse_a_good_folder(tmp_path):
    d = tmp_path / "rec"
    d.mkdir()
    (d / "data.csv").write_text(csv_text(still()))
    os.symlink(tmp_path / "gone.csv", d / "old.csv")
    assert len(read_recording(d)) == 400
    refused(d / "old.csv", "dangling symbolic link")


def test_degps_gyro_without_units_says_units_were_guessed(tmp_path):
    rows = still()
    rows[:, 4:7] = np.degrees(rows[:, 4:7]) + np.array([0.5, -0.3, 0.2])  # deg/s, small: read as rad/s
    p = tmp_path / "nounits.csv"
    p.write_text(csv_text(rows, "t,ax,ay,az,gx,gy,gz"))
    imu = read_recording(p)
    n = [x for x in imu.notices if x.code == "units-guessed"]
    assert n and "--units gyro=deg/s" in n[0].message
    assert imu.meta["units_source"]["gyro"] == "guessed"


# ----------------------------------------------------------------------------------- never write over an input


@pytest.fixture()
def rec(tmp_path):
    p = tmp_path / "rec.csv"
    p.write_text(csv_text(still(600)))
    return p


def test_measure_json_onto_the_recording_refused(rec, capsys):
    before = rec.read_bytes()
    cli_refuses(["measure", str(rec), "--json", str(rec)], capsys, "overwrite the input")
    assert rec.read_bytes() == before


def test_output_inside_a_zip_or_folder_input_refused(tmp_path, capsys):
    z = tmp_path / "rec.zip"
    with zipfile.ZipFile(z, "w") as f:
        f.writestr("rec.csv", csv_text(still(600)))
    before = z.read_bytes()
    cli_refuses(["measure", str(z), "--json", str(z)], capsys, "overwrite the input")
    cli_refuses(["measure", str(z), "--json", str(z / "out.json")], capsys, "inside the input")
    assert z.read_bytes() == before
    d = tmp_path / "folder"
    d.mkdir()
    (d / "Accelerometer.csv").write_text("x")
    cli_refuses(["measure", str(d), "--json", str(d / "Accelerometer.csv")], capsys, "inside the input")
    assert (d / "Accelerometer.csv").read_text() == "x"


def test_output_through_a_symlink_to_the_input_refused(rec, tmp_path, capsys):
    link = tmp_path / "alias.json"
    os.symlink(rec, link)
    cli_refuses(["characterize", str(rec), "--profile-out", str(link)], capsys, "choose another")
    assert rec.read_text().startswith("Time (s)")


def test_calibrate_corrected_onto_input_and_existing_recording(rec, tmp_path, capsys):
    err = cli_refuses(["calibrate", str(rec), "--corrected", str(rec)], capsys, str(rec))
    assert "would overwrite the input" in err
    other = tmp_path / "other.csv"
    other.write_text(csv_text(still(seed=3)))
    cli_refuses(["calibrate", str(rec), "--corrected", str(other)], capsys, "never overwritten")


def test_simulate_truth_onto_an_existing_recording_refused(rec, tmp_path, capsys):
    before = rec.read_bytes()
    cli_refuses(["simulate", str(tmp_path / "new.zip"), "--truth", str(rec)], capsys, "never overwritten")
    assert rec.read_bytes() == before and not (tmp_path / "new.zip").exists()
    cli_refuses(["simulate", str(rec)], capsys, "never overwritten")
    assert rec.read_bytes() == before


def test_accuracy_json_onto_a_recording_refused(rec, capsys):
    cli_refuses(["accuracy", "--truth", "0.4", "0.3", "0.2", str(rec), "--json", str(rec)], capsys,
                "overwrite the input")


def test_check_output_accepts_a_fresh_path(rec, tmp_path):
    from phonenav.io.paths import check_output

    check_output(tmp_path / "out.json", [rec], "--json")
    check_output(tmp_path / "new", [rec], "--report", folder=True)
    with pytest.raises(RecordingError, match="holding the input"):
        check_output(tmp_path, [rec], "--report", folder=True)


def _tilting(n=2000, rate=200.0, amp=0.3, freq=0.15, seed=4):
    """A phone rocked about its x axis: theta = amp sin(2 pi freq t); f_b = g [0, sin, cos], w_x = theta'."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    th = amp * np.sin(2 * np.pi * freq * t)
    a = 9.81 * np.column_stack([np.zeros(n), np.sin(th), np.cos(th)]) + 0.01 * rng.standard_normal((n, 3))
    w = np.column_stack([amp * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t), np.zeros(n), np.zeros(n)])
    return t, a, w + 0.001 * rng.standard_normal((n, 3))


def test_unlabelled_degps_gyro_told_from_the_accelerometer_tilt(tmp_path):
    t, a, w = _tilting()
    assert np.percentile(np.abs(np.degrees(w)), 95) < 20  # the magnitude rule alone says rad/s
    p = tmp_path / "deg.csv"
    p.write_text(csv_text(np.column_stack([t, a, np.degrees(w)]), "t,ax,ay,az,gx,gy,gz"))
    imu = read_recording(p)
    np.testing.assert_allclose(imu.gyro, w, atol=1e-6)
    n = next(x for x in imu.notices if x.code == "units-guessed" and "gyroscope" in x.message)
    assert "read as deg/s" in n.message and "--units gyro=deg/s" in n.message
    q = tmp_path / "rad.csv"
    q.write_text(csv_text(np.column_stack([t, a, w]), "t,ax,ay,az,gx,gy,gz"))
    np.testing.assert_allclose(read_recording(q).gyro, w, atol=1e-6)
