"""The one table of formats: it drives detection, ``--format`` and :func:`read_recording`.

Each entry is a :class:`Reader`: a name, a description, ``detect(files) -> score`` and
``read(files, options) -> ImuData``. Detection asks every reader for its score and takes the
highest; scores mirror how specific the evidence is (a SQLite file or phonenav's magic line beats
a ``time,seconds_elapsed`` header, which beats file names, which beat "one CSV": 10). To add a
reader, write a module with ``detect`` and ``read`` and add one line to :data:`READERS`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable

from ..data import ImuData, RecordingError
from . import native, persensor, phyphox, sensorlogger, tables, xsens, ximu
from .files import Files
from .options import ReadOptions


@dataclass(frozen=True)
class Reader:
    """One format family in the registry.

    Attributes:
        name: the ``--format`` value.
        description: one line for ``--help`` and messages.
        detect: ``detect(files) -> int`` score, 0 when the input is not this format.
        read: ``read(files, options) -> ImuData``.
    """

    name: str
    description: str
    detect: Callable[[Files], int]
    read: Callable[[Files, ReadOptions], ImuData]


READERS: tuple[Reader, ...] = (
    Reader(native.NAME, native.DESCRIPTION, native.detect, native.read),
    Reader(phyphox.NAME, phyphox.DESCRIPTION, phyphox.detect, phyphox.read),
    Reader(sensorlogger.NAME, sensorlogger.DESCRIPTION, sensorlogger.detect, sensorlogger.read),
    Reader(xsens.NAME, xsens.DESCRIPTION, xsens.detect, xsens.read),
    Reader(ximu.NAME, ximu.DESCRIPTION, ximu.detect, ximu.read),
    Reader("generic", tables.DESCRIPTIONS["generic"], tables.detect_generic, tables.reader("generic")),
    Reader(persensor.NAME, persensor.DESCRIPTION, persensor.detect, persensor.read),
    Reader("androsensor", tables.DESCRIPTIONS["androsensor"], tables.detect_androsensor, tables.reader("androsensor")),
    Reader("physicstoolbox", tables.DESCRIPTIONS["physicstoolbox"], tables.detect_physicstoolbox,
           tables.reader("physicstoolbox")),
)
BY_NAME = {r.name: r for r in READERS}
FORMATS = {r.name: r.description for r in READERS}
"""Format name -> one-line description."""

_DATA_SUFFIXES = (".csv", ".txt", ".json", ".tsv", ".sqlite", ".sqlite3", ".db")


def detect(files: Files) -> Reader:
    """The reader with the highest score for ``files``; RecordingError when none claims them.

    Args:
        files: the input's files.
    """
    supported = "supported: " + ", ".join(FORMATS)
    if not any(n.lower().endswith(_DATA_SUFFIXES) for n in files.names):
        raise RecordingError(files.label, "no CSV/JSON files found; " + supported)
    scores = [(r.detect(files), -k, r) for k, r in enumerate(READERS)]
    best, _, reader = max(scores, key=lambda s: s[:2])
    if best > 0:
        return reader
    if any(n.lower().endswith(".json") for n in files.names):
        raise RecordingError(files.label, "JSON is not a Sensor Logger JSON export (an array of sensor objects); "
                             + supported)
    raise RecordingError(files.label, "unknown format: cannot find the recording files; " + supported)


def read_recording(path, options: ReadOptions | None = None, **fields) -> ImuData:
    """Read a phone IMU recording into one validated :class:`ImuData` (SI, Android axes, f with gravity).

    The format (see :data:`FORMATS`) is detected from file names and headers unless
    ``options.fmt`` is given. Units are read from headers and checked against physics (median
    |f| ~ 9.81 m/s^2 at rest); separately clocked streams are linearly interpolated onto one
    time base.

    Args:
        path: a folder, a ``.zip``, a single CSV/JSON/SQLite file, or a list of files (one per sensor).
        options: :class:`ReadOptions` (default: everything as the file says).
        fields: :class:`ReadOptions` fields given directly (override ``options``), e.g. ``fmt="phyphox"``.

    Raises:
        RecordingError: naming the file and the problem, in one line.
    """
    from .outputs import as_path

    path = [as_path(p) for p in path] if isinstance(path, (list, tuple)) else as_path(path)  # str, bytes, PathLike
    where = " + ".join(path) if isinstance(path, list) else path
    opts = options or ReadOptions()
    if fields:
        try:
            opts = opts.with_(**fields)
        except TypeError as exc:
            raise TypeError(f"read_recording: {exc}") from None
    opts = opts.checked(where, FORMATS)
    files = Files(path)
    try:
        return _dispatch(files, opts)
    finally:
        files.close()


def _dispatch(files: Files, opts: ReadOptions) -> ImuData:
    if files.kind in ("file", "files"):
        for n in files.names:
            if files.size(n) == 0:
                raise RecordingError(files.where(n), "file is empty")
    fmt = opts.fmt
    if opts.columns is not None and fmt in (None, "generic"):
        fmt = "generic"
    reader = BY_NAME[fmt] if fmt is not None else detect(files)
    return reader.read(files, opts)
