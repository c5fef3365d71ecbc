"""The ``phonenav`` command: one sub-command per module in :mod:`phonenav.cli`.

Every sub-command module defines ``register(subparsers)`` (adds its parser and sets
``func``) and a ``run(args) -> int``; :data:`COMMANDS` lists them with their one-line help (add a
line there for a new one). Only the module of the command being run is imported: ``phonenav
--help`` lists :data:`COMMANDS` without importing numpy, scipy or numba.
Bad input surfaces as a one-line ``phonenav: error: ...`` message and exit code 2; a readable
recording that fails a plausibility gate as ``phonenav: refused: ...`` and exit code 3; no tracebacks.
SIGTERM is turned into :class:`Terminated` (a KeyboardInterrupt), so that a terminated command
cleans up as after Ctrl-C: temporary files removed, ``record`` saves what it received (exit 143;
Ctrl-C: 130). Output locks taken by a command are released when it ends.
Figures are drawn off-screen (matplotlib's Agg backend, chosen here, not by the plot modules).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

#: Sub-command -> (its module phonenav.cli.<module> with register() and run(), its one-line help).
COMMANDS = {
    "seed": ("seed", "reproduce the seed thesis's figures 5.1-5.10 (fixed)"),
    "simulate": ("simulate", "simulate a measuring run as a phone recording (+ truth.json)"),
    "measure": ("measure", "measure an object from a recording (sides, area, volume +- sigma)"),
    "track": ("track", "track a walk (IMU on a foot) or a path with stops (phone in hand / on a table)"),
    "characterize": ("characterize", "characterise the sensors of a phone lying still (bias, noise, Allan deviation, "
                                     "temperature)"),
    "calibrate": ("calibrate", "multi-position calibration: accelerometer bias/scale/misalignment and gyro bias"),
    "accuracy": ("accuracy", "accuracy of measuring a box: Monte Carlo, known-geometry logs, error budget"),
    "demo": ("demo", "simulate a box, measure it, show truth vs measurement and a report"),
    "record": ("record", "record live from phyphox's remote access, guided, then measure"),
    "phyphox-experiment": ("phyphox_experiment", "write phonenav's phyphox experiment + its QR code (terminal, HTML)"),
}


class _NeverRaised(Exception):
    """Stands in for an exception class whose module was never imported."""


def _loaded(module: str, name: str) -> type:
    """``module.name`` if ``module`` is imported, else a class no exception is an instance of: an
    exception of a module can only have been raised once the module was imported."""
    mod = sys.modules.get(module)
    return getattr(mod, name) if mod is not None else _NeverRaised


def _command_in(argv: list[str]) -> str | None:
    """The sub-command ``argv`` names (its first word that is no option), or None."""
    for a in argv:
        if not a.startswith("-"):
            return a if a in COMMANDS else None
    return None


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


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser of every sub-command of :data:`COMMANDS`.

    Args:
        argv: the arguments to be parsed: only the sub-command they name is registered in full
            (its module imported), the others by their one-line help. None: all in full.
    """
    parser = argparse.ArgumentParser(
        prog="phonenav",
        description="Inertial navigation with a smartphone: simulate, filter and measure.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"phonenav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = None if argv is None else _command_in(argv)
    for name, (module, summary) in COMMANDS.items():
        if argv is None or name == chosen:
            importlib.import_module(f"phonenav.cli.{module}").register(sub)
        else:
            sub.add_parser(name, help=summary)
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
    except ImportError as exc:  # a signal inside an extension module's initialisation surfaces as this
        if isinstance(exc.__context__, Terminated):
            print("phonenav: terminated", file=sys.stderr)
            return 143
        if isinstance(exc.__context__, KeyboardInterrupt):
            print("phonenav: interrupted", file=sys.stderr)
            return 130
        raise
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
    argv = sys.argv[1:] if argv is None else list(argv)
    if "matplotlib" in sys.modules:
        sys.modules["matplotlib"].use("Agg")
    else:
        os.environ["MPLBACKEND"] = "Agg"  # matplotlib reads it when (if) a command imports it
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except _loaded("phonenav.measure", "NotAMeasurement") as exc:
        print(f"phonenav: refused: {exc}", file=sys.stderr)
        return 3
    except (_loaded("phonenav.data", "RecordingError"), UsageError) as exc:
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
        _release_for_sure()


if __name__ == "__main__":  # python -m phonenav.cli.main: run the imported module, whose exception classes
    from phonenav.cli.main import main as _entry  # the sub-commands raise

    sys.exit(_entry())
