"""The readers' byte path (numbers parsed in place by pandas, no list of lines) against the text path
(decode, split lines, parse), on small files with the traps real exports have: the two must give the
same table and the same recording, bit for bit, with the same notices. And the peak memory of
reading a 20-minute 400 Hz file, measured in a fresh process."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from phonenav.io import read_recording
from phonenav.data import RecordingError
from phonenav.io import tablebytes
from phonenav.io.files import decode
from phonenav.io.table import _ints, _is_num, _num, _parse_text, _strings, _text_column
from phonenav.io.tablebytes import _parse_bytes

UNIT_HEADER = ("Time (s),Accelerometer X (m/s^2),Accelerometer Y (m/s^2),Accelerometer Z (m/s^2),"
               "Gyroscope X (rad/s),Gyroscope Y (rad/s),Gyroscope Z (rad/s)")


def still_rows(n=600, rate=100.0, seed=0, t0=0.0):
    """(N, 7): t s, specific force m/s^2 (gravity on z + noise), angular rate rad/s (noise)."""
    rng = np.random.default_rng(seed)
    t = t0 + np.arange(n) / rate
    a = np.array([0.1, -0.2, 9.8]) + 0.01 * rng.standard_normal((n, 3))
    w = 0.001 * rng.standard_normal((n, 3))
    return np.column_stack([t, a, w])


def lines_of(rows, fmt="%.9g", sep=","):
    return [sep.join(fmt % v for v in r) for r in rows]


def _with_traps(rows):
    """Rows with 2 exact duplicates after row 99 and 7 samples lost after row 302 (a short drop-out)."""
    rows = np.concatenate([rows[:100], rows[99:100], rows[99:100], rows[100:]])
    return np.delete(rows, np.arange(303, 310), axis=0)


def _tables() -> dict[str, bytes]:
    """name -> file bytes: each one trap (or several) of real exports."""
    r = still_rows()
    body = lines_of(_with_traps(r))
    plain = "\n".join([UNIT_HEADER] + body) + "\n"
    ns = 1_707_663_721_345_109_200 + np.round(r[:, 0] * 1e9).astype(np.int64)
    sl = "time,seconds_elapsed,z,y,x\n" + "".join(f"{k},{s!r},{z!r},{y!r},{x!r}\n" for k, (s, z, y, x) in
                                                 zip(ns.tolist(), np.column_stack([r[:, 0] + 0.011, r[:, 3:0:-1]]).tolist()))
    quoted = ";".join(f'"{h}"' for h in ["Time (s)", "X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"]) + "\n" + \
        "\n".join(lines_of(r[:, :4], "%.9E", ";")).replace(".", ",") + "\n"
    out = {
        "plain.csv": plain.encode(),
        "bom_crlf.csv": ("\ufeff" + plain.replace("\n", "\r\n")).encode("utf-8"),
        "utf16.csv": plain.encode("utf-16"),
        "utf16le_nobom.csv": plain.encode("utf-16-le"),
        "comments_blank.csv": ("# exported by a logger\n\n" + UNIT_HEADER + "\n" + "\n".join(body[:200]) + "\n\n# pause\n"
                               + "\n".join(body[200:]) + "\n   \n").encode(),
        "preamble.csv": ("Logger export;;;;;;\n" + UNIT_HEADER.replace(",", ";") + "\n"
                         + "\n".join(lines_of(r, "%.6f", ";")).replace(".", ",") + "\n").encode(),
        "quoted_semicolon_comma.csv": quoted.encode(),
        "truncated.csv": (plain + "12.34,0.1,").encode(),
        "trailing_delims.csv": (UNIT_HEADER + ",\n" + "\n".join(b + "," for b in body) + "\n").encode(),
        "latin1_units.csv": plain.replace("(m/s^2)", "(m/s\u00b2)").encode("latin-1"),
        "utf8_units.csv": plain.replace("(m/s^2)", "(m/s\u00b2)").encode("utf-8"),
        "tabs.tsv": plain.replace(",", "\t").encode(),
        "spaces_no_header.txt": "\n".join(lines_of(r[:, :4], "%.9g", " ")).encode(),
        "old_mac_cr.csv": plain.replace("\n", "\r").encode(),
        "ns_time.csv": sl.encode(),
        "nan_padded.csv": (plain + "\n".join(["nan,nan,nan,nan,nan,nan,nan"] * 5) + "\n").encode(),
        "date_text.csv": ("Timestamp,X,Y,Z\n" + "".join(f"25-Nov-2025 09:00:{14 + k * 0.01:06.3f},{x:.6f},{y:.6f},{z:.6f}\n"
                                                        for k, (x, y, z) in enumerate(r[:500, 1:4]))).encode(),
        "junk_cell.csv": (plain.replace(body[50] + "\n", body[50].replace(",", ",abc,", 1) + "\n")).encode(),
        "late_junk.csv": (plain.replace(body[450] + "\n", "4.5,abc," + body[450].split(",", 2)[2] + "\n")).encode(),
        "junk_in_first_rows.csv": (plain.replace(body[50] + "\n", "0.5,abc," + body[50].split(",", 2)[2] + "\n")).encode(),
        "androsensor_like.csv": ("AndroSensor CSV export;;;;\nACCELEROMETER X (m/s\u00b2);ACCELEROMETER Y (m/s\u00b2);"
                                 "ACCELEROMETER Z (m/s\u00b2);Time since start in ms ;YYYY-MO-DD HH-MI-SS_SSS\n"
                                 + "".join(f"{x:.4f};{y:.4f};{z:.4f};{10 * k}; 2024-02-11 15:02:{k // 100:02d}:{10 * k % 1000:03d}\n"
                                           .replace(".", ",") for k, (x, y, z) in enumerate(r[:, 1:4]))).encode("latin-1"),
        "quoted_text_column.csv": ("Timestamp,X,Y,Z\n" + "".join(f'"25-Nov-2025 09:00:{14 + k * 0.01:06.3f}",{x:.6f},{y:.6f},{z:.6f}\n'
                                                                for k, (x, y, z) in enumerate(r[:50, 1:4]))).encode(),
    }
    return out


TABLES = _tables()
BYTE_PATH = {"plain.csv", "bom_crlf.csv", "utf16.csv", "utf16le_nobom.csv", "comments_blank.csv", "preamble.csv",
             "quoted_semicolon_comma.csv", "truncated.csv", "latin1_units.csv", "utf8_units.csv", "tabs.tsv",
             "spaces_no_header.txt", "old_mac_cr.csv", "ns_time.csv", "nan_padded.csv", "date_text.csv",
             "junk_in_first_rows.csv", "late_junk.csv", "androsensor_like.csv"}


def _column(tab, j):
    """What the readers get from column j: its numbers (or the error naming the bad cell), its exact
    integers, its text when it is a date/clock text column."""
    try:
        num = _num(tab, j)
    except RecordingError as exc:
        num = str(exc)
    text = _text_column(tab, j)
    return num, _ints(tab, j), None if text is None or _is_num(text[0]) else text  # dates: see timebase._time


def _same_table(a, b, strings=True):
    assert a.header == b.header and a.where == b.where
    assert np.array_equal(a.lines, b.lines)
    assert [(n.code, n.message) for n in a.warnings] == [(n.code, n.message) for n in b.warnings]
    for j in range(len(a.header)):
        (na, ia, ta), (nb, ib, tb) = _column(a, j), _column(b, j)
        if isinstance(na, str) or isinstance(nb, str):
            assert na == nb, j
        else:
            assert na.tobytes() == np.ascontiguousarray(nb).tobytes(), j  # bit for bit, NaNs and -0 too
        assert (ia is None) == (ib is None) and (ia is None or np.array_equal(ia, ib)), j
        assert (ta is None) == (tb is None) and (ta is None or np.array_equal(ta, tb)), j
    if strings:  # (a large table from the byte/stream path gives repr()s: only metadata tables are read as strings)
        assert np.array_equal(_strings(a), _strings(b))


@pytest.mark.parametrize("name", sorted(TABLES))
def test_byte_path_gives_the_text_paths_table(name):
    raw = TABLES[name]
    header = not name.startswith("spaces_no_header")
    src = decode(raw).encode("utf-8") if name.startswith("utf16") else raw
    fast = _parse_bytes(src, name, header)
    assert (fast is not None) == (name in BYTE_PATH)  # the traps that need the text path take it
    if fast is not None:
        _same_table(fast, _parse_text(decode(raw), name, header))
        assert fast.floats.shape[0] == fast.lines.size


@pytest.mark.parametrize("name", sorted(TABLES))
def test_byte_path_in_small_freed_pieces_gives_the_same_table(name, monkeypatch):
    """The file in 7-byte pieces, each freed once parsed, chunks of 50 / 40 rows: lines and rows
    across piece boundaries, a second read when the numeric pass fails after freeing."""
    monkeypatch.setattr(tablebytes, "RELEASE_BYTES", 0)
    monkeypatch.setattr(tablebytes, "NUMERIC_CHUNK_ROWS", 50)
    monkeypatch.setattr(tablebytes, "MIXED_CHUNK_ROWS", 40)
    monkeypatch.setattr(tablebytes, "_SCAN_BYTES", 5)
    raw = TABLES[name]
    header = not name.startswith("spaces_no_header")
    reads = []

    def source():
        reads.append(1)
        return [raw[k:k + 7] for k in range(0, len(raw), 7)]

    fast = _parse_bytes(source, name, header)
    late = name in ("late_junk.csv", "junk_in_first_rows.csv")  # junk after the first 40-row chunk of a
    assert (fast is not None) == (name in BYTE_PATH and not late)  # numeric column: the text path names it
    if fast is not None:
        _same_table(fast, _parse_text(decode(raw), name, header), strings=False)
    if late:
        assert len(reads) == 2  # the numeric pass freed the pieces before it met the junk: read again
    elif fast is not None:
        assert len(reads) == 1  # text in the first rows (dates): straight to the mixed pass


def test_byte_path_keeps_ns_integers_exact():
    tab = _parse_bytes(TABLES["ns_time.csv"], "ns_time.csv", True)
    ns = _ints(tab, 0)
    assert ns is not None and ns.dtype == np.int64
    assert int(ns[1] - ns[0]) == 10_000_000 and int(ns[0]) == 1_707_663_721_345_109_200  # beyond float64's 2^53


def _exports(tmp):
    """Recordings in several layouts, each with duplicate rows, a bridged drop-out or clumped stamps."""
    r = _with_traps(still_rows(1200, 200.0, seed=1))
    out = {}
    p = os.path.join(tmp, "phyphox.zip")
    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
        for name, label, cols, unit in (("Accelerometer.csv", "Acceleration", slice(1, 4), "m/s^2"),
                                        ("Gyroscope.csv", "Gyroscope", slice(4, 7), "rad/s")):
            head = ",".join(f'"{h}"' for h in ["Time (s)"] + [f"{label} {ax} ({unit})" for ax in "xyz"])
            z.writestr(name, head + "\n" + "\n".join(lines_of(np.column_stack([r[:, 0], r[:, cols]]), "%.9E")) + "\n")
        z.writestr("meta/device.csv", '"property","value"\n"deviceModel","Pixel 7"\n"deviceBrand","Google"\n')
    out["phyphox"] = p
    sl = os.path.join(tmp, "sl")
    os.makedirs(sl)
    base = 1_707_663_721_345_109_200
    clumped = np.repeat(r[::4, 0], 4)[: len(r)] + np.tile([0, 1e-4, 2e-4, 3e-4], len(r))[: len(r)]
    for name, t, cols in (("TotalAcceleration", r[:, 0], slice(1, 4)), ("Gyroscope", clumped, slice(4, 7))):
        ns = base + np.round(t * 1e9).astype(np.int64)
        vals = np.column_stack([t + 0.011, r[:, cols][:, ::-1]])
        with open(os.path.join(sl, f"{name}.csv"), "w") as fh:
            fh.write("time,seconds_elapsed,z,y,x\n")
            fh.writelines(f"{k},{s!r},{z!r},{y!r},{x!r}\n" for k, (s, z, y, x) in zip(ns.tolist(), vals.tolist()))
    with open(os.path.join(sl, "Metadata.csv"), "w") as fh:
        fh.write("version,device name,platform,standardisation\n3,SM-S926U1,android,false\n")
    out["sensorlogger"] = sl
    g = os.path.join(tmp, "generic.csv")
    with open(g, "w", encoding="utf-16") as fh:
        fh.write("# vendor tool\n" + UNIT_HEADER.replace("(m/s^2)", "(g)").replace("(rad/s)", "(deg/s)") + "\n")
        fh.write("\n".join(lines_of(np.column_stack([r[:, 0], r[:, 1:4] / 9.80665, np.degrees(r[:, 4:7])]))) + "\n")
    out["generic"] = g
    ms = os.path.join(tmp, "msepoch")
    os.makedirs(ms)
    for name, cols in (("accel.csv", slice(1, 4)), ("gyro.csv", slice(4, 7))):
        t_ms = 1_764_071_494_750 + np.round(r[:, 0] * 1000).astype(np.int64)
        with open(os.path.join(ms, name), "w", newline="") as fh:
            fh.write("timestamp,X,Y,Z\r\n" + "".join(f"{k},{x:.6f},{y:.6f},{z:.6f}\r\n" for k, (x, y, z) in
                                                  zip(t_ms.tolist(), r[:, cols].tolist())))
    out["persensor"] = ms
    return out


def test_recordings_read_the_same_through_both_paths(tmp_path, monkeypatch):
    exports = _exports(str(tmp_path))
    fast = {k: read_recording(p) for k, p in exports.items()}
    monkeypatch.setattr(tablebytes, "_parse_bytes", lambda *a, **k: None)
    slow = {k: read_recording(p) for k, p in exports.items()}
    codes = set()
    for k in exports:
        a, b = fast[k], slow[k]
        assert a.meta["format"] == k
        for x, y in ((a.t, b.t), (a.accel, b.accel), (a.gyro, b.gyro)):
            assert x.tobytes() == y.tobytes(), k
        assert [(n.code, n.message) for n in a.notices] == [(n.code, n.message) for n in b.notices], k
        assert a.bridged == b.bridged and a.meta["units"] == b.meta["units"], k
        codes |= {n.code for n in a.notices}
    assert {"duplicate-rows", "gap-bridged", "timestamps-clumped"} <= codes  # the traps were exercised


_MEMORY_CHILD = r"""
import os, sys, numpy as np
from phonenav.io import read_recording
def hwm():
    return next(int(l.split()[1]) for l in open('/proc/self/status') if l.startswith('VmHWM')) * 1024
path = sys.argv[1]
read_recording(sys.argv[2])  # imports and warm-up on a small file
base = hwm()
imu = read_recording(path)
print(base, hwm(), len(imu), os.path.getsize(path))
"""


@pytest.mark.slow
def test_reading_a_20_minute_400hz_file_stays_near_its_arrays(tmp_path):
    """Peak memory above the warm-up of reading a 20-minute 400 Hz unit-labelled CSV (480 000 rows,
    ~38 MB): the final arrays are 27 MB (7 columns of float64); the list-of-lines path needed
    11x the file size, the byte path 3.2x."""
    n = 480_000
    path = tmp_path / "long.csv"
    with open(path, "w") as fh:
        fh.write(UNIT_HEADER + "\n")
        for k in range(0, n, 120_000):
            rows = still_rows(120_000, 400.0, seed=k, t0=k / 400.0)
            fh.write("\n".join(lines_of(rows, "%.7g")) + "\n")
    small = tmp_path / "small.csv"
    small.write_text(UNIT_HEADER + "\n" + "\n".join(lines_of(still_rows(400, 400.0))) + "\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    proc = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, str(path), str(small)], capture_output=True,
                          text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    base, peak, rows, size = map(int, proc.stdout.split())
    assert rows == n
    assert peak - base < 6 * size, (peak - base) / size  # list-of-lines path: 11x; byte path: 3.2x


def _sl_json(path, rows, dup_at=40):
    """A Sensor Logger JSON export (all values strings): TotalAcceleration, Gyroscope (with exact
    duplicate records), an Annotation (text) and Metadata."""
    import json

    base = 1_707_663_721_345_109_200
    recs = [{"sensor": "Metadata", "version": "3", "device name": "SM-S926U1", "platform": "android",
             "standardisation": "false"}]
    for name, cols in (("TotalAcceleration", slice(1, 4)), ("Gyroscope", slice(4, 7))):
        sub = np.concatenate([rows[:dup_at], rows[dup_at - 1:dup_at], rows[dup_at:]]) if name == "Gyroscope" else rows
        for t, (x, y, z) in zip(sub[:, 0].tolist(), sub[:, cols].tolist()):
            recs.append({"sensor": name, "time": str(base + int(round(t * 1e9))), "seconds_elapsed": repr(t + 0.011),
                         "z": repr(z), "y": repr(y), "x": repr(x)})
    recs.insert(30, {"sensor": "Annotation", "time": str(base), "seconds_elapsed": "0.3", "text": "corner A"})
    with open(path, "w") as fh:
        json.dump(recs, fh)


def test_sensorlogger_json_streamed_in_chunks_reads_as_the_whole_text(tmp_path, monkeypatch):
    from phonenav.io import sljson

    path = tmp_path / "sl.json"
    _sl_json(path, _with_traps(still_rows(900, 100.0, seed=3)))
    monkeypatch.setattr(sljson, "CHUNK_ROWS", 64)  # many chunks and slices on a small file
    monkeypatch.setattr(sljson, "READ_BYTES", 5000)
    from phonenav.io.files import Files

    files = Files(str(path))
    streamed = sljson._streamed(files, "sl.json", str(path))
    whole = sljson._whole_text(files, "sl.json", str(path))
    assert list(streamed) == list(whole) == ["metadata", "totalacceleration", "annotation", "gyroscope"]
    assert streamed["gyroscope"][1].floats is not None and streamed["annotation"][1].data is not None  # both kinds
    for sensor in whole:
        _same_table(streamed[sensor][1], whole[sensor][1], strings=streamed[sensor][1].data is not None)
    fast = read_recording(path)

    def unusual(*a):
        raise sljson._Unusual

    monkeypatch.setattr(sljson, "_streamed", unusual)
    slow = read_recording(path)
    for x, y in ((fast.t, slow.t), (fast.accel, slow.accel), (fast.gyro, slow.gyro)):
        assert x.tobytes() == y.tobytes()
    assert [(n.code, n.message) for n in fast.notices] == [(n.code, n.message) for n in slow.notices]
    assert fast.has_notice("duplicate-rows") and fast.meta["sensorlogger"]["device name"] == "SM-S926U1"


@pytest.mark.parametrize("text, problem", [("[]", "not an array of sensor objects"),
                                           ('[{"sensor": "Gyroscope", "x": "1"}, 5]', "element 2 is not an object"),
                                           ('[{"sensor": "Gyroscope", "x": "1"}, {"sensor": ', "not valid JSON")])
def test_broken_sensorlogger_json_named_in_one_line(tmp_path, text, problem):
    path = tmp_path / "sl.json"
    path.write_text(text)
    with pytest.raises(RecordingError) as ei:
        read_recording(path, fmt="sensorlogger")
    assert problem in str(ei.value) and "\n" not in str(ei.value)


@pytest.mark.parametrize("jitter", [0.0, 1e-4])
def test_tilt_check_in_blocks_gives_the_whole_arrays_ratio(jitter, monkeypatch):
    """The guessed-gyro-unit check (sensor_units.tilt_rate_ratio) runs in blocks of rows; with
    margins wider than its kernel and stencil the ratio is bit-identical to one block, on uniform
    and on jittered time stamps (the non-uniform gradient formula even where a block is uniform)."""
    from phonenav.io import sensor_units

    rng = np.random.default_rng(7)
    n = 20_000
    t = np.arange(n) / 400.0 + jitter * rng.random(n)
    t[5000:] += 0.01 if jitter else 0.0
    ang = np.cumsum(rng.standard_normal(n)) * 0.003
    acc = np.column_stack([9.81 * np.sin(ang), 0.1 * rng.standard_normal(n), 9.81 * np.cos(ang)])
    gyr = np.column_stack([np.zeros(n), np.gradient(ang, t), np.zeros(n)]) + 0.001 * rng.standard_normal((n, 3))
    whole = sensor_units.tilt_rate_ratio(t, acc, t + 7e-4, gyr)
    monkeypatch.setattr(sensor_units, "BLOCK_ROWS", 1500)
    blocked = sensor_units.tilt_rate_ratio(t, acc, t + 7e-4, gyr)
    assert whole is not None and 0.5 < whole < 3.0  # rad/s read as rad/s: ~1, far from pi/180
    assert blocked == whole


def test_sensorlogger_sqlite_fetched_in_chunks_reads_as_all_strings(tmp_path, monkeypatch):
    import sqlite3

    from phonenav.io import sensorlogger, sljson

    rows = _with_traps(still_rows(900, 100.0, seed=4))
    base = 1_707_663_721_345_109_200
    path = tmp_path / "export.sqlite"
    con = sqlite3.connect(path)
    for name, cols in (("TotalAcceleration", slice(1, 4)), ("Gyroscope", slice(4, 7))):
        con.execute(f"CREATE TABLE {name} (time INTEGER, seconds_elapsed REAL, z REAL, y REAL, x REAL)")
        con.executemany(f"INSERT INTO {name} VALUES (?, ?, ?, ?, ?)",
                        [(base + int(round(t * 1e9)), t + 0.011, z, y, x)
                         for t, (x, y, z) in zip(rows[:, 0].tolist(), rows[:, cols].tolist())])
    con.execute("CREATE TABLE Metadata (version TEXT, platform TEXT)")
    con.execute("INSERT INTO Metadata VALUES ('3', 'android')")
    con.commit()
    con.close()
    monkeypatch.setattr(sljson, "CHUNK_ROWS", 64)
    numbers = []
    monkeypatch.setattr(sljson._Group, "add_numbers",
                        lambda self, *a, f=sljson._Group.add_numbers: numbers.append(1) or f(self, *a))
    fast = read_recording(path)
    assert len(numbers) >= 20  # full chunks of numbers skip the strings

    class AllStrings(sljson._Group):
        def add_values(self, line, vals):
            raise sljson._Unusual

        def add_numbers(self, first_line, cols):
            raise sljson._Unusual

    monkeypatch.setattr(sensorlogger, "_Group", AllStrings)
    slow = read_recording(path)
    for x, y in ((fast.t, slow.t), (fast.accel, slow.accel), (fast.gyro, slow.gyro)):
        assert x.tobytes() == y.tobytes()
    assert [(n.code, n.message) for n in fast.notices] == [(n.code, n.message) for n in slow.notices]
    assert fast.has_notice("duplicate-rows") and len(fast) > 800
