"""Options shared by the sub-commands that read a recording."""

from __future__ import annotations

import os


def add_reader_options(p) -> None:
    """Add the reader's options (format, column map, units, platform, gaps) to parser ``p``.

    Args:
        p: an ``argparse`` parser.
    """
    from ..io import FORMATS

    g = p.add_argument_group("reading the recording")
    g.add_argument("--format", dest="fmt", choices=sorted(FORMATS), help="skip format detection")
    g.add_argument("--columns", metavar="MAP",
                   help='column roles of a plain CSV, e.g. "t,ax,ay,az,gx,gy,gz" (file order, - skips) or "ax=AccX,..."')
    g.add_argument("--units", metavar="MAP", help='units where the file does not say, e.g. "accel=g,gyro=deg/s,time=ms"')
    g.add_argument("--platform", choices=["android", "ios"], help="override the Sensor Logger sign convention")
    g.add_argument("--gaps", choices=["error", "longest"], default="error",
                   help="a gap in the data: refuse (default) or keep the longest gap-free piece")
    g.add_argument("--gyro", choices=["raw", "calibrated"],
                   help="an export with two gyro files: the uncalibrated (raw: no OS drift compensation) or the "
                        "OS-calibrated one (default: calibrated; characterize: raw)")


def reader_options(args):
    """The :class:`phonenav.io.ReadOptions` of parsed ``args`` (``--rate`` included where the command has it).

    Args:
        args: the parsed command line.
    """
    from ..io import ReadOptions

    opts = {"gaps": getattr(args, "gaps", "error")}
    for name in ("fmt", "columns", "units", "platform", "gyro"):
        value = getattr(args, name, None)
        if value:
            opts[name] = value
    return ReadOptions(**opts)


def load_profile(spec: str, option: str = "--profile"):
    """A SensorProfile from a profile JSON path or a preset name; UsageError for neither.

    Args:
        spec: a path to a profile JSON, or a preset name.
        option: the option named in the message.
    """
    from ..io import resolve_profile
    from ..sensors import PRESETS
    from .main import UsageError

    try:
        return resolve_profile(spec)
    except ValueError:
        if os.path.exists(spec) or spec.endswith(".json"):
            raise  # a profile file that does not parse: its own message
        raise UsageError(f"{option} {spec}: no such file, and not a preset ({', '.join(PRESETS)})") from None


#: The outputs locked by :func:`protect_outputs` in this run (released by ``main`` at the end).
LOCKS = None


def protect_outputs(args, inputs=("recording",), outputs=("json", "report", "profile"), *, recordings=(),
                    folders=("report",), folder_files=None, lock: bool = True, labels: dict | None = None,
                    kinds: dict | None = None) -> None:
    """Check every output of ``args`` before any work starts, and lock them for this run.

    Refused (one line, exit 2): an output that would write over an input (by identity: a hard
    link or symlink to it counts), lies inside an input, is an existing recording (for
    ``recordings``), cannot be written (read-only folder, a folder where a file goes), two
    outputs on one path, a file output that a folder output writes itself, or an output that
    another phonenav run is writing now (an advisory lock, held until the command ends).

    Args:
        args: the parsed command line.
        inputs: names of the ``args`` attributes holding input paths (strings or lists); profile-like
            inputs (``base``, ``profile``) count only when they name an existing file.
        outputs: names of the ``args`` attributes holding output paths.
        recordings: output attributes that are recordings (never overwrite an existing one).
        folders: output attributes that are folders.
        folder_files: output attribute -> file name patterns that folder output writes inside it
            (default for a folder: every name).
        lock: take the outputs' locks.
        labels: attribute -> how the user wrote the option, where it is not ``--attr-name``.
        kinds: attribute -> the extension it writes, where :data:`phonenav.io.paths.KINDS` does not say.
    """
    global LOCKS
    from ..io.outputs import OutputLocks
    from ..io.paths import check_outputs

    def label(n):
        return (labels or {}).get(n) or _label(n)

    paths = [getattr(args, n, None) for n in inputs]
    paths = [p for p in paths if p is not None and (not isinstance(p, str) or os.path.exists(p) or n_is_data(p))]
    named = {label(n): getattr(args, n, None) for n in outputs}
    files = {label(k): v for k, v in (folder_files or {}).items()}
    check_outputs(paths, named, recordings={label(n) for n in recordings}, folders={label(n) for n in folders},
                  folder_files=files, kinds={label(k): v for k, v in (kinds or {}).items()})
    if not lock:
        return
    if LOCKS is None:
        LOCKS = OutputLocks()
    for n in outputs:
        path = getattr(args, n, None)
        if path is not None:
            LOCKS.acquire(path, label(n), folder=n in folders)


def release_outputs() -> None:
    """Release the locks :func:`protect_outputs` took (``main`` calls it when a command ends)."""
    if LOCKS is not None:
        LOCKS.release()


def _label(attr: str) -> str:
    """How the user wrote the option stored in ``attr``."""
    return {"out": "OUT", "truth_out": "--truth"}.get(attr, "--" + attr.replace("_", "-"))


def n_is_data(path: str) -> bool:
    """Whether ``path`` names a recording-like file even if it does not exist yet.

    Args:
        path: a path.
    """
    return path.lower().endswith((".csv", ".zip", ".txt", ".json", ".sqlite", ".db"))


#: File names a measurement report writes into its folder.
MEASURE_REPORT_FILES = ("index.html", "*.png")


def in_final(path: str, tmp: str, final: str) -> str:
    """Where ``path``, written into the staging folder ``tmp``, ends up in ``final``.

    Args:
        path: a file written inside ``tmp``.
        tmp: the staging folder (:func:`phonenav.io.outputs.staged_folder`).
        final: the folder it becomes.
    """
    return os.path.join(final, os.path.relpath(path, tmp))


#: Bytes read at a time when hashing an input.
HASH_CHUNK = 1 << 20


def file_sha256(path) -> str | None:
    """The hex SHA-256 of the bytes of ``path`` (a folder: :func:`phonenav.provenance.folder_digest` of
    its files), or None when it cannot be read.

    Args:
        path: a file or folder (str, bytes or PathLike).
    """
    import hashlib

    from ..provenance import folder_digest

    def one(p):
        h = hashlib.sha256()
        with open(p, "rb") as f:
            for chunk in iter(lambda: f.read(HASH_CHUNK), b""):
                h.update(chunk)
        return h.hexdigest()

    path = os.fsdecode(path)
    try:
        if os.path.isdir(path):
            pairs = []
            for root, _dirs, names in os.walk(path):
                for n in names:
                    full = os.path.join(root, n)
                    pairs.append((os.path.relpath(full, path).replace(os.sep, "/"), one(full)))
            return folder_digest(pairs)
        return one(path)
    except OSError:
        return None


def input_ref(role: str, path):
    """A :class:`phonenav.provenance.FileRef` of an input file, hashed.

    Args:
        role: what the file is (``recording``, ``base``, ...).
        path: its path.
    """
    from ..provenance import FileRef

    return FileRef(role, os.fsdecode(path), file_sha256(path))


def profile_entry(spec, profile) -> dict:
    """The metadata ``profile`` entry of a profile given as ``spec`` (a preset name or a JSON file).

    Args:
        spec: what the user gave (``--profile``/``--base``).
        profile: the loaded :class:`~phonenav.imu.SensorProfile`.
    """
    from ..provenance import profile_ref

    name = getattr(profile, "name", None) or "custom"
    spec = os.fsdecode(spec)
    if os.path.isfile(spec):
        return profile_ref(name, spec, file_sha256(spec))
    return profile_ref(name, "preset")


def metadata_block(command: str, args, inputs=(), profile: dict | None = None, drop=(), outputs=()) -> dict:
    """The :func:`phonenav.provenance.metadata` block of a command run from parsed ``args``: the
    options are ``args`` without ``drop`` (output paths and the inputs listed), the command and ``func``.

    Args:
        command: the command name.
        args: the parsed command line (an ``argparse.Namespace``).
        inputs: :class:`~phonenav.provenance.FileRef` of the files read.
        profile: :func:`profile_entry`, or None.
        drop: option names left out.
        outputs: files the output describes.
    """
    from ..provenance import metadata, options_dict

    opts = options_dict(vars(args), drop=set(drop) | {"func", "command", "cmd"})
    return metadata(command, inputs=inputs, outputs=outputs, profile=profile, options=opts)


def add_profile_out(p, help_text: str) -> None:
    """Add ``--profile-out OUT`` (where a command writes the sensor profile it measured) and the old
    name ``--profile OUT`` as a deprecated alias (:func:`say_deprecated` prints its one-line notice).

    Args:
        p: an ``argparse`` parser.
        help_text: the option's help.
    """
    import argparse

    class _Old(argparse.Action):
        def __call__(self, parser, namespace, values, option_string=None):
            namespace.profile_out = values
            namespace._deprecated = [*getattr(namespace, "_deprecated", []), ("--profile", "--profile-out")]

    p.add_argument("--profile-out", metavar="OUT", help=help_text)
    p.add_argument("--profile", metavar="OUT", dest="profile_out", action=_Old,
                   help="deprecated name of --profile-out (elsewhere --profile is the profile read)")


def say_deprecated(args, command: str) -> None:
    """One line on stderr for each deprecated option name used in ``args``.

    Args:
        args: the parsed command line.
        command: the command's name.
    """
    import sys

    for old, new in getattr(args, "_deprecated", []):
        print(f"phonenav {command}: note: {old} OUT is now {new} OUT ({old} is what a command reads elsewhere); "
              f"the old name will be removed", file=sys.stderr)
