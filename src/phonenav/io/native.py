"""phonenav's own format: a CSV whose first line is ``# phonenav-recording {json meta}``, then
``t,ax,ay,az,gx,gy,gz[,temperature]`` in SI (s, m/s^2, rad/s, degC); an exact round trip."""

from __future__ import annotations

import io
import json

import numpy as np

from ..data import ImuData, RecordingError
from .files import Files
from .options import ReadOptions

NAME = "phonenav"
DESCRIPTION = "phonenav's own CSV (commented JSON header), file or folder"
DATA_SUFFIXES = (".csv", ".txt", ".json", ".tsv")


def _main(files: Files) -> str | None:
    for n in files.names:
        if n.lower().endswith(DATA_SUFFIXES):
            head = files.head(n, 1)
            if head and head[0].startswith(_MAGIC):
                return n
    return None


def detect(files: Files) -> int:
    """Score of the input being a phonenav recording (see :mod:`phonenav.io.registry`).

    Args:
        files: the input's files.
    """
    return 95 if _main(files) else 0


def read(files: Files, opts: ReadOptions) -> ImuData:
    """Read a phonenav recording (the file with the magic first line, or the input's one CSV).

    Args:
        files: the input's files.
        opts: the reader options (nothing in them applies: the file is self-describing).
    """
    from .tables import single_csv  # noqa: PLC0415

    return _read_phonenav(files, _main(files) or single_csv(files, NAME))


_MAGIC = "# phonenav-recording"


def _read_phonenav(files: Files, name: str) -> ImuData:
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
