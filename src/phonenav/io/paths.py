"""Never write over what was read: output paths checked against the inputs before anything is written."""

from __future__ import annotations

import os

from ..data import RecordingError


def _real(path) -> str:
    return os.path.realpath(os.path.abspath(os.fspath(path)))


def _inside(child: str, parent: str) -> bool:
    try:
        return os.path.commonpath([child, parent]) == parent
    except ValueError:  # different drives
        return False


def _looks_like_recording(path: str) -> bool:
    """Whether an existing path holds data a user would not want overwritten (a recording or export)."""
    if os.path.isdir(path):
        return any(not n.startswith(".") for n in os.listdir(path))
    return os.path.isfile(path) and os.path.getsize(path) > 0 and path.lower().endswith(
        (".csv", ".zip", ".txt", ".tsv", ".json", ".sqlite", ".sqlite3", ".db"))


def check_output(out_path, inputs, option: str = "output", *, recording: bool = False, folder: bool = False) -> None:
    """Refuse to write ``out_path`` where it would destroy an input, or an existing recording.

    Refused: ``out_path`` is an input (after resolving symlinks), lies inside an input folder or
    zip (``rec.zip/x.json``, ``rec/Accelerometer.csv``), or an input lies inside ``out_path``
    (writing a folder over it); with ``recording=True``, any existing non-empty recording file or
    folder (a recording is never overwritten silently); with ``folder=True``, an existing file
    where a folder is to be written.

    Args:
        out_path: the path to write, or None (nothing to check).
        inputs: the paths that were (or will be) read; None entries are ignored.
        option: how the user named the output (e.g. ``--json``), for the message.
        recording: ``out_path`` is a recording (never overwrite an existing one).
        folder: ``out_path`` is a folder to write into (an existing plain file is refused).

    Raises:
        RecordingError: one line naming the output and the reason.
    """
    if out_path is None:
        return
    out = _real(out_path)
    shown = os.fspath(out_path)
    for src in inputs or ():
        if src is None:
            continue
        for one in (src if isinstance(src, (list, tuple)) else [src]):
            inp = _real(one)
            if out == inp:
                raise RecordingError(shown, f"{option} would overwrite the input {os.fspath(one)}; choose another path")
            if _inside(out, inp):
                raise RecordingError(shown, f"{option} lies inside the input {os.fspath(one)}; choose a path outside it")
            if _inside(inp, out):
                raise RecordingError(shown, f"{option} would write over the folder holding the input {os.fspath(one)}")
    if folder and os.path.exists(out) and not os.path.isdir(out):
        raise RecordingError(shown, f"{option} must be a folder, but a file of that name exists")
    if recording and _looks_like_recording(out):
        raise RecordingError(shown, f"{option}: a recording already exists there; remove it or choose another path "
                                    "(recordings are never overwritten)")


def check_outputs(inputs, outputs: dict, *, recordings=(), folders=()) -> None:
    """:func:`check_output` for each named output; the first problem raises.

    Args:
        inputs: the paths read (None entries ignored).
        outputs: option name -> path (None entries ignored), e.g. ``{"--json": args.json}``.
        recordings: option names whose outputs are recordings (never overwrite an existing one).
        folders: option names whose outputs are folders.
    """
    for option, path in outputs.items():
        check_output(path, inputs, option, recording=option in recordings, folder=option in folders)
