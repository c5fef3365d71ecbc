"""The metadata block every JSON output carries: what made it, from what, with which options.

One block, built here for every command (``measure``, ``record``, ``demo``, ``track``,
``characterize``, ``calibrate``, ``accuracy`` and ``simulate``'s truth)::

    "metadata": {
      "schema_version": "1.0",            # of the JSON layout (data_files/schema/*.json)
      "phonenav_version": "0.1.0",
      "command": "measure",
      "created_utc": "2026-12-18T18:30:00Z",
      "inputs":  [{"role": "recording", "path": "box.zip", "sha256": "..."}],
      "outputs": [],                      # files the JSON describes (simulate: the recording)
      "profile": {"name": "uncalibrated-phone", "source": "preset", "sha256": null},
      "options": {"shape": "box", "lever_arm": [0.03, 0.07, 0.0], ...}
    }

``sha256`` is the SHA-256 of the bytes read: of the file itself, or for a folder of the sorted
lines ``"<relative path>\\0<sha256 of that file>\\n"`` of every file in it. This module does no
file I/O: the caller (the CLI) reads the bytes and passes their digests.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

#: Version of the JSON layout the schema files describe; the major number changes when a key
#: is removed or changes meaning, the minor when keys are added.
SCHEMA_VERSION = "1.0"

#: The commands whose outputs carry the block (the schema file of each is ``<command>.json``).
COMMANDS = ("measure", "track", "characterize", "calibrate", "accuracy", "simulate")


@dataclass(frozen=True)
class FileRef:
    """A file an output was made from (or describes).

    Args:
        role: what the file is to the command (``recording``, ``profile``, ``base``, ``truth``, ...).
        path: the path as the user gave it.
        sha256: hex SHA-256 of its bytes (a folder: of its files' digests, see the module doc), or None.
    """

    role: str
    path: str
    sha256: str | None = None

    def to_dict(self) -> dict:
        """``{"role", "path", "sha256"}``."""
        return {"role": self.role, "path": self.path, "sha256": self.sha256}


def sha256_hex(data: bytes) -> str:
    """The hex SHA-256 of ``data``.

    Args:
        data: the bytes.
    """
    return hashlib.sha256(data).hexdigest()


def folder_digest(files: Iterable[tuple[str, str]]) -> str:
    """The digest of a folder from its files' ``(relative path, hex sha256)`` pairs (any order).

    Args:
        files: the pairs; relative paths use ``/``.
    """
    lines = "".join(f"{rel}\0{h}\n" for rel, h in sorted(files))
    return sha256_hex(lines.encode("utf-8"))


def json_safe(value):
    """``value`` as JSON: numbers, strings, booleans, None, lists and dicts; paths as strings; NaN
    and infinities as None; anything else as its ``str``.

    Args:
        value: an option's value.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (bytes, os.PathLike)):
        return os.fsdecode(value)
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [json_safe(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return json_safe(value.tolist())
    return str(value)


def options_dict(options: Mapping, drop: Iterable[str] = ()) -> dict:
    """The options that shaped a result, JSON-safe, sorted by name, without callables and ``drop``.

    Args:
        options: name -> value (e.g. ``vars(args)`` of a parsed command line).
        drop: names left out (output paths, the input path already listed in ``inputs``).
    """
    skip = set(drop)
    return {k: json_safe(v) for k, v in sorted(options.items())
            if k not in skip and not k.startswith("_") and not callable(v)}


def profile_ref(name: str, source: str, sha256: str | None = None) -> dict:
    """The ``profile`` entry: the profile's name, where it came from (``preset`` or the file path),
    and the file's SHA-256 (None for a preset).

    Args:
        name: the profile's name.
        source: ``"preset"`` or the profile file's path.
        sha256: hex SHA-256 of the profile file, or None.
    """
    return {"name": name, "source": source, "sha256": sha256}


def utc_now() -> str:
    """The current UTC time, ISO 8601 to the second with a ``Z``."""
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def metadata(command: str, *, inputs: Iterable[FileRef] = (), outputs: Iterable[FileRef] = (),
             profile: dict | None = None, options: Mapping | None = None, created_utc: str | None = None) -> dict:
    """The metadata block of one output.

    Args:
        command: the command that made it (one of :data:`COMMANDS`; ``record`` and ``demo`` write
            ``measure`` outputs and name themselves here).
        inputs: the files read.
        outputs: files the output describes (``simulate``'s truth: the recording).
        profile: :func:`profile_ref` of the sensor profile used, or None.
        options: the options that shaped the result (:func:`options_dict`).
        created_utc: the time (default now, :func:`utc_now`).
    """
    from . import __version__

    return {
        "schema_version": SCHEMA_VERSION,
        "phonenav_version": __version__,
        "command": command,
        "created_utc": created_utc or utc_now(),
        "inputs": [f.to_dict() for f in inputs],
        "outputs": [f.to_dict() for f in outputs],
        "profile": profile,
        "options": dict(options or {}),
    }


#: The JSON Schema file of each output (in ``phonenav/data_files/schema/``); ``metadata.json`` is the block.
SCHEMAS = {"measure": "measure.json", "record": "measure.json", "demo": "measure.json", "track": "track.json",
           "characterize": "characterize.json", "calibrate": "calibrate.json", "accuracy": "accuracy.json",
           "simulate": "truth.json", "metadata": "metadata.json"}


def schema_path(name: str) -> str:
    """The path of the JSON Schema file of output ``name`` (a key of :data:`SCHEMAS`).

    Args:
        name: the command (or ``metadata``).
    """
    from importlib.resources import files

    return str(files("phonenav") / "data_files" / "schema" / SCHEMAS[name])


def with_metadata(block: dict, body: Mapping) -> dict:
    """``{"metadata": block, **body}``: the block first, then the output's own keys.

    Args:
        block: from :func:`metadata`.
        body: the output (e.g. ``result.to_dict()``).
    """
    return {"metadata": block, **{k: v for k, v in body.items() if k != "metadata"}}


__all__ = ["SCHEMA_VERSION", "COMMANDS", "FileRef", "sha256_hex", "folder_digest", "json_safe", "options_dict",
           "profile_ref", "utc_now", "metadata", "with_metadata", "SCHEMAS", "schema_path"]
