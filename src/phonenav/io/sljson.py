"""Sensor Logger's JSON export (one array of ``{"sensor": ..., "time": "...", ...}`` objects, every
value a string) as one :class:`~phonenav.io.table._Table` per sensor.

A 2-hour 400 Hz export is ~0.9 GB of JSON: it is read as a stream, a few MB of text at a time,
each slice parsed by ``json.loads`` and each sensor's values converted to float columns every
:data:`CHUNK_ROWS` records, so neither the text nor millions of Python objects are held. Anything
unusual (not valid JSON, nested values, a non-numeric cell after the first chunk) is left to the
whole-text path, which gives the same tables or the same error (tests/test_io_memory.py).
"""

from __future__ import annotations

import codecs
import json
import re

import numpy as np

from .files import Files, _utf16
from .profile import check_json_depth
from .table import _Table

CHUNK_ROWS = 16_384
"""Records of one sensor converted to columns at a time (a sensor with fewer keeps its strings)."""
READ_BYTES = 4 << 20
"""Bytes of the file decoded and parsed at a time."""
_SEPARATOR = re.compile(r"\}[ \t\n\r]*,[ \t\n\r]*\{")
_LEAD = re.compile(r"[ \t\n\r]*,[ \t\n\r]*")


class _Unusual(Exception):
    """The file needs the whole-text path."""


def json_tables(files: Files, name: str) -> dict | tuple:
    """Sensor name (lower) -> (None, _Table) of a Sensor Logger JSON export; ``(where, problem)``
    when the file is not one.

    Args:
        files: the input's files.
        name: the JSON file's name in ``files``.
    """
    where = files.where(name)
    try:
        return _streamed(files, name, where)
    except _Unusual:
        return _whole_text(files, name, where)


def _whole_text(files: Files, name: str, where: str) -> dict | tuple:
    """The JSON parsed whole (small or unusual files): the reference semantics."""
    text = files.text(name)
    check_json_depth(text, where)
    try:
        recs = json.loads(text)
    except json.JSONDecodeError as exc:
        return where, f"not valid JSON ({exc.msg} at line {exc.lineno})"
    except (RecursionError, ValueError) as exc:
        return where, f"not valid JSON ({type(exc).__name__})"
    del text
    if not isinstance(recs, list) or not recs or not isinstance(recs[0], dict) or "sensor" not in recs[0]:
        return where, "JSON is not an array of sensor objects (Sensor Logger JSON export)"
    groups: dict = {}
    for k, r in enumerate(recs):
        if not isinstance(r, dict):
            return where, f"JSON element {k + 1} is not an object (Sensor Logger JSON export)"
        groups.setdefault(str(r.get("sensor", "")).lower(), []).append((k + 1, r))
    out = {}
    for sensor, rows in groups.items():
        keys = [k for k in rows[0][1] if k != "sensor"]
        data = np.array([[str(r.get(k, "")) for k in keys] for _, r in rows], dtype=str).reshape(len(rows), len(keys))
        out[sensor] = (None, _Table(f"{where} [{rows[0][1].get('sensor')}]", keys, data,
                                    np.array([i for i, _ in rows]), []))
    return out


def _decoder(files: Files, name: str):
    codec = _utf16(files.head_bytes(name)[:4])
    if codec:
        raise _Unusual  # rare: the whole-text path decodes UTF-16 exactly as for the other files
    return codecs.getincrementaldecoder("utf-8-sig")(errors="strict")


def _texts(files: Files, name: str):
    """The file's text in slices of about :data:`READ_BYTES` (strict UTF-8; else _Unusual)."""
    dec = _decoder(files, name)
    with files.open(name) as fh:
        while True:
            data = fh.read(READ_BYTES)
            try:
                text = dec.decode(data, final=not data)
            except UnicodeDecodeError:
                raise _Unusual from None
            yield text, not data
            if not data:
                return


def _records(files: Files, name: str):
    """Lists of the array's elements, in order, parsed a slice at a time."""
    buf, started = "", False
    for text, last in _texts(files, name):
        buf += text
        if not started:
            stripped = buf.lstrip(" \t\n\r")
            if not stripped:
                continue
            if stripped[0] != "[":
                raise _Unusual
            buf, started = stripped[1:], True
        if last:
            yield _loads("[" + buf)
            return
        cut = _last_separator(buf)
        if cut is None:
            if len(buf) > 16 * READ_BYTES:
                raise _Unusual  # one huge element: not a Sensor Logger export
            continue
        yield _loads("[" + buf[:cut + 1] + "]")
        m = _LEAD.match(buf, cut + 1)
        buf = buf[m.end():]
    raise _Unusual  # empty file


def _last_separator(buf: str) -> int | None:
    """Index of the '}' of the last ``}, {`` between two elements in ``buf``."""
    k = len(buf)
    for _ in range(8):
        k = buf.rfind("}", 0, k)
        if k < 0:
            return None
        if _SEPARATOR.match(buf, k):
            return k
    return None


def _loads(text: str) -> list:
    try:
        recs = json.loads(text)
    except (ValueError, RecursionError):
        raise _Unusual from None
    return recs


class _Group:
    """One sensor's records (JSON objects or SQLite rows): their strings until :data:`CHUNK_ROWS`,
    then float columns; :meth:`table` is the table the strings would give."""

    def __init__(self, label: str, keys: list):
        self.label, self.keys = label, keys
        self.rows: list = []
        self.pending: list = []  # line numbers of the held rows
        self.lines: list = []  # line numbers of the converted rows, an array per chunk
        self.floats: list = []
        self.ints: dict = {j: [] for j in range(len(keys))}
        self.texts: dict = {}
        self.chunks = 0

    def add(self, line: int, r: dict) -> None:
        """Add record ``r`` (a JSON object) found at element ``line``."""
        vals = []
        for k in self.keys:
            v = r.get(k, "")
            if type(v) is not str:
                if isinstance(v, (dict, list)):
                    raise _Unusual  # nested values: the whole-text path checks their depth
                v = str(v)
            vals.append(v)
        self.add_values(line, vals)

    def add_values(self, line: int, vals: list) -> None:
        """Add one row of strings (one per key) found at ``line``."""
        self.rows.append(vals)
        self.pending.append(line)
        if len(self.rows) >= CHUNK_ROWS:
            self.flush()

    def add_numbers(self, first_line: int, cols: list) -> None:
        """Add a chunk of rows whose every cell is a Python int or float (an SQLite row), one list
        per column, found from ``first_line`` on: converted directly, as their strings would be
        (``float(repr(x)) == x``; integers are exact)."""
        self.flush()
        out = np.empty((len(cols[0]), len(self.keys)))
        for j, col in enumerate(cols):
            out[:, j] = np.array(col, dtype=float)
            if j in self.ints:
                if all(type(v) is int for v in col):
                    self.ints[j].append(np.array(col, dtype=np.int64))
                else:
                    del self.ints[j]
        self.floats.append(out)
        self.lines.append(np.arange(first_line, first_line + out.shape[0], dtype=np.int64))
        self.chunks += 1

    def flush(self) -> None:
        """Convert the held rows to columns as the text path's _num/_ints would read them."""
        if not self.rows:
            return
        cols = list(zip(*self.rows)) if self.keys else []
        out = np.full((len(self.rows), len(self.keys)), np.nan)
        for j, values in enumerate(cols):
            col = np.array(values, dtype=str)
            if j in self.texts:
                self.texts[j].append(col)
                continue
            try:
                out[:, j] = np.where(col == "", "nan", col).astype(float)
            except ValueError:
                if self.chunks:
                    raise _Unusual from None  # junk after the first chunk: the text path names it
                self.texts[j] = [col]
                self.ints.pop(j, None)
                continue
            if j in self.ints:
                exact = None
                if np.char.isdigit(np.char.lstrip(col, "-")).all():
                    try:
                        exact = col.astype(np.int64)
                    except (ValueError, OverflowError):
                        pass
                if exact is None:
                    del self.ints[j]
                else:
                    self.ints[j].append(exact)
        self.floats.append(out)
        self.lines.append(np.array(self.pending, np.int64))
        self.rows, self.pending = [], []
        self.chunks += 1

    def table(self) -> _Table:
        if not self.chunks:  # small: strings, exactly as the whole-text path
            data = np.array(self.rows, dtype=str).reshape(len(self.rows), len(self.keys))
            return _Table(self.label, self.keys, data, np.array(self.pending), [])
        self.flush()
        texts = {j: np.concatenate(v) for j, v in self.texts.items()}
        lines, self.lines = np.concatenate(self.lines), None
        floats, self.floats = np.concatenate(self.floats), None
        return _Table(self.label, self.keys, None, lines, [], floats=floats,
                      ints={j: np.concatenate(v) for j, v in self.ints.items()}, ints_exact=True, texts=texts)


def _streamed(files: Files, name: str, where: str) -> dict:
    groups: dict = {}
    k = 0
    first = True
    for recs in _records(files, name):
        if first and (not recs or not isinstance(recs[0], dict) or "sensor" not in recs[0]):
            raise _Unusual
        first = False
        for r in recs:
            k += 1
            if not isinstance(r, dict):
                raise _Unusual
            sensor = str(r.get("sensor", "")).lower()
            g = groups.get(sensor)
            if g is None:
                g = groups[sensor] = _Group(f"{where} [{r.get('sensor')}]", [key for key in r if key != "sensor"])
            g.add(k, r)
        del recs
    if first:
        raise _Unusual
    return {sensor: (None, g.table()) for sensor, g in groups.items()}
