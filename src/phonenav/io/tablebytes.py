"""Delimited tables parsed from the file's bytes: the lines found with numpy, the body parsed by
pandas in place (no decoded text, no list of lines), for files whose body is all numbers or numbers
plus text columns (dates). Whatever this cannot read exactly as :func:`phonenav.io.table._parse_text`
would (odd line breaks, quotes around text columns, ragged rows) is left to that text path: the
table, the warnings and the errors are the same either way (tests/test_io_memory.py)."""

from __future__ import annotations

import io

import numpy as np

from ..data import Notice
from .table import _DECIMAL_COMMA, _NAN_TEXT, _is_num, _sniff, _split_rows, _Table

KEEP_TEXT_BYTES = 1 << 20
"""Bodies up to this size parsed from bytes keep their text (for :func:`_strings`); larger ones do not."""
_SCAN_BYTES = 1 << 24
_BREAKS = (b"\x0b", b"\x0c", b"\x1c", b"\x1d", b"\x1e")  # line breaks to str.splitlines besides \r, \n
_WHITESPACE = np.zeros(256, bool)
_WHITESPACE[[9, 10, 11, 12, 13, 28, 29, 30, 31, 32]] = True
_WHITESPACE[128:] = True  # non-ASCII first bytes (NBSP, ...) are checked in Python


class _ByteSpan(io.RawIOBase):
    """A read-only stream over a slice of a bytes object (no copy; pandas reads it in chunks)."""

    def __init__(self, data: bytes, start: int, stop: int):
        self._view = memoryview(data)[start:stop]
        self._pos = 0

    def readable(self) -> bool:
        return True

    def readinto(self, b) -> int:
        n = min(len(b), len(self._view) - self._pos)
        b[:n] = self._view[self._pos:self._pos + n]
        self._pos += n
        return n


def _line_bounds(raw: bytes, start: int) -> tuple[np.ndarray, np.ndarray]:
    """(start, end) byte offsets of each line of ``raw`` from ``start`` (end excludes '\r\n' / '\n')."""
    buf = np.frombuffer(raw, np.uint8)
    nl = [np.flatnonzero(buf[k:k + _SCAN_BYTES] == 10) + k for k in range(start, len(raw), _SCAN_BYTES)]
    nl = np.concatenate(nl) if nl else np.empty(0, np.int64)
    starts = np.concatenate([[start], nl + 1])
    ends = np.concatenate([nl, [len(raw)]])
    cr = (ends > starts) & (buf[np.maximum(ends - 1, 0)] == 13)
    return starts, ends - cr


def _parse_bytes(raw: bytes, where: str, header: bool) -> _Table | None:
    """:func:`_parse_text` for a file whose body is all numbers, on its bytes: the lines are found
    with numpy and the body is parsed by pandas in place; None when the file needs the text path
    (line breaks other than \n and \r\n, a non-numeric or ragged body, an empty file), which then
    gives the same table or the same error."""
    codec = "utf-8"
    if not raw:
        return None
    if not raw.isascii():
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError:
            codec, text = "latin-1", None
        if text is None and b"\x85" in raw or text is not None and ("\x85" in text or "\u2028" in text or "\u2029" in text):
            return None
        del text
    if any(b in raw for b in _BREAKS):
        return None
    if raw.count(b"\r") != raw.count(b"\r\n"):
        if b"\n" in raw:
            return None
        raw = raw.replace(b"\r", b"\n")  # old Mac line ends only
    start = 3 if codec == "utf-8" and raw.startswith(b"\xef\xbb\xbf") else 0
    starts, ends = _line_bounds(raw, start)

    def line(k: int) -> str:
        return raw[starts[k]:ends[k]].decode(codec)

    empty = ends == starts
    first = np.frombuffer(raw, np.uint8)[np.minimum(starts, len(raw) - 1)]
    keep = ~empty & (first != ord("#"))
    for k in np.flatnonzero(~empty & _WHITESPACE[first]):
        ln = line(k)
        keep[k] = bool(ln.strip()) and not ln.lstrip().startswith("#")
    kept = np.flatnonzero(keep)
    if kept.size == 0:
        return None
    lines = [line(k) for k in kept[:6]]
    d = _sniff(lines)
    top = _split_rows(lines[:3], d)
    warnings: list = []
    h: list[str] = []
    skip = 0
    if header:
        words = [sum(1 for c in r if c and not _is_num(c)) for r in top]
        skip = int(np.argmax(words))
        h = top[skip]
        skip += 1
        while h and not h[-1]:
            h = h[:-1]
        ncol = len(h)
    else:
        ncol = max(len(r) for r in top)
    body = kept[skip:]
    if body.size == 0:
        return None
    tail = _split_rows([line(k) for k in body[-2:]], d)
    last = tail[-1][:ncol] if len(tail[-1]) > ncol and not any(tail[-1][ncol:]) else tail[-1]
    if len(last) < ncol or (len(tail) > 1 and "" in last and "" not in tail[0]):
        warnings.append(Notice("truncated-row", f"{where}: dropped a truncated final row (line {body[-1] + 1})"))
        body = body[:-1]
        if body.size == 0:
            return None
    comma = d != "," and any(_DECIMAL_COMMA.match(c) for r in _split_rows([line(k) for k in body[:5]], d) for c in r)
    runs = np.flatnonzero(np.diff(body) != 1)
    if runs.size == 0:  # consecutive lines: one slice of the file
        data, a, b = raw, int(starts[body[0]]), int(ends[body[-1]])
    else:  # blank or comment lines between the data rows: join the runs (one copy)
        firsts, lasts = np.concatenate([[0], runs + 1]), np.concatenate([runs, [body.size - 1]])
        data = b"\n".join(raw[starts[body[i]]:ends[body[j]]] for i, j in zip(firsts, lasts))
        a, b = 0, len(data)
    parsed = _numeric_columns(io.BufferedReader(_ByteSpan(data, a, b), 1 << 20), d, comma, codec)
    texts, exact = None, False
    if parsed is None and _fields_match(raw, starts, body, d, ncol) and data.find(b'"', a, b) < 0:
        parsed = _mixed_columns(io.BufferedReader(_ByteSpan(data, a, b), 1 << 20), d, comma, codec, ncol)
        if parsed is not None:
            *parsed, texts = parsed
            exact = True
    if parsed is None or parsed[0].shape != (body.size, ncol):
        return None
    f, ints = parsed
    tab = _Table(where, h if header else [str(j) for j in range(ncol)], None, body + 1, warnings, floats=f,
                 delim=d, comma=comma, ints=ints, ints_exact=exact, texts=texts)
    if b - a <= KEEP_TEXT_BYTES:
        tab.text = data[a:b].decode(codec).replace("\r\n", "\n")
    return tab


def _fields_match(raw: bytes, starts: np.ndarray, body: np.ndarray, delim: str, ncol: int) -> bool:
    """Every body line has exactly ``ncol`` fields (``ncol - 1`` delimiters; the text path names a
    line that has not, or trims empty extra fields, so those files go there)."""
    if delim == " ":
        return False
    buf = np.frombuffer(raw, np.uint8)
    counts = np.zeros(starts.size, np.int64)
    for k in range(0, len(raw), _SCAN_BYTES):
        pos = np.flatnonzero(buf[k:k + _SCAN_BYTES] == ord(delim)) + k
        counts += np.bincount(np.searchsorted(starts, pos, side="right") - 1, minlength=starts.size)
    return bool((counts[body] == ncol - 1).all())


MIXED_CHUNK_ROWS = 100_000
"""Rows per chunk of the mixed (numbers + text columns) byte path."""


def _mixed_columns(stream, delim: str, comma: bool, codec: str, ncol: int):
    """A body of numbers and text columns (no quotes, ``ncol`` fields on every line) as
    (floats with NaN in the text columns, {column: int64} of the integer columns, {column: strings}
    of the text columns), or None. Each cell gets what the text path gives it: stripped, decimal
    comma replaced, converted by numpy; a column is text when its first chunk does not convert, and
    a later chunk that does not convert sends the file to the text path (which names the cell)."""
    import pandas as pd  # noqa: PLC0415

    floats, ints, texts = [], {}, {}
    int_ok = [True] * ncol
    reader = pd.read_csv(stream, sep=delim, header=None, dtype=str, keep_default_na=False, na_filter=False,
                         quoting=3, engine="c", encoding=codec, chunksize=MIXED_CHUNK_ROWS, skip_blank_lines=True)
    try:
        for c, df in enumerate(reader):
            if df.shape[1] != ncol:
                return None
            out = np.full((len(df), ncol), np.nan)
            for j in range(ncol):
                col = np.char.strip(np.char.strip(np.char.strip(df[j].to_numpy().astype(str)), '"'))
                if comma:
                    col = np.char.replace(col, ",", ".")
                if j in texts:
                    texts[j].append(col)
                    continue
                try:
                    out[:, j] = np.where(col == "", "nan", col).astype(float)
                except ValueError:
                    if c:
                        return None
                    texts[j] = [col]
                    continue
                if int_ok[j] and np.char.isdigit(np.char.lstrip(col, "-")).all():
                    try:
                        ints.setdefault(j, []).append(col.astype(np.int64))
                    except (ValueError, OverflowError):
                        int_ok[j] = False
                else:
                    int_ok[j] = False
            floats.append(out)
    except (ValueError, TypeError, OverflowError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError):
        return None
    if not floats:
        return None
    text_cols = {}
    for j, parts in texts.items():
        col = np.concatenate(parts)
        try:
            text_cols[j] = col.astype("S")  # 1 byte a character while it waits; decoded when read
        except UnicodeEncodeError:
            text_cols[j] = col
    return np.concatenate(floats), {j: np.concatenate(v) for j, v in ints.items() if int_ok[j]}, text_cols


def _numeric_columns(stream, delim: str, comma: bool, codec: str) -> tuple[np.ndarray, dict] | None:
    """An all-numeric body (a binary stream) as ((rows, cols) float array, {column: int64 values of
    columns of integer text}), or None when some cell is not a number (see :func:`_floats`)."""
    import warnings

    import pandas as pd  # noqa: PLC0415

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # DtypeWarning on mixed chunks: the column is refused below
            df = pd.read_csv(stream, sep=r"\s+" if delim == " " else delim, header=None, decimal="," if comma else ".",
                             quotechar='"', engine="c", keep_default_na=False, na_values=_NAN_TEXT,
                             skip_blank_lines=True, encoding=codec)
    except (ValueError, TypeError, OverflowError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError):
        return None
    kinds = [dt.kind for dt in df.dtypes]
    if any(k not in "iuf" for k in kinds):
        return None
    ints = {j: df.iloc[:, j].to_numpy() for j, k in enumerate(kinds) if k == "i"}
    with np.errstate(over="ignore"):
        f = df.to_numpy(dtype=float)
    del df
    return (f if f.ndim == 2 else f.reshape(-1, 1)), ints


