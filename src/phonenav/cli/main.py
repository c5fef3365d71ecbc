"""The ``phonenav`` command: one sub-command per module in :mod:`phonenav.cli`.

Every sub-command module defines ``register(subparsers)`` (adds its parser and sets
``func``) and a ``run(args) -> int``; :data:`COMMANDS` lists them (add a line there for a new one).
Bad input surfaces as a one-line ``phonenav: error: ...`` message and exit code 2; a readable
recording that fails a plausibility gate as ``phonenav: refused: ...`` and exit code 3; no tracebacks.
Figures are drawn off-screen (matplotlib's Agg backend, chosen here, not by the plot modules).
SIGTERM is turned into :class:`Terminated` (a KeyboardInterrupt), so that a terminated command
cleans up as after Ctrl-C: temporary files removed, ``record`` saves what it received (exit 143;
Ctrl-C: 130). Output locks taken by a command are released when it ends.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

#: The sub-commands, each a module phonenav.cli.<name> with register() and run().
COMMANDS = ["seed", "simulate", "measure", "track", "characterize", "calibrate", "accuracy", "demo",
            "record", "phyphox_experiment"]


class UsageError(Exception):
    """A problem with what the user asked for (not with the data)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: stop as after Ctrl-C (clean up, save what must be saved)."""


_HANDLER_PID = None


def _on_sigterm(signum, frame):
    if os.getpid() != _HANDLER_PID:  # a forked worker (e.g. accuracy's pool) dies as SIGTERM means
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        os.kill(os.getpid(), signal.SIGTERM)
        return
    raise Terminated()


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
    global _HANDLER_PID
    main_thread = threading.current_thread() is threading.main_thread()
    _HANDLER_PID = os.getpid()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        return _main(argv)
    except Terminated:
        print("phonenav: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("phonenav: interrupted", file=sys.stderr)
        return 130
    finally:
        _release_for_sure()  # again: a signal may have cut the command's own release short
        if main_thread:
            signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)


def _release_for_sure() -> None:
    """Release the outputs' locks even when Ctrl-C or SIGTERM lands while doing so (idempotent)."""
    common = sys.modules.get("phonenav.cli.common")
    for _ in range(3):
        try:
            if common is not None:
                common.release_outputs()
            return
        except KeyboardInterrupt:
            continue


def _main(argv) -> int:
    import matplotlib

    from ..data import RecordingError
    from ..measure import NotAMeasurement
    from .common import release_outputs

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
    except MemoryError:
        print("phonenav: error: out of memory (a smaller recording, --rate or --runs needs less)", file=sys.stderr)
        return 2
    except OSError as exc:
        name = getattr(exc, "filename", None)
        where = f"{name}: " if name else ""
        print(f"phonenav: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:
        release_outputs()

if __name__ == "__main__":  # python -m phonenav.cli.main: run the imported module, whose exception classes
    from phonenav.cli.main import main as _entry  # the sub-commands raise

    sys.exit(_entry())
