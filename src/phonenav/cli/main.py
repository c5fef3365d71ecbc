"""The ``phonenav`` command: one sub-command per module in :mod:`phonenav.cli`.

Every sub-command module defines ``register(subparsers)`` (adds its parser and sets
``func``) and a ``run(args) -> int``; :data:`COMMANDS` lists them (add a line there for a new one).
Bad input surfaces as a one-line ``phonenav: error: ...`` message and exit code 2; a readable
recording that fails a plausibility gate as ``phonenav: refused: ...`` and exit code 3; no tracebacks.
Figures are drawn off-screen (matplotlib's Agg backend, chosen here, not by the plot modules).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..data import RecordingError
from ..measure import NotAMeasurement

#: The sub-commands, each a module phonenav.cli.<name> with register() and run().
COMMANDS = ["seed", "simulate", "measure", "track", "characterize", "calibrate", "accuracy", "demo",
            "record", "phyphox_experiment"]


class UsageError(Exception):
    """A problem with what the user asked for (not with the data)."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command of :data:`COMMANDS` registered."""
    parser = argparse.ArgumentParser(
        prog="phonenav",
        description="Inertial navigation with a smartphone: simulate, filter and measure.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"phonenav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"phonenav.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``phonenav`` command line; returns the exit code.

    Args:
        argv: the arguments (default: ``sys.argv[1:]``).
    """
    import matplotlib

    matplotlib.use("Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except NotAMeasurement as exc:
        print(f"phonenav: refused: {exc}", file=sys.stderr)
        return 3
    except (RecordingError, UsageError) as exc:
        print(f"phonenav: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        sys.stderr.close()
        return 0
    except OSError as exc:
        name = getattr(exc, "filename", None)
        where = f"{name}: " if name else ""
        print(f"phonenav: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("phonenav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
