"""Never write over what was read: output paths checked against the inputs, and against each
other, before anything is read or computed.

Files are compared by identity (device and inode, as :func:`os.path.samefile`), not by name: a
hard link, a symlink or ``..`` that names an input is that input. Outputs are checked pairwise
too: two outputs on one path, or a file output where a folder output writes one of its own
files, would lose one of them.
"""

from __future__ import annotations

import errno
import fnmatch
import os
import stat

from ..data import RecordingError
from .outputs import as_path

#: Files looked at inside an input folder when comparing identities (a recording has a few).
_MAX_FOLDER_FILES = 10000


def _real(path) -> str:
    return os.path.realpath(os.path.abspath(as_path(path)))


def _inside(child: str, parent: str) -> bool:
    try:
        return os.path.commonpath([child, parent]) == parent
    except ValueError:  # different drives
        return False


def _ident(path: str):
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return (st.st_dev, st.st_ino)


def _idents_of(path: str) -> set:
    """(device, inode) of ``path`` and, for a folder, of the files inside it (depth <= 3)."""
    out = set()
    me = _ident(path)
    if me is None:
        return out
    out.add(me)
    if os.path.isdir(path):
        n = 0
        for root, dirs, files in os.walk(path):
            if root[len(path):].count(os.sep) >= 3:
                dirs[:] = []
            for f in files:
                i = _ident(os.path.join(root, f))
                if i is not None:
                    out.add(i)
                n += 1
                if n > _MAX_FOLDER_FILES:
                    return out
    return out


def _looks_like_recording(path: str) -> bool:
    """Whether an existing path holds data a user would not want overwritten (a recording or export)."""
    if os.path.isdir(path):
        return any(not n.startswith(".") for n in os.listdir(path))
    return os.path.isfile(path) and os.path.getsize(path) > 0 and path.lower().endswith(
        (".csv", ".zip", ".txt", ".tsv", ".json", ".sqlite", ".sqlite3", ".db"))


#: Extensions of files that hold data (recordings, exports, results).
_DATA_EXTENSIONS = (".csv", ".zip", ".txt", ".tsv", ".json", ".sqlite", ".sqlite3", ".db", ".npz", ".html", ".phyphox")


def _kind_clash(out: str, shown: str, option: str, want: str) -> None:
    """An existing data file of another kind than the output (a zip, CSV or SQLite file where JSON or
    HTML is to go) is not overwritten: the name is a slip, and the file may be a recording."""
    if not os.path.isfile(out):
        return
    have = os.path.splitext(out)[1].lower()
    if have in _DATA_EXTENSIONS and have != want:
        raise RecordingError(shown, f"{option}: an existing {have} file is there (a recording?); it is not "
                                    "overwritten with another kind of file; choose another path")
    with open(out, "rb") as fh:
        head = fh.read(16)
    if (head.startswith(b"PK\x03\x04") or head.startswith(b"SQLite format 3")) and want not in (".zip", ".sqlite", ".db"):
        raise RecordingError(shown, f"{option}: the file there is a zip or SQLite file (a recording?); it is not "
                                    "overwritten; choose another path")


def _writable_place(out: str, shown: str, option: str, folder: bool) -> None:
    """The output can be created: an existing output is a regular file (or folder, for a folder
    output), a device or a FIFO with a reader; otherwise its nearest existing ancestor is a
    writable folder."""
    if os.path.exists(out):
        mode = os.stat(out).st_mode
        if stat.S_ISDIR(mode):
            if not folder:
                raise RecordingError(shown, f"{option} is a folder; give a file name")
            if not os.access(out, os.W_OK | os.X_OK):
                raise RecordingError(shown, f"{option}: the folder is not writable")
            return
        if folder:
            raise RecordingError(shown, f"{option} must be a folder, but a file of that name exists")
        if stat.S_ISFIFO(mode):
            try:
                fd = os.open(out, os.O_WRONLY | os.O_NONBLOCK)
                os.close(fd)
            except OSError as exc:
                if exc.errno == errno.ENXIO:
                    raise RecordingError(shown, f"{option} is a FIFO that nobody reads") from None
                raise RecordingError(shown, f"{option}: cannot write ({exc.strerror or exc})") from None
            return
        if stat.S_ISCHR(mode):
            return
        if not stat.S_ISREG(mode):
            raise RecordingError(shown, f"{option} is neither a file nor a folder")
    parent = os.path.dirname(out)
    while parent and not os.path.exists(parent):
        up = os.path.dirname(parent)
        if up == parent:
            break
        parent = up
    if not os.path.isdir(parent):
        raise RecordingError(shown, f"{option}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise RecordingError(shown, f"{option}: the folder {parent} is not writable")


def check_output(out_path, inputs, option: str = "output", *, recording: bool = False, folder: bool = False,
                 must_exist_folder: bool = False, kind: str | None = None) -> None:
    """Refuse to write ``out_path`` where it would destroy an input, or an existing recording.

    Refused: ``out_path`` is an input (the same file by device and inode: a hard link, a
    symlink, another spelling), lies inside an input folder or zip (``rec.zip/x.json``,
    ``rec/Accelerometer.csv``, or a link to a file in it), or an input lies inside ``out_path``
    (writing a folder over it); with ``recording=True``, any existing non-empty recording file or
    folder (a recording is never overwritten silently); with ``folder=True``, an existing file
    where a folder is to be written; over an existing data file of another kind (JSON over a zip or a
    CSV: a slip that would destroy a recording); a place that cannot be written (a read-only folder,
    a file where a folder is needed, a folder where a file is needed, a FIFO nobody reads).

    Args:
        out_path: the path to write, or None (nothing to check).
        inputs: the paths that were (or will be) read; None entries are ignored.
        option: how the user named the output (e.g. ``--json``), for the message.
        recording: ``out_path`` is a recording (never overwrite an existing one).
        folder: ``out_path`` is a folder to write into (an existing plain file is refused).
        must_exist_folder: the folder that holds ``out_path`` must exist already (no folder is
            created for it).
        kind: the extension of what is written (``".json"``, ``".html"``, ``".csv"``): an existing
            data file with another extension is not overwritten (None: not checked).

    Raises:
        RecordingError: one line naming the output and the reason.
    """
    if out_path is None:
        return
    shown = as_path(out_path)
    out = _real(out_path)
    out_id = _ident(out)
    for src in inputs or ():
        if src is None:
            continue
        for one in (src if isinstance(src, (list, tuple)) else [src]):
            inp = _real(one)
            name = as_path(one)
            if out == inp or (out_id is not None and out_id == _ident(inp)):
                raise RecordingError(shown, f"{option} would overwrite the input {name}; choose another path")
            if _inside(out, inp) or (out_id is not None and os.path.isdir(inp) and out_id in _idents_of(inp)):
                raise RecordingError(shown, f"{option} lies inside the input {name}; choose a path outside it")
            if _inside(inp, out):
                raise RecordingError(shown, f"{option} would write over the folder holding the input {name}")
    if kind is not None and not recording and not folder:
        _kind_clash(out, shown, option, kind)
    if recording and _looks_like_recording(out):
        raise RecordingError(shown, f"{option}: a recording already exists there; remove it or choose another path "
                                    "(recordings are never overwritten)")
    if must_exist_folder and not os.path.isdir(os.path.dirname(out)):
        where = os.path.dirname(shown) or "."
        raise RecordingError(shown, f"{option}: {where} is not a folder" if os.path.exists(os.path.dirname(out))
                             else f"{option}: the folder {where} does not exist")
    _writable_place(out, shown, option, folder)


def check_pairs(outputs: dict, *, folders=(), folder_files: dict | None = None) -> None:
    """Refuse two outputs that would write the same file.

    Refused: two options naming the same path (or the same file by identity); a file output
    inside a folder output whose name matches a file that folder output writes (its patterns in
    ``folder_files``, e.g. ``{"--report": ("index.html", "*.png")}``), or a folder output
    inside another output.

    Args:
        outputs: option name -> path (None entries ignored).
        folders: option names whose outputs are folders.
        folder_files: option name -> file name patterns (fnmatch) that folder output writes
            directly inside it.

    Raises:
        RecordingError: one line naming both options.
    """
    items = [(k, as_path(v), _real(v)) for k, v in outputs.items() if v is not None]
    folder_files = folder_files or {}
    for i, (ka, sa, ra) in enumerate(items):
        for kb, sb, rb in items[i + 1:]:
            ia, ib = _ident(ra), _ident(rb)
            if ra == rb or (ia is not None and ia == ib):
                raise RecordingError(sa, f"{ka} and {kb} name the same path; give each its own")
            for (kf, sf, rf), (kd, sd, rd) in (((ka, sa, ra), (kb, sb, rb)), ((kb, sb, rb), (ka, sa, ra))):
                if kd not in folders or not _inside(rf, rd):
                    continue
                if kf in folders:
                    raise RecordingError(sf, f"{kf} lies inside {kd} {sd}; give folders that do not nest")
                rel = os.path.relpath(rf, rd)
                if any(fnmatch.fnmatch(rel, pat) for pat in folder_files.get(kd, ("*",))):
                    raise RecordingError(sf, f"{kf} {sf} is a file {kd} {sd} writes itself; write it elsewhere")


#: What an output option writes, when its name does not say (the extension of its files).
KINDS = {"--json": ".json", "--profile": ".json", "--csv": ".csv", "--html": ".html", "--truth": ".json"}


def check_outputs(inputs, outputs: dict, *, recordings=(), folders=(), folder_files: dict | None = None,
                  kinds: dict | None = None) -> None:
    """:func:`check_output` for each named output, then :func:`check_pairs`; the first problem raises.

    Args:
        inputs: the paths read (None entries ignored).
        outputs: option name -> path (None entries ignored), e.g. ``{"--json": args.json}``.
        recordings: option names whose outputs are recordings (never overwrite an existing one).
        folders: option names whose outputs are folders.
        folder_files: file name patterns each folder output writes (see :func:`check_pairs`).
        kinds: option name -> the extension it writes (default :data:`KINDS`).
    """
    kinds = {**KINDS, **(kinds or {})}
    for option, path in outputs.items():
        want = kinds.get(option)
        if option == "--truth" and path is not None and str(path).lower().endswith(".npz"):
            want = ".npz"
        check_output(path, inputs, option, recording=option in recordings, folder=option in folders, kind=want)
    check_pairs(outputs, folders=folders, folder_files=folder_files)


__all__ = ["check_output", "check_pairs", "check_outputs"]
