"""`ImuData`, the one currency between the parts, and the readers and writers of phone logs.

A simulated run and a real phone log both become an :class:`ImuData`: time stamps and the
body-frame specific force and angular rate on one common time base, in SI units. Conventions
are those of :mod:`phonenav.frames` (``f = a - g``: a phone lying still, screen up, reads
``+9.81`` on z).

Readers (:func:`read_recording`) turn phone logger exports (phyphox, Sensor Logger, MATLAB Mobile /
per-sensor CSVs, AndroSensor, Physics Toolbox, unit-labelled CSVs, phonenav's own format) into SI:
specific force WITH gravity in m/s^2 on the Android axes (x right, y up, z out of the screen), angular
rate in rad/s, time in s. Units are read from headers and checked against physics (median |f| ~ 9.81
m/s^2 at rest). Separately clocked streams are aligned with :func:`align_streams`. Bad input raises
:class:`RecordingError` naming the file and the problem; nothing is bridged or guessed silently.

This is the only module (with the CLI) that touches files.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
from dataclasses import dataclass, field

import numpy as np

from .data import ImuData, RecordingError, align_streams
from .units import G0


# ---------------------------------------------------------------------------------------------
# Readers
# ---------------------------------------------------------------------------------------------

FORMATS = {
    "phonenav": "phonenav's own CSV (commented JSON header), file or folder",
    "phyphox": "phyphox export (zip or folder; Accelerometer.csv + Gyroscope.csv, any CSV variant)",
    "sensorlogger": "Sensor Logger export (zip or folder of CSVs, the JSON or the SQLite export)",
    "generic": "one CSV with all channels and units in the headers (or columns=/units= options)",
    "persensor": "one file per sensor, told by its name (*accel*, *gyro*): MATLAB Mobile Timestamp,X,Y,Z "
                 "CSVs, ms-epoch loggers, headerless research-logger .txt",
    "androsensor": "AndroSensor CSV (semicolon, preamble line)",
    "physicstoolbox": "Physics Toolbox Sensor Suite multi-record CSV (gFx..gFz in g, wx..wz in rad/s)",
}

_ACCEL_SCALE = {"m/s^2": 1.0, "g": G0, "mg": G0 * 1e-3}
_GYRO_SCALE = {"rad/s": 1.0, "deg/s": np.pi / 180.0, "mrad/s": 1e-3}
_TIME_SCALE = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


def _supported() -> str:
    return "supported: " + ", ".join(FORMATS)


# --- files: a folder, a zip, or given files ---------------------------------------------------


class _Files:
    """The files of a recording (relative name -> bytes) from a folder, a zip or explicit paths."""

    def __init__(self, path):
        import zipfile

        self._zip = None
        self._paths: dict[str, str] = {}
        if isinstance(path, (list, tuple)):
            paths = [os.fspath(p) for p in path]
            for p in paths:
                if not os.path.isfile(p):
                    raise RecordingError(p, "no such file")
                key = os.path.basename(p)
                self._paths[key if key not in self._paths else os.path.abspath(p).replace(os.sep, "/")] = p
            self.label = " + ".join(paths)
            self.kind = "files"
        else:
            path = os.fspath(path)
            self.label = path
            if os.path.isdir(path):
                self.kind = "folder"
                for root, dirs, files in os.walk(path):
                    depth = 0 if root == path else os.path.relpath(root, path).count(os.sep) + 1
                    dirs[:] = [d for d in dirs if not d.startswith(".") and d != "__MACOSX"] if depth < 2 else []
                    for f in files:
                        if not f.startswith("."):
                            full = os.path.join(root, f)
                            self._paths[os.path.relpath(full, path).replace(os.sep, "/")] = full
            elif os.path.isfile(path) and zipfile.is_zipfile(path):
                self.kind = "zip"
                self._zip = zipfile.ZipFile(path)
                for info in self._zip.infolist():
                    n = info.filename
                    if info.is_dir() or n.startswith("__MACOSX/") or os.path.basename(n).startswith("."):
                        continue
                    self._paths[n] = n
            elif os.path.isfile(path) and path.lower().endswith(".zip"):
                raise RecordingError(path, "not a valid zip file (truncated download?)")
            elif os.path.isfile(path):
                self.kind = "file"
                self._paths[os.path.basename(path)] = path
            else:
                raise RecordingError(path, "no such file or folder")
        if not self._paths:
            raise RecordingError(self.label, "no files found")

    @property
    def names(self) -> list[str]:
        return sorted(self._paths)

    def where(self, name: str) -> str:
        if self._zip is not None:
            return f"{self.label}/{name}"
        return self._paths[name]

    def find(self, *basenames: str) -> str | None:
        """First file whose name ends with one of ``basenames`` (case-insensitive, '/'-separated)."""
        for b in basenames:
            b = b.lower()
            for n in self.names:
                ln = n.lower()
                if ln == b or ln.endswith("/" + b):
                    return n
        return None

    def raw(self, name: str) -> bytes:
        if self._zip is not None:
            return self._zip.read(self._paths[name])
        with open(self._paths[name], "rb") as fh:
            return fh.read()

    def text(self, name: str) -> str:
        data = self.raw(name)
        try:
            return data.decode("utf-8-sig")
        except UnicodeDecodeError:
            return data.decode("latin-1")

    def head(self, name: str, n: int = 4) -> list[str]:
        """The first ``n`` non-blank lines (reads only the start of the file)."""
        if self._zip is not None:
            with self._zip.open(self._paths[name]) as fh:
                data = fh.read(8192)
        else:
            with open(self._paths[name], "rb") as fh:
                data = fh.read(8192)
        text = data.decode("utf-8-sig", errors="replace")
        return [ln for ln in text.splitlines()[: n + 8] if ln.strip()][:n]

    def close(self) -> None:
        if self._zip is not None:
            self._zip.close()


# --- tables ------------------------------------------------------------------------------------


@dataclass
class _Table:
    """A parsed delimited text file: stripped header names and a (rows, cols) array of strings."""

    where: str
    header: list
    data: np.ndarray | None  # strings (slow path), or None when ``floats`` holds the numbers
    lines: np.ndarray  # 1-based line number of each data row
    warnings: list
    floats: np.ndarray | None = None
    text: str = ""
    delim: str = ","
    comma: bool = False


def _sniff(lines: list[str]) -> str:
    sample = lines[1:6] if len(lines) > 1 else lines
    for d in (";", "\t", ","):
        counts = {ln.count(d) for ln in sample}
        if len(counts) == 1 and counts.pop() >= 1:
            return d
    for d in (";", "\t", ","):
        if lines[0].count(d) >= 1:
            return d
    return " " if len(lines[0].split()) > 1 else ","


def _is_num(s: str) -> bool:
    try:
        float(s.strip().replace(",", "."))
        return True
    except ValueError:
        return False


def _split_rows(lines: list[str], d: str) -> list[list[str]]:
    rows = [ln.split() for ln in lines] if d == " " else csv.reader(lines, delimiter=d, quotechar='"')
    return [[c.strip().strip('"').strip() for c in r] for r in rows]


_DECIMAL_COMMA = re.compile(r"^-?\d*,\d")


def _parse_table(text: str, where: str, header: bool = True) -> _Table:
    """Parse delimited text: sniff the delimiter and decimal mark, skip a preamble and comment lines,
    drop a truncated final row (with a warning). All-numeric bodies take a fast path (np.loadtxt)."""
    all_lines = text.splitlines()
    keep = [(i + 1, ln) for i, ln in enumerate(all_lines) if ln.strip() and not ln.lstrip().startswith("#")]
    if not keep:
        raise RecordingError(where, "file is empty")
    nums, lines = [k for k, _ in keep], [ln for _, ln in keep]
    d = _sniff(lines)
    first = _split_rows(lines[:3], d)
    warnings: list[str] = []
    h: list[str] = []
    start = 0
    if header:
        # the header is the line (of the first three) with the most text fields: AndroSensor writes
        # one preamble line before it
        words = [sum(1 for c in r if c and not _is_num(c)) for r in first]
        start = int(np.argmax(words))
        h = first[start]
        start += 1
        while h and not h[-1]:
            h = h[:-1]
        ncol = len(h)
    else:
        ncol = max(len(r) for r in first)
    body, bnums = lines[start:], nums[start:]
    if not body:
        raise RecordingError(where, "no data rows (header only)")
    tail = _split_rows(body[-2:], d)
    last = tail[-1][:ncol] if len(tail[-1]) > ncol and not any(tail[-1][ncol:]) else tail[-1]
    if len(last) < ncol or (len(tail) > 1 and "" in last and "" not in tail[0]):
        warnings.append(f"{where}: dropped a truncated final row (line {bnums[-1]})")
        body, bnums = body[:-1], bnums[:-1]
        if not body:
            raise RecordingError(where, "no complete data rows")
    comma = d != "," and any(_DECIMAL_COMMA.match(c) for r in _split_rows(body[:5], d) for c in r)
    tab = _Table(where, h, None, np.asarray(bnums), warnings)
    if True:
        src = "\n".join(body)
        try:
            f = np.loadtxt(io.StringIO(src.replace(",", ".") if comma else src), delimiter=None if d == " " else d,
                           dtype=float,
                           ndmin=2, quotechar='"', comments=None)
        except ValueError:
            f = None
        if f is not None and f.shape[1] == ncol:
            tab.floats, tab.text, tab.delim, tab.comma = f, src, d, comma
            if not header:
                tab.header = [str(j) for j in range(ncol)]
            return tab
    rows = _split_rows(body, d)
    for k, r in enumerate(rows):
        if len(r) > ncol and not any(r[ncol:]):
            rows[k] = r[:ncol]
    lens = np.fromiter((len(r) for r in rows), int, len(rows))
    if (lens != ncol).any():
        k = int(np.argmax(lens != ncol))
        raise RecordingError(where, f"line {bnums[k]} has {lens[k]} fields, expected {ncol}")
    data = np.array(rows, dtype=str)
    if comma:
        data = np.char.replace(data, ",", ".")
    tab.data = data
    if not header:
        tab.header = [str(j) for j in range(ncol)]
    return tab


def _num(tab: _Table, j: int) -> np.ndarray:
    """Column ``j`` as float (empty cells -> NaN); a clear error on non-numeric junk."""
    if tab.floats is not None:
        return tab.floats[:, j]
    col = tab.data[:, j]
    col = np.where(col == "", "nan", col)
    try:
        return col.astype(float)
    except ValueError:
        for k, v in enumerate(col):
            try:
                float(v)
            except ValueError:
                raise RecordingError(
                    tab.where, f"non-numeric value {v!r} in column {tab.header[j]!r} at line {tab.lines[k]}"
                ) from None
        raise


def _strings(tab: _Table) -> np.ndarray:
    """The cells as strings (also after the fast numeric path)."""
    if tab.data is None:
        tab.data = np.array(_split_rows(tab.text.split("\n"), tab.delim), dtype=str)
        if tab.comma:
            tab.data = np.char.replace(tab.data, ",", ".")
    return tab.data


def _ints(tab: _Table, j: int) -> np.ndarray | None:
    """Column ``j`` as exact int64 when it holds integers (ns epoch time does not fit a float), else None."""
    if tab.floats is not None:
        f = tab.floats[:, j]
        if not (np.isfinite(f).all() and (f == np.round(f)).all()):
            return None
        if np.abs(f).max() < 2.0**53:
            return f.astype(np.int64)
        return np.loadtxt(io.StringIO(tab.text), delimiter=None if tab.delim == " " else tab.delim, usecols=j,
                          dtype=np.int64, quotechar='"', comments=None, ndmin=1)
    col = tab.data[:, j]
    if np.char.isdigit(np.char.lstrip(col, "-")).all():
        return col.astype(np.int64)
    return None


# --- column names -----------------------------------------------------------------------------

_UNIT_RE = re.compile(r"^(.*?)[\s_]*[\(\[]([^\)\]]*)[\)\]]\s*$")


def _norm_unit(u: str | None) -> str | None:
    if u is None:
        return None
    u = u.strip().lower().replace("²", "^2").replace("µ", "u").replace("μ", "u").replace("°", "deg")
    for word, unit in (("nanosec", "ns"), ("microsec", "us"), ("millisec", "ms"), ("second", "s")):
        if u.startswith(word):
            return unit
    u = u.replace(" ", "").replace("sec", "s")
    if u.startswith("m/s") or u in ("ms^-2", "ms-2", "m.s^-2", "mps2"):
        return "m/s^2"
    if u in ("g", "gee", "g0", "gs"):
        return "g"
    if u in ("mg",):
        return "mg"
    if u.startswith("rad/s") or u == "rads":
        return "rad/s"
    if u.startswith("deg/s") or u in ("dps", "degs", "deg.s^-1"):
        return "deg/s"
    if u in ("mrad/s",):
        return "mrad/s"
    if u in ("s", "ms", "us", "ns"):
        return u
    if u in ("ut", "microtesla", "\ufffdt", "nt", "mt", "gauss"):
        return "uT"
    if u in ("degc", "c", "celsius"):
        return "degC"
    return u


_TIME_NAMES = {"t", "time", "timestamp", "times", "timestamps", "timesincestart", "timesincestartinms",
               "secondselapsed", "elapsed", "elapsedtime", "timestampns", "timestampms", "timestampus"}


def _classify(name: str, flavour: str = "") -> tuple[str, str | None, str | None]:
    """(role, axis, unit) of a column name. role: time, accel, linaccel, gravity, gyro, mag, temp, other."""
    m = _UNIT_RE.match(name)
    base, unit = (m.group(1), m.group(2)) if m else (name, None)
    low = base.lower().replace("\ufffd", "")
    compact = re.sub(r"[^a-z0-9]", "", low)
    for suffix in ("ms", "us", "ns"):
        if compact.endswith("in" + suffix) and compact.startswith("time"):
            unit = unit or suffix
    if compact in _TIME_NAMES or (compact.startswith("time") and not compact.endswith(("x", "y", "z"))):
        return "time", None, _norm_unit(unit)
    if "temp" in compact:
        return "temp", None, _norm_unit(unit)
    compact = re.sub(r"axis$", "", compact)
    if not compact or compact[-1] not in "xyz":
        return "other", None, _norm_unit(unit)
    axis, p = compact[-1], compact[:-1]
    if flavour == "physicstoolbox":
        table = {"gf": "accel", "a": "linaccel", "w": "gyro", "b": "mag"}
        if p in table:
            return table[p], axis, {"accel": "g", "gyro": "rad/s", "linaccel": "m/s^2", "mag": "uT"}[table[p]]
    if "linear" in p or p in ("lin", "linacc", "la", "useracc", "useracceleration"):
        role = "linaccel"
    elif "grav" in p:
        role = "gravity"
    elif "gyr" in p or "angular" in p or "rotationrate" in p or "angvel" in p or p in ("g", "w", "omega", "wb", "rot"):
        role = "gyro"
    elif "acc" in p or p in ("a", "f", "gf", "sf", "specificforce", "force", "fb"):
        role = "accel"
    elif "mag" in p or "field" in p or p in ("b", "m", "mf"):
        role = "mag"
    elif p in ("", "value", "values"):
        role = "bare"
    else:
        role = "other"
    u = _norm_unit(unit)
    if role == "accel" and p == "gf" and u is None:
        u = "g"
    return role, axis, u


def _columns(tab: _Table, flavour: str = "", bare_role: str | None = None) -> dict:
    """Group a table's columns by sensor: role -> {"x": j, "y": j, "z": j, "unit": u, "time": j}."""
    found: dict = {}
    times: list[tuple[int, str | None]] = []
    for j, name in enumerate(tab.header):
        role, axis, unit = _classify(name, flavour)
        if role == "bare":
            role = bare_role or "other"
        if role == "time":
            times.append((j, unit))
        elif role == "temp":
            found.setdefault("temp", {"col": j, "unit": unit})
        elif axis is not None and role != "other":
            g = found.setdefault(role, {"unit": unit})
            g.setdefault(axis, j)
            g["unit"] = g["unit"] or unit
    for role, g in found.items():
        first = min(v for k, v in g.items() if k in ("x", "y", "z", "col"))
        left = [tj for tj in times if tj[0] < first]
        tj = left[-1] if left else (times[0] if times else (None, None))
        g["time"], g["time_unit"] = tj
    return found


def _need_axes(g: dict, role: str, where: str) -> None:
    missing = [a for a in "xyz" if a not in g]
    if missing:
        have = [a for a in "xyz" if a in g]
        raise RecordingError(where, f"missing axis column(s) {', '.join(missing)} for the {_LABEL[role]} "
                                    f"(found {', '.join(have) or 'none'})")


_LABEL = {"accel": "accelerometer", "gyro": "gyroscope", "linaccel": "linear acceleration",
          "gravity": "gravity", "mag": "magnetometer"}


# --- time --------------------------------------------------------------------------------------

_DATE_FORMATS = ("%d-%b-%Y %H:%M:%S.%f", "%d-%b-%Y %H:%M:%S", "%Y-%m-%d %H:%M:%S:%f", "%Y-%m-%d %H:%M:%S.%f",
                 "%Y-%m-%dT%H:%M:%S.%f", "%Y-%m-%d %H:%M:%S", "%Y-%m-%dT%H:%M:%S", "%Y-%m-%dT%H:%M:%S.%fZ",
                 "%Y-%m-%d %H-%M-%S_%f")


def _parse_dates(col: np.ndarray, where: str, name: str) -> np.ndarray:
    """Date or clock text -> integer microseconds (naive date text is read as if UTC)."""
    import calendar
    from datetime import datetime

    first = col[0]
    for fmt in _DATE_FORMATS:
        try:
            datetime.strptime(first, fmt)
        except ValueError:
            continue
        us = np.empty(col.size, np.int64)
        for k, v in enumerate(col):
            try:
                d = datetime.strptime(v, fmt)
            except ValueError:
                raise RecordingError(where, f"bad time {v!r} in column {name!r} (row {k + 1})") from None
            us[k] = calendar.timegm(d.timetuple()) * 1_000_000 + d.microsecond
        return us
    parts = np.char.split(col, ":")
    if all(1 < len(p) <= 3 for p in parts[:5]):  # clock text mm:ss.s or hh:mm:ss.s
        try:
            vals = [sum(float(x) * 60.0 ** i for i, x in enumerate(reversed(p))) for p in parts]
        except ValueError:
            raise RecordingError(where, f"unreadable time text {first!r} in column {name!r}") from None
        t = np.asarray(vals)
        t = t + 3600.0 * np.concatenate([[0], np.cumsum(np.diff(t) < -1800)])  # hour wrap
        return np.round(t * 1e6).astype(np.int64)
    raise RecordingError(where, f"non-numeric time {first!r} in column {name!r} (not a known date format)")


def _time(tab: _Table, j: int, unit: str | None, notes: list) -> tuple[np.ndarray, tuple, str]:
    """Column ``j`` -> (seconds relative to its first sample, origin as (integer ns, remainder s), unit)."""
    name = tab.header[j]
    if tab.floats is None and not _is_num(tab.data[0, j]):
        us = _parse_dates(tab.data[:, j], tab.where, name)
        return (us - us[0]) * 1e-6, (int(us[0]) * 1000, 0.0), "date text"
    exact = False
    raw = _ints(tab, j) if unit in ("ns", "us", "ms", None) else None
    if raw is not None:  # exact integer ticks
        rel, o, exact = (raw - raw[0]).astype(float), int(raw[0]), True
    else:
        v = _num(tab, j)
        fin = np.flatnonzero(np.isfinite(v))
        o = float(v[fin[0]]) if fin.size else 0.0
        rel = v - o
    if unit is None:
        d = np.diff(rel[np.isfinite(rel)])
        md = float(np.median(d[d > 0])) if (d > 0).any() else 1.0
        unit = "s" if md < 0.5 else "ms" if md < 500 else "us" if md < 5e5 else "ns"
        notes.append(f"{tab.where}: time unit taken as {unit} from the sample spacing (column {name!r})")
    sc = _TIME_SCALE.get(unit)
    if sc is None:
        raise RecordingError(tab.where, f"unknown time unit {unit!r} in column {name!r}")
    if exact:
        origin = (o * round(sc * 1e9), 0.0)
    else:
        ns = int(np.floor(o * sc * 1e9))
        origin = (ns, o * sc - ns * 1e-9)
    return rel * sc, origin, unit


# --- streams -----------------------------------------------------------------------------------


@dataclass
class _Stream:
    t: np.ndarray  # s, relative to origin
    xyz: np.ndarray
    where: str
    unit: str | None
    unit_src: str  # header, user, documented, none
    lines: np.ndarray
    origin: tuple = (0, 0.0)  # time of t = 0: (integer ns, remainder in s)
    time_unit: str = "s"


def _stream(tab: _Table, g: dict, role: str, notes: list, *, unit_src: str = "header",
            time_unit: str | None = None, rate_hz: float | None = None) -> _Stream:
    _need_axes(g, role, tab.where)
    xyz = np.column_stack([_num(tab, g[a]) for a in "xyz"])
    if g.get("time") is not None:
        t, origin, tu = _time(tab, g["time"], g.get("time_unit") or time_unit, notes)
    elif rate_hz:
        t, origin, tu = np.arange(len(xyz)) / float(rate_hz), (0, 0.0), "rate"
    else:
        raise RecordingError(tab.where, "no time column: pass the sample rate (rate_hz=..., --rate HZ)")
    src = unit_src if g.get("unit") else "none"
    return _Stream(t, xyz, tab.where, g.get("unit"), src, tab.lines, origin, tu)


def _clean(s: _Stream, name: str, warnings: list) -> _Stream:
    """Drop NaN padding at the end, refuse NaN inside and time going backwards, drop exact duplicate
    rows and average repeated time stamps (with warnings)."""
    t, xyz, lines = s.t, s.xyz, s.lines
    allnan = np.isnan(t) & np.isnan(xyz).all(axis=1)
    if allnan.any():
        good = np.flatnonzero(~allnan)
        n = good[-1] + 1 if good.size else 0
        if n < t.size:
            t, xyz, lines = t[:n], xyz[:n], lines[:n]
    empty = np.isnan(xyz).all(axis=1) & np.isfinite(t)
    if empty.mean() >= 0.2 and (~empty).sum() >= 2:  # interleaved rows: each row holds one sensor's values
        warnings.append(f"{s.where}: {name} values on {int((~empty).sum())} of {t.size} rows (interleaved rows)")
        t, xyz, lines = t[~empty], xyz[~empty], lines[~empty]
    bad = ~np.isfinite(t) | ~np.isfinite(xyz).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise RecordingError(s.where, f"NaN/missing {name} value inside the data at line {lines[k]}")
    if t.size < 2:
        raise RecordingError(s.where, f"{name} stream has {t.size} sample(s), need at least 2")
    dt = np.diff(t)
    if (dt < 0).any():
        k = int(np.argmax(dt < 0))
        raise RecordingError(s.where, f"time goes backwards at line {lines[k + 1]} "
                                      f"({t[k + 1]:.6f} s after {t[k]:.6f} s)")
    if (dt == 0).any():
        exact = np.concatenate([[False], (dt == 0) & (xyz[1:] == xyz[:-1]).all(axis=1)])
        if exact.any():
            warnings.append(f"{s.where}: dropped {int(exact.sum())} exact duplicate row(s)")
            t, xyz, lines = t[~exact], xyz[~exact], lines[~exact]
        tu, inv, cnt = np.unique(t, return_inverse=True, return_counts=True)
        if tu.size < t.size:
            warnings.append(f"{s.where}: averaged {int((cnt > 1).sum())} repeated time stamp(s)")
            xyz = np.column_stack([np.bincount(inv, xyz[:, k]) / cnt for k in range(3)])
            first = np.zeros(tu.size, int)
            first[inv[::-1]] = np.arange(t.size)[::-1]
            t, lines = tu, lines[first]
    return _Stream(t, xyz, s.where, s.unit, s.unit_src, lines, s.origin, s.time_unit)


def _accel_si(s: _Stream, warnings: list) -> tuple[np.ndarray, str]:
    """Accelerometer in m/s^2, checked against gravity: median |f| must be ~9.8 m/s^2."""
    nm = float(np.median(np.linalg.norm(s.xyz, axis=1)))
    unit = s.unit
    if unit is None:
        if 0.7 <= nm <= 1.3:
            unit = "g"
            warnings.append(f"{s.where}: no accelerometer unit given; median |a| = {nm:.3g} -> read as g")
        elif 7.0 <= nm <= 12.5:
            unit = "m/s^2"
    if unit is not None and unit not in _ACCEL_SCALE:
        raise RecordingError(s.where, f"unknown accelerometer unit {unit!r} (use m/s^2 or g)")
    si = nm * _ACCEL_SCALE.get(unit, 1.0)
    if unit is not None and 7.0 <= si <= 12.5:
        return s.xyz * _ACCEL_SCALE[unit], unit
    if unit == "m/s^2" and 0.7 <= nm <= 1.3 and s.unit_src == "documented":
        warnings.append(f"{s.where}: median |a| = {nm:.3g}: values are in g, not m/s^2; converted")
        return s.xyz * G0, "g"
    if unit == "m/s^2" and 0.7 <= nm <= 1.3:
        raise RecordingError(s.where, f"median |a| = {nm:.3g} m/s^2, not ~9.81: the values look like g (pass "
                                      "units accel=g), or this is linear acceleration without gravity")
    if si < 3.0 and nm < 3.0:
        raise RecordingError(s.where, f"median |a| = {nm:.3g} {unit or ''}: this is linear acceleration without "
                                      "gravity; record the accelerometer WITH gravity (raw accelerometer) instead")
    if 15.0 <= nm <= 80.0:
        raise RecordingError(s.where, f"median |value| = {nm:.3g}, not ~9.8 m/s^2 or ~1 g: this looks like a "
                                      "magnetometer (uT), not an accelerometer")
    hint = " (looks like g: pass units accel=g)" if 0.7 <= nm <= 1.3 else ""
    raise RecordingError(s.where, f"median |a| = {nm:.4g} {unit or '(no unit)'} is not ~9.81 m/s^2 "
                                  f"at rest{hint}; check the accelerometer units")


def _gyro_si(s: _Stream, warnings: list) -> tuple[np.ndarray, str]:
    """Gyro in rad/s: header unit first; fallback 95th percentile of |w| > 20 => deg/s."""
    p95 = float(np.percentile(np.abs(s.xyz), 95))
    unit = s.unit
    if unit is None:
        unit = "deg/s" if p95 > 20 else "rad/s"
        warnings.append(f"{s.where}: no gyroscope unit given; 95th percentile |w| = {p95:.3g} -> read as {unit}")
    elif unit == "rad/s" and p95 > 20:
        warnings.append(f"{s.where}: gyro 95th percentile {p95:.3g} rad/s is implausible; is it deg/s?")
    if unit not in _GYRO_SCALE:
        raise RecordingError(s.where, f"unknown gyroscope unit {unit!r} (use rad/s or deg/s)")
    return s.xyz * _GYRO_SCALE[unit], unit


def _gap_list(t: np.ndarray, max_gap: float | None) -> tuple[np.ndarray, float]:
    dt = np.diff(t)
    lim = max_gap if max_gap is not None else 5.0 * float(np.median(dt))
    return np.flatnonzero(dt > lim), lim


def _rate(t: np.ndarray) -> float:
    return float(1.0 / np.median(np.diff(t)))


def _offset(origin: tuple, o: int) -> float:
    """Seconds from ``o`` (integer ns) to ``origin``."""
    return (origin[0] - o) * 1e-9 + origin[1]


def _finish(acc: _Stream, gyr: _Stream, meta: dict, opts: dict, temp: _Stream | None = None) -> ImuData:
    """Clean, convert, check, align the two streams and build the ImuData."""
    warnings = meta.setdefault("warnings", [])
    notes = meta.setdefault("notes", [])
    notes[:] = list(dict.fromkeys(notes))
    acc = _clean(acc, "accelerometer", warnings)
    gyr = _clean(gyr, "gyroscope", warnings)
    a, au = _accel_si(acc, warnings)
    w, gu = _gyro_si(gyr, warnings)
    o = min(acc.origin[0], gyr.origin[0])
    if 0 <= o < 60 * 10**9:
        o = 0  # a relative clock starting near 0 (phyphox experiment time): keep the file's times
    ta, tg = acc.t + _offset(acc.origin, o), gyr.t + _offset(gyr.origin, o)
    dated = "date text" in (acc.time_unit, gyr.time_unit)
    meta["time_base"] = "date text (local, no zone)" if dated else "unix epoch" if o > 10**17 else "relative"
    if o > 10**17:
        meta.setdefault("start_time_unix", o / 1e9)
    # gaps: refuse (default) or keep the longest gap-free piece common to both streams
    spans = []
    lo, hi = max(ta[0], tg[0]), min(ta[-1], tg[-1])
    if hi <= lo:
        raise RecordingError(meta.get("source"), f"accelerometer ({ta[0]:.3f}..{ta[-1]:.3f} s) and gyroscope "
                                                 f"({tg[0]:.3f}..{tg[-1]:.3f} s) do not overlap in time")
    for name, s, tt in (("accelerometer", acc, ta), ("gyroscope", gyr, tg)):
        idx, lim = _gap_list(tt, opts.get("max_gap"))
        idx = idx[(tt[idx + 1] > lo) & (tt[idx] < hi)]  # only gaps inside the common span matter
        if idx.size and opts.get("gaps", "error") != "longest":
            k = idx[0]
            raise RecordingError(s.where, f"gap of {tt[k + 1] - tt[k]:.3f} s in the {name} data at t = {tt[k]:.3f} s "
                                          f"(line {s.lines[k + 1]}; {idx.size} gap(s) > {lim:.3g} s); pass "
                                          "gaps='longest' (--gaps longest) to keep the longest gap-free piece")
        spans += [(tt[k], tt[k + 1]) for k in idx]
    if spans:
        edges = sorted([(lo, lo)] + spans + [(hi, hi)])
        ends = np.maximum.accumulate([e[1] for e in edges])  # overlapping gaps of the two streams merge
        pieces = [(max(e0, lo), min(e1[0], hi)) for e0, e1 in zip(ends[:-1], edges[1:])]
        pieces = [p for p in pieces if p[1] > p[0]]
        if not pieces:
            raise RecordingError(meta.get("source"), "no gap-free piece common to accelerometer and gyroscope")
        p0, p1 = max(pieces, key=lambda p: p[1] - p[0])
        warnings.append(f"{len(spans)} gap(s) in the data: kept the longest gap-free piece {p0:.3f}..{p1:.3f} s")
        ka, kg = (ta >= p0) & (ta <= p1), (tg >= p0) & (tg <= p1)
        ta, a, tg, w = ta[ka], a[ka], tg[kg], w[kg]
    meta["rates_hz"] = {"accel": _rate(ta), "gyro": _rate(tg)}
    meta.setdefault("units", {}).update({"accel": au, "gyro": gu, "time": acc.time_unit})
    meta["units_source"] = {"accel": acc.unit_src if acc.unit else "guessed",
                            "gyro": gyr.unit_src if gyr.unit else "guessed"}
    meta.setdefault("device", None)
    meta.setdefault("platform", None)
    for name, tt, other in (("accelerometer", ta, tg), ("gyroscope", tg, ta)):
        lost = max(other[0] - tt[0], 0.0) + max(tt[-1] - other[-1], 0.0)
        if lost > 1.0:
            warnings.append(f"{lost:.2f} s of {name} data outside the common time span dropped")
    temp_pair = None
    if temp is not None:
        temp_pair = (temp.t + _offset(temp.origin, o), temp.xyz[:, 0])
    same = ta.shape == tg.shape and np.array_equal(ta, tg)
    rate = opts.get("rate_hz") if acc.time_unit != "rate" else None
    if same and rate is None:
        meta["rate_hz"] = _rate(ta)
        tt = None if temp_pair is None else np.interp(ta, *temp_pair)
        return ImuData(ta, a, w, tt, meta)
    notes.append("accelerometer and gyroscope resampled onto one time base (linear interpolation)")
    return align_streams(ta, a, tg, w, rate_hz=rate, temperature=temp_pair, meta=meta)


# --- format readers ----------------------------------------------------------------------------


def _refuse_single(where: str, found: dict, fmt: str) -> None:
    """One-sensor inputs: say what is missing and which export to make."""
    if "accel" in found and "gyro" not in found:
        raise RecordingError(where, f"missing gyroscope: this {fmt} input has the accelerometer only; "
                                    "record/export the accelerometer AND the gyroscope together")
    if "gyro" in found and "accel" not in found:
        if "linaccel" in found:
            raise RecordingError(where, "has only linear acceleration (without g) and gyroscope; the accelerometer "
                                        "WITH gravity is needed")
        raise RecordingError(where, f"missing accelerometer: this {fmt} input has the gyroscope only")
    if "linaccel" in found:
        raise RecordingError(where, "linear acceleration (without g) only: a ZUPT INS needs the accelerometer WITH "
                                    "gravity and the gyroscope")
    if "mag" in found:
        raise RecordingError(where, "magnetometer data only: need accelerometer and gyroscope")
    raise RecordingError(where, "no accelerometer and gyroscope columns found; name them with the columns "
                                "option (e.g. --columns t,ax,ay,az,gx,gy,gz) or use a " + _supported())


_PHYPHOX_HELP = ("phyphox: make a 'simple experiment' with Accelerometer + Gyroscope (or export "
                 "'Acceleration with g' together with the gyroscope) and export it as CSV")


def _read_phyphox(files: _Files, opts: dict) -> ImuData:
    meta = {"source": files.label, "format": "phyphox", "warnings": [], "notes": []}
    dev = files.find("meta/device.csv")
    if dev:
        tab = _parse_table(files.text(dev), files.where(dev))
        props = {r[0]: r[1] for r in _strings(tab) if len(r) >= 2}
        meta["device"] = " ".join(p for p in (props.get("deviceBrand"), props.get("deviceModel")) if p) or None
        meta["phyphox"] = props
        brand = (props.get("deviceBrand") or "").lower()
        ios = brand == "apple" or "iphone" in (props.get("deviceModel") or "").lower()
        meta["platform"] = "ios" if ios else "android"
    tm = files.find("meta/time.csv")
    if tm:
        tab = _parse_table(files.text(tm), files.where(tm))
        for r in _strings(tab):
            if r[0].upper() == "START":
                try:
                    meta["start_time_unix"] = float(r[2]) - float(r[1])
                except (ValueError, IndexError):
                    pass
                break
    acc_name = files.find("Accelerometer.csv")
    gyr_name = files.find("Gyroscope.csv")
    lin = files.find("Linear Acceleration.csv", "Linear Accelerometer.csv")
    if acc_name and gyr_name:
        ta, tg = (_parse_table(files.text(n), files.where(n)) for n in (acc_name, gyr_name))
        for tab in (ta, tg):
            meta["warnings"] += tab.warnings
        ga, gg = _columns(ta, bare_role="accel"), _columns(tg, bare_role="gyro")
        if "accel" not in ga:
            raise RecordingError(ta.where, "no acceleration columns found")
        if "gyro" not in gg:
            raise RecordingError(tg.where, "no gyroscope columns found")
        acc = _stream(ta, ga["accel"], "accel", meta["notes"], time_unit="s")
        gyr = _stream(tg, gg["gyro"], "gyro", meta["notes"], time_unit="s")
        return _finish(acc, gyr, meta, opts)
    csvs = [n for n in files.names if n.lower().endswith(".csv") and "/meta/" not in "/" + n.lower()]
    found: dict = {}
    tabs = {}
    for n in csvs:
        base = os.path.basename(n).lower()
        tab = _parse_table(files.text(n), files.where(n))
        hint = "gyro" if base.startswith("gyro") else "linaccel" if base.startswith("linear") else \
            "accel" if base.startswith("accel") else None
        for role, g in _columns(tab, bare_role=hint).items():
            found.setdefault(role, (tab, g))
        tabs[n] = tab
    if "accel" in found and "gyro" in found:
        (ta, ga), (tg, gg) = found["accel"], found["gyro"]
        meta["warnings"] += ta.warnings + (tg.warnings if tg is not ta else [])
        acc = _stream(ta, ga, "accel", meta["notes"], time_unit="s")
        gyr = _stream(tg, gg, "gyro", meta["notes"], time_unit="s")
        return _finish(acc, gyr, meta, opts)
    where = files.where(lin) if lin and lin in tabs else files.label
    if "linaccel" in found and "accel" not in found:
        raise RecordingError(found["linaccel"][0].where if not lin else where,
                             "phyphox linear acceleration ('without g') cannot be used: it has gravity removed; "
                             + _PHYPHOX_HELP)
    if "accel" in found:
        raise RecordingError(found["accel"][0].where, "missing gyroscope: " + _PHYPHOX_HELP)
    if "gyro" in found:
        raise RecordingError(found["gyro"][0].where, "missing accelerometer: " + _PHYPHOX_HELP)
    raise RecordingError(files.label, "no phyphox Accelerometer/Gyroscope data found; " + _PHYPHOX_HELP)


def _sl_tables(files: _Files) -> dict:
    """Sensor Logger: sensor name (lower) -> _Table, from the CSV files or the JSON/SQLite export."""
    out: dict = {}
    bad: list = []
    for n in files.names:
        low = os.path.basename(n).lower()
        if low.endswith(".csv"):
            out[low[:-4]] = (n, None)
        elif low.endswith((".sqlite", ".sqlite3", ".db")):
            out.update(_sqlite_tables(files, n))
        elif low.endswith(".json"):
            where = files.where(n)
            try:
                recs = json.loads(files.text(n))
            except json.JSONDecodeError as exc:
                bad.append((where, f"not valid JSON ({exc.msg} at line {exc.lineno})"))
                continue
            if not isinstance(recs, list) or not recs or not isinstance(recs[0], dict) or "sensor" not in recs[0]:
                bad.append((where, "JSON is not an array of sensor objects (Sensor Logger JSON export)"))
                continue
            groups: dict = {}
            for k, r in enumerate(recs):
                groups.setdefault(str(r.get("sensor", "")).lower(), []).append((k + 1, r))
            for sensor, rows in groups.items():
                keys = [k for k in rows[0][1] if k != "sensor"]
                data = np.array([[str(r.get(k, "")) for k in keys] for _, r in rows], dtype=str)
                out[sensor] = (None, _Table(f"{where} [{rows[0][1].get('sensor')}]", keys, data,
                                            np.array([i for i, _ in rows]), []))
    if bad and not out:
        raise RecordingError(*bad[0])
    return out


def _sqlite_tables(files: _Files, name: str) -> dict:
    """Sensor Logger SQLite export: one table per sensor -> _Table of strings."""
    import sqlite3
    import tempfile

    where = files.where(name)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "export.db")
        with open(path, "wb") as fh:
            fh.write(files.raw(name))
        out = {}
        try:
            con = sqlite3.connect(path)
            try:
                names = [r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")]
                for tname in names:
                    cur = con.execute(f'SELECT * FROM "{tname}"')
                    header = [c[0] for c in cur.description]
                    rows = [[str(v) for v in r] for r in cur.fetchall()]
                    if rows:
                        out[tname.lower()] = (None, _Table(f"{where} [{tname}]", header, np.array(rows, dtype=str),
                                                           np.arange(1, len(rows) + 1), []))
            finally:
                con.close()
        except sqlite3.DatabaseError as exc:
            raise RecordingError(where, f"not a readable SQLite file ({exc})") from None
    return out


def _read_sensorlogger(files: _Files, opts: dict) -> ImuData:
    meta = {"source": files.label, "format": "sensorlogger", "warnings": [], "notes": []}
    entries = _sl_tables(files)

    def table(sensor):
        if sensor not in entries:
            return None
        n, tab = entries[sensor]
        if tab is None:
            tab = _parse_table(files.text(n), files.where(n))
            entries[sensor] = (n, tab)
        return tab

    md = table("metadata")
    platform, std = None, False
    if md is not None:
        row = dict(zip([h.strip().lower() for h in md.header], _strings(md)[0]))
        platform = (row.get("platform") or "").strip().lower() or None
        std = (row.get("standardisation") or row.get("standardization") or "").strip().lower() == "true"
        meta["device"] = row.get("device name")
        meta["sensorlogger"] = row
    platform = (opts.get("platform") or platform or "android").lower()
    meta["platform"] = platform
    flip = platform == "ios" and not std
    if flip:
        meta["notes"].append("iOS acceleration/gravity axes negated to the Android convention")

    def stream(sensor, role):
        tab = table(sensor)
        if tab is None:
            return None
        meta["warnings"].extend(tab.warnings)
        g = _columns(tab, bare_role=role).get(role)
        if g is None:
            raise RecordingError(tab.where, f"no x, y, z columns (header: {','.join(tab.header)})")
        names = [h.lower() for h in tab.header]
        if "time" in names:
            g["time"], g["time_unit"] = names.index("time"), "ns"
        elif "seconds_elapsed" in names:
            g["time"], g["time_unit"] = names.index("seconds_elapsed"), "s"
        s = _stream(tab, g, role, meta["notes"], unit_src="documented")
        if s.xyz.shape[0] > 1 and not s.xyz[0].any():
            meta["notes"].append(f"{s.where}: dropped the all-zero first row")
            s = _Stream(s.t[1:], s.xyz[1:], s.where, s.unit, s.unit_src, s.lines[1:], s.origin, s.time_unit)
        if s.unit is None:
            s.unit, s.unit_src = ("rad/s", "documented") if role == "gyro" else ("m/s^2", "documented")
        return s

    gyr = stream("gyroscope", "gyro")
    acc = stream("totalacceleration", "accel")
    if acc is None and "accelerometeruncalibrated" in entries and "gravity" not in entries:
        acc = stream("accelerometeruncalibrated", "accel")  # with gravity; g on iOS unless standardised
        if platform == "ios" and not std:
            acc.unit = "g"
        meta["notes"].append("acceleration with gravity from AccelerometerUncalibrated.csv")
    if acc is None:
        user = stream("accelerometer", "accel")
        grav = stream("gravity", "accel")
        if user is not None and grav is not None:
            user = _clean(user, "accelerometer", meta["warnings"])
            grav = _clean(grav, "gravity", meta["warnings"])
            gt = grav.t + _offset(grav.origin, user.origin[0]) - user.origin[1]
            gi = np.column_stack([np.interp(user.t, gt, grav.xyz[:, k]) for k in range(3)])
            acc = _Stream(user.t, user.xyz + gi, user.where, user.unit, user.unit_src, user.lines, user.origin,
                          user.time_unit)
            meta["notes"].append("acceleration with gravity = Accelerometer.csv + Gravity.csv")
        elif user is not None:
            raise RecordingError(user.where, "Sensor Logger Accelerometer.csv is acceleration WITHOUT gravity; enable "
                                             "TotalAcceleration (Android) or Gravity (iOS) too and export again")
    if acc is None or gyr is None:
        missing = "gyroscope (Gyroscope.csv)" if acc is not None else "accelerometer (TotalAcceleration.csv or " \
                                                                       "Accelerometer.csv + Gravity.csv)"
        raise RecordingError(files.label, f"missing {missing} in the Sensor Logger export")
    if flip:
        acc.xyz = -acc.xyz
    return _finish(acc, gyr, meta, opts)


def _read_table_format(files: _Files, name: str, fmt: str, opts: dict) -> ImuData:
    """One CSV with all channels: unit-labelled headers, AndroSensor, Physics Toolbox, or columns=."""
    meta = {"source": files.where(name), "format": fmt, "warnings": [], "notes": []}
    columns = opts.get("columns")
    text = files.text(name)
    where = files.where(name)
    if columns:
        spec = _column_spec(columns, where)
        positional = all(isinstance(v, int) for v in spec.values())
        tab = _parse_table(text, where, header=True)
        if positional and all(_is_num(c) for c in tab.header if c):
            tab = _parse_table(text, where, header=False)
        idx = {h.lower(): j for j, h in enumerate(tab.header)}

        def col(key):
            v = spec.get(key)
            if v is None:
                return None
            if isinstance(v, int):
                if v >= len(tab.header):
                    raise RecordingError(where, f"column {v} for {key} does not exist ({len(tab.header)} columns)")
                return v
            if v.lower() not in idx:
                raise RecordingError(where, f"no column named {v!r} (for {key}); header: {', '.join(tab.header)}")
            return idx[v.lower()]

        found = {}
        for role, pre in (("accel", "a"), ("gyro", "g")):
            g = {a: col(pre + a) for a in "xyz" if col(pre + a) is not None}
            g["time"], g["time_unit"], g["unit"] = col("t"), None, None
            found[role] = g
        if col("temp") is not None:
            found["temp"] = {"col": col("temp"), "time": col("t"), "time_unit": None, "unit": "degC"}
    else:
        tab = _parse_table(text, where)
        flavour = "physicstoolbox" if fmt == "physicstoolbox" else ""
        found = _columns(tab, flavour)
    meta["warnings"] += tab.warnings
    units = opts.get("units") or {}
    for role in ("accel", "gyro"):
        if role in found and units.get(role):
            found[role]["unit"] = _norm_unit(units[role])
    for g in found.values():
        if units.get("time"):
            g["time_unit"] = _norm_unit(units["time"])
    if "accel" not in found or "gyro" not in found:
        _refuse_single(where, found, fmt)
    src = "user" if units else "header"
    acc = _stream(tab, found["accel"], "accel", meta["notes"], unit_src=src, rate_hz=opts.get("rate_hz"))
    gyr = _stream(tab, found["gyro"], "gyro", meta["notes"], unit_src=src, rate_hz=opts.get("rate_hz"))
    temp = None
    if "temp" in found:
        g = found["temp"]
        tv = _num(tab, g["col"])
        if np.isfinite(tv).all():
            temp = _Stream(acc.t, tv[:, None], where, "degC", "header", tab.lines, acc.origin)
    if acc.time_unit == "rate":
        meta["notes"].append(f"no time column: t = n / {opts.get('rate_hz')} Hz")
    return _finish(acc, gyr, meta, opts, temp=temp)


def _column_spec(columns, where: str) -> dict:
    """columns= option -> {role: header name or 0-based index}; roles t, ax..az, gx..gz, temp."""
    roles = ("t", "ax", "ay", "az", "gx", "gy", "gz", "temp")
    if isinstance(columns, dict):
        spec = dict(columns)
    else:
        items = [c.strip() for c in (columns.split(",") if isinstance(columns, str) else columns)]
        if all("=" in c for c in items):
            spec = {k.strip(): (int(v) if v.strip().isdigit() else v.strip())
                    for k, v in (c.split("=", 1) for c in items)}
        else:  # the roles of the file's columns, in order ('-' skips a column)
            spec = {c: j for j, c in enumerate(items) if c not in ("-", "_", "")}
    bad = [k for k in spec if k not in roles]
    if bad:
        raise RecordingError(where, f"unknown column role(s) {bad} in columns=; use {', '.join(roles)}")
    return spec


_PERSENSOR_KINDS = (("linear", "linaccel"), ("magnet", "mag"), ("gravity", "gravity"), ("uncalib", "uncal"),
                    ("gyro", "gyro"), ("angularvelocity", "gyro"), ("angvel", "gyro"), ("accel", "accel"),
                    ("acc", "accel"))


def _sensor_of(name: str) -> str | None:
    low = re.sub(r"[^a-z]", "", os.path.basename(name).lower())
    for key, kind in _PERSENSOR_KINDS:
        if key in low:
            return kind
    return None


def _read_persensor(files: _Files, names: list[str], opts: dict) -> ImuData:
    """One CSV per sensor (Timestamp,X,Y,Z), the sensor told by the file name."""
    meta = {"source": files.label, "format": "persensor", "warnings": [], "notes": []}
    kinds: dict = {}
    for n in names:
        kinds.setdefault(_sensor_of(n), n)
    units = opts.get("units") or {}

    def stream(role):
        n = kinds[role]
        text = files.text(n)
        tab = _parse_table(text, files.where(n))
        headerless = all(_is_num(c) for c in tab.header)
        if headerless:  # a research logger's .txt: time (s), then the sensor values
            tab = _parse_table(text, files.where(n), header=False)
            tab.header = ["time", "x", "y", "z"] + [f"extra{k}" for k in range(len(tab.header) - 4)]
            tab.warnings.append(f"{tab.where}: no header: read as time (s), x, y, z")
        meta["warnings"].extend(tab.warnings)
        g = _columns(tab, bare_role=role).get(role)
        if g is None:
            raise RecordingError(tab.where, f"no X, Y, Z columns (header: {','.join(tab.header)})")
        if units.get(role):
            g["unit"] = _norm_unit(units[role])
        if units.get("time") or headerless:
            g["time_unit"] = _norm_unit(units.get("time") or "s")
        return _stream(tab, g, role, meta["notes"], unit_src="user" if units.get(role) else "header",
                       rate_hz=opts.get("rate_hz"))

    if "accel" in kinds and "gyro" in kinds:
        return _finish(stream("accel"), stream("gyro"), meta, opts)
    for role, msg in (("linaccel", "is linear acceleration (gravity removed); use the accelerometer file "
                                   "(acceleration WITH gravity)"),
                      ("mag", "is a magnetometer file, not an accelerometer or gyroscope")):
        if role in kinds and ("accel" not in kinds):
            raise RecordingError(files.where(kinds[role]), msg)
    if "accel" in kinds:
        raise RecordingError(files.where(kinds["accel"]), "missing gyroscope: pass the folder or both files "
                                                          "(accelerometer and gyroscope)")
    if "gyro" in kinds:
        raise RecordingError(files.where(kinds["gyro"]), "missing accelerometer: pass the folder or both files")
    raise RecordingError(files.label, "cannot tell the sensors from the file names (want *accel*/*gyro*); "
                                      + _supported())


# --- phonenav's own format ---------------------------------------------------------------------

_MAGIC = "# phonenav-recording"


def _read_phonenav(files: _Files, name: str, opts: dict) -> ImuData:
    where = files.where(name)
    text = files.text(name)
    first, _, rest = text.partition("\n")
    try:
        meta = json.loads(first[len(_MAGIC):])
    except json.JSONDecodeError:
        raise RecordingError(where, "corrupt phonenav header line (not JSON)") from None
    head, _, body = rest.partition("\n")
    cols = head.strip().split(",")
    if cols[:7] != ["t", "ax", "ay", "az", "gx", "gy", "gz"]:
        raise RecordingError(where, f"bad phonenav column header {head.strip()!r}")
    try:
        arr = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
    except ValueError as exc:
        raise RecordingError(where, f"bad phonenav data ({exc})") from None
    if arr.shape[0] == 0:
        raise RecordingError(where, "no data rows (header only)")
    meta["recorded_source"] = meta.get("source")
    meta.update(source=where, format="phonenav")
    meta.setdefault("device", None)
    meta.setdefault("platform", None)
    temp = arr[:, 7] if len(cols) > 7 else None
    imu = ImuData(arr[:, 0], arr[:, 1:4], arr[:, 4:7], temp, meta)
    imu.meta.setdefault("rates_hz", {"accel": imu.rate_hz, "gyro": imu.rate_hz})
    return imu


# --- detection ---------------------------------------------------------------------------------


def _detect(files: _Files) -> tuple[str, str | None]:
    """(format, main file) from file names and header content."""
    names = files.names
    low = {n: os.path.basename(n).lower() for n in names}
    if any(low[n].endswith((".sqlite", ".sqlite3", ".db")) for n in names):
        return "sensorlogger", None
    data_files = [n for n in names if low[n].endswith((".csv", ".txt", ".json", ".tsv"))]
    if not data_files:
        raise RecordingError(files.label, "no CSV/JSON files found; " + _supported())
    heads = {}
    for n in data_files:
        try:
            heads[n] = files.head(n, 3)
        except OSError as exc:
            raise RecordingError(files.where(n), f"cannot read ({exc})") from None
    for n in data_files:
        if heads[n] and heads[n][0].startswith(_MAGIC):
            return "phonenav", n
    if any(low[n].endswith(".json") and heads[n] and heads[n][0].lstrip().startswith("[") and
           '"sensor"' in files.text(n)[:2000] for n in data_files):
        return "sensorlogger", None
    if any(h and h[0].replace(" ", "").lower().startswith("time,seconds_elapsed") for h in heads.values()) or \
            files.find("Metadata.csv") and files.find("Gyroscope.csv", "TotalAcceleration.csv", "Accelerometer.csv"):
        return "sensorlogger", None
    if files.find("meta/device.csv", "meta/time.csv") or any(
            h and h[0].startswith('"Time (s)"') for h in heads.values()):
        return "phyphox", None
    csvs = [n for n in data_files if not low[n].endswith(".json")]
    if not csvs:
        raise RecordingError(files.label, "JSON is not a Sensor Logger JSON export (an array of sensor objects); "
                             + _supported())
    if len(csvs) > 1:
        sensors = [n for n in csvs if _sensor_of(n)]
        if sensors:
            return "persensor", None
    if len(csvs) == 1:
        n = csvs[0]
        h = " ".join(heads[n][:2])
        cells = [c.strip().strip('"').lower() for c in re.split(r"[;,\t]", heads[n][0])] if heads[n] else []
        if re.search(r"\bgFx\b", h) or ("ax" in cells and "at" in cells):
            return "physicstoolbox", n
        if "ACCELEROMETER X" in h or "Time since start in ms" in h:
            return "androsensor", n
        if len(cells) == 4 and cells[1:] == ["x", "y", "z"]:
            return "persensor", None
        if "time (s)" in cells and _sensor_of(n) and not any("gyro" in c for c in cells):
            return "phyphox", None
        return "generic", n
    raise RecordingError(files.label, "unknown format: cannot find the recording files; " + _supported())


def read_recording(path, *, fmt: str | None = None, rate_hz: float | None = None, columns=None, units=None,
                   platform: str | None = None, gaps: str = "error", max_gap: float | None = None) -> ImuData:
    """Read a phone IMU recording into one validated :class:`ImuData` (SI, Android axes, f with gravity).

    ``path`` is a folder, a ``.zip``, a single CSV/JSON file, or a list of files (one per sensor). The
    format (see :data:`FORMATS`) is detected from file names and headers unless ``fmt`` is given.
    ``rate_hz``: sample rate when there is no time column, else the rate of the common time base.
    ``columns``: roles of a plain CSV's columns, e.g. ``"t,ax,ay,az,gx,gy,gz"`` (in file order, '-' skips)
    or ``{"ax": "AccX", ...}``. ``units``: e.g. ``{"accel": "g", "gyro": "deg/s", "time": "ms"}`` or
    ``"accel=g,gyro=deg/s"``. ``platform``: 'ios'/'android' override (Sensor Logger sign convention).
    ``gaps``: 'error' refuses data with gaps > ``max_gap`` (default 5 median intervals); 'longest'
    keeps the longest gap-free piece. Raises :class:`RecordingError` naming the file and the problem.
    """
    where = " + ".join(map(os.fspath, path)) if isinstance(path, (list, tuple)) else os.fspath(path)
    if isinstance(units, str):
        try:
            units = dict(kv.split("=", 1) for kv in units.replace(" ", "").split(",") if kv)
        except ValueError:
            raise RecordingError(where, f"bad units option {units!r} (want e.g. accel=g,gyro=deg/s,time=ms)") from None
    if units and set(units) - {"accel", "gyro", "time"}:
        raise RecordingError(where, f"unknown units key(s) {sorted(set(units) - {'accel', 'gyro', 'time'})}; "
                                    "use accel, gyro, time")
    if gaps not in ("error", "longest"):
        raise RecordingError(where, f"gaps must be 'error' or 'longest', not {gaps!r}")
    if fmt is not None and fmt not in FORMATS:
        raise RecordingError(where, f"unknown format {fmt!r}; " + _supported())
    opts = {"rate_hz": rate_hz, "columns": columns, "units": units, "platform": platform, "gaps": gaps,
            "max_gap": max_gap}
    files = _Files(path)
    try:
        return _dispatch(files, fmt, opts)
    finally:
        files.close()


def _dispatch(files: _Files, fmt: str | None, opts: dict) -> ImuData:
    if files.kind in ("file", "files"):
        for n in files.names:
            if os.path.getsize(files.where(n)) == 0:
                raise RecordingError(files.where(n), "file is empty")
    single = ("phonenav", "generic", "androsensor", "physicstoolbox")
    main = None
    if opts["columns"] is not None and fmt in (None, "generic"):
        fmt = "generic"
    if fmt is None or fmt in single:
        dfmt, main = _detect(files)
        fmt = fmt or dfmt
        if main is None and fmt in single:
            csvs = [n for n in files.names if n.lower().endswith((".csv", ".txt", ".tsv"))]
            if len(csvs) != 1:
                raise RecordingError(files.label, f"format {fmt} is one CSV file; found {len(csvs)} files")
            main = csvs[0]
    if fmt == "phonenav":
        return _read_phonenav(files, main, opts)
    if fmt == "phyphox":
        return _read_phyphox(files, opts)
    if fmt == "sensorlogger":
        return _read_sensorlogger(files, opts)
    if fmt == "persensor":
        names = [n for n in files.names if n.lower().endswith((".csv", ".txt"))]
        return _read_persensor(files, names, opts)
    return _read_table_format(files, main, fmt, opts)


# ---------------------------------------------------------------------------------------------
# Writers
# ---------------------------------------------------------------------------------------------


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, (set, frozenset)):
        return sorted(_jsonable(v) for v in obj)
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    if hasattr(obj, "__dataclass_fields__"):
        import dataclasses

        return _jsonable(dataclasses.asdict(obj))
    return obj


def write_json(path, obj) -> None:
    """Write ``obj`` as indented JSON (numpy arrays/scalars and dataclasses converted; NaN -> null)."""
    path = os.fspath(path)
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w") as fh:
        json.dump(_jsonable(obj), fh, indent=2)
        fh.write("\n")


def _streams_of(imu: ImuData, streams: dict | None):
    s = streams or {}
    ta, a = s.get("accel", (imu.t, imu.accel))
    tg, w = s.get("gyro", (imu.t, imu.gyro))
    return np.asarray(ta, float), np.asarray(a, float), np.asarray(tg, float), np.asarray(w, float)


class _Out:
    """Write named text files into a folder or a zip."""

    def __init__(self, path: str):
        import zipfile

        self.path = path
        self.zip = zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) if path.lower().endswith(".zip") else None
        if self.zip is None:
            os.makedirs(path, exist_ok=True)

    def write(self, name: str, text: str) -> None:
        if self.zip is not None:
            self.zip.writestr(name, text)
        else:
            full = os.path.join(self.path, name)
            os.makedirs(os.path.dirname(full), exist_ok=True)
            with open(full, "w", newline="") as fh:
                fh.write(text)

    def close(self) -> None:
        if self.zip is not None:
            self.zip.close()


def _fmt_rows(cols: list[np.ndarray], fmt: str, delim: str = ",") -> str:
    """Rows of ``fmt``-formatted numbers (one C-level % over the whole array)."""
    arr = np.column_stack(cols)
    row = delim.join([fmt] * arr.shape[1]) + "\n"
    return (row * arr.shape[0]) % tuple(arr.ravel().tolist())


def _java_sci(text: str) -> str:
    """'1.531604165E-02' -> '1.531604165E-2' (Java DecimalFormat 0.000000000E0)."""
    return text.replace("E+0", "E").replace("E-0", "E-").replace("E+", "E")


def write_recording(path, imu: ImuData, fmt: str = "phonenav", *, streams: dict | None = None,
                    start_time_unix: float = 1.7e9, device: str | None = None, platform: str = "android") -> None:
    """Write ``imu`` as ``fmt``: 'phonenav' (a .csv file, or a folder holding imu.csv; exact round trip),
    'phyphox' (zip or folder: Accelerometer.csv + Gyroscope.csv + meta/, as the app exports a simple
    experiment) or 'sensorlogger' (zip or folder: TotalAcceleration.csv, Gyroscope.csv, Metadata.csv;
    Android layout). ``streams={"accel": (t, xyz), "gyro": (t, xyz)}`` gives separately clocked streams
    for the app formats (default: ``imu.t`` for both)."""
    path = os.fspath(path)
    if fmt == "phonenav":
        meta = dict(imu.meta)
        meta["units"] = {"t": "s", "accel": "m/s^2", "gyro": "rad/s", "temperature": "degC"}
        meta.setdefault("rate_hz", imu.rate_hz)
        header = _MAGIC + " " + json.dumps(_jsonable(meta), separators=(",", ":")) + "\n"
        names = "t,ax,ay,az,gx,gy,gz" + (",temperature" if imu.temperature is not None else "")
        cols = [imu.t, imu.accel, imu.gyro] + ([imu.temperature] if imu.temperature is not None else [])
        body = _fmt_rows(cols, "%.17g")
        if not path.lower().endswith(".csv"):
            os.makedirs(path, exist_ok=True)
            path = os.path.join(path, "imu.csv")
        else:
            os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        with open(path, "w", newline="") as fh:
            fh.write(header + names + "\n" + body)
        return
    ta, a, tg, w = _streams_of(imu, streams)
    if fmt == "phyphox":
        out = _Out(path)
        ios = platform == "ios"
        for name, t, xyz, label, unit in (("Accelerometer", ta, a, "Acceleration", "m/s^2"),
                                          ("Gyroscope", tg, w, "Gyroscope", "rad/s")):
            axes = [f"{ax.upper()} ({unit})" if ios else f"{label} {ax} ({unit})" for ax in "xyz"]
            head = ",".join(f'"{h}"' for h in ["Time (s)"] + axes) + "\n"
            out.write(f"{name}.csv", head + _java_sci(_fmt_rows([t, xyz], "%.9E")))
        model, brand = (device or ("iPhone13,4" if ios else "Pixel 7")), ("Apple" if ios else "Google")
        rows = [("version", "1.1.16"), ("build", "11183"), ("fileFormat", "1.17"), ("deviceModel", model),
                ("deviceBrand", brand), ("deviceRelease", "17.4" if ios else "14")]
        out.write("meta/device.csv", '"property","value"\n' + "".join(f'"{k}","{v}"\n' for k, v in rows))
        import time as _time_mod

        text = _time_mod.strftime("%Y-%m-%d %H:%M:%S", _time_mod.gmtime(start_time_unix)) + ".000 UTC+00:00"
        out.write("meta/time.csv", '"event","experiment time","system time","system time text"\n'
                  f'"START",0.000000000000000E0,{_java_sci(f"{start_time_unix:.15E}")},"{text}"\n')
        out.close()
        return
    if fmt == "sensorlogger":
        out = _Out(path)
        t0 = min(ta[0], tg[0])
        epoch_ns = int(round(start_time_unix * 1e9))
        for name, t, xyz in (("TotalAcceleration", ta, a), ("Gyroscope", tg, w)):
            ns = epoch_ns + np.round((t - t0) * 1e9).astype(np.int64)
            vals = np.column_stack([(ns - epoch_ns) * 1e-9 + 0.011, xyz[:, ::-1]]).tolist()
            body = ("%d,%r,%r,%r,%r\n" * len(ns)) % tuple(v for k, r in zip(ns.tolist(), vals) for v in (k, *r))
            out.write(f"{name}.csv", "time,seconds_elapsed,z,y,x\n" + body)
        rate_ms = 1000.0 / _rate(ta)
        out.write("Metadata.csv", "version,device name,recording epoch time,recording time,recording timezone,"
                  "platform,appVersion,device id,sensors,sampleRateMs,standardisation\n"
                  f"3,{device or 'SM-S926U1'},{epoch_ns // 1_000_000},2024-02-11_15-02-01,UTC,android,1.28,"
                  f"phonenav,TotalAcceleration|Gyroscope,{rate_ms:.0f},false\n")
        out.close()
        return
    raise RecordingError(path, f"cannot write format {fmt!r} (phonenav, phyphox, sensorlogger)")


def read_profile(path):
    """A :class:`phonenav.imu.SensorProfile` from a JSON file (written by :func:`write_profile`)."""
    from .imu import SensorProfile

    path = os.fspath(path)
    try:
        with open(path) as fh:
            d = json.load(fh)
    except json.JSONDecodeError as exc:
        raise RecordingError(path, f"not valid JSON ({exc.msg} at line {exc.lineno})") from None
    if not isinstance(d, dict):
        raise RecordingError(path, "a sensor profile must be a JSON object")
    if hasattr(SensorProfile, "from_dict"):
        try:
            return SensorProfile.from_dict(d)
        except (TypeError, ValueError, KeyError) as exc:
            raise RecordingError(path, f"bad sensor profile ({exc})") from None
    known = set(SensorProfile.__dataclass_fields__)
    unknown = sorted(set(d) - known)
    if unknown:
        raise RecordingError(path, f"unknown sensor profile field(s): {', '.join(unknown)}")
    return SensorProfile(**d)


def write_profile(path, profile) -> None:
    """Write a :class:`phonenav.imu.SensorProfile` as JSON."""
    write_json(path, profile.to_dict() if hasattr(profile, "to_dict") else profile)


def write_truth(path, truth) -> None:
    """Write a :class:`phonenav.motion.Truth` (or a dict of arrays): ``.npz`` (exact) or ``.json``."""
    path = os.fspath(path)
    if hasattr(truth, "__dataclass_fields__"):
        d = {k: getattr(truth, k) for k in truth.__dataclass_fields__}
    else:
        d = dict(truth)
    if path.lower().endswith(".npz"):
        arrays = {k: np.asarray(v) for k, v in d.items() if k != "meta"}
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        np.savez(path, meta=np.array(json.dumps(_jsonable(d.get("meta", {})))), **arrays)
    else:
        write_json(path, d)


def read_truth(path) -> dict:
    """A dict of the arrays (and ``meta``) written by :func:`write_truth`."""
    path = os.fspath(path)
    if path.lower().endswith(".npz"):
        with np.load(path) as z:
            d = {k: z[k] for k in z.files if k != "meta"}
            d["meta"] = json.loads(str(z["meta"])) if "meta" in z.files else {}
        return d
    with open(path) as fh:
        d = json.load(fh)
    return {k: (v if k == "meta" else np.asarray(v, float)) for k, v in d.items()}
