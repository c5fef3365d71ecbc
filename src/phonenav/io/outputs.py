"""Outputs written whole or not at all, and one writer per output at a time.

- :func:`atomic_file`: a file is written to a temporary file in its own folder, flushed to disk
  (``fsync``) and renamed over the final name (``os.replace``, atomic on POSIX and Windows). An
  interrupted or killed writer leaves the old file (or none) under the final name, never half of
  a new one; what it leaves is a hidden ``.NAME.*.tmp`` file beside it. Replacing the directory
  entry also means a hard link or symlink at the output path is replaced, never written through.
- :func:`staged_folder`: a folder of files (a report, a recording folder). A new folder is written
  as a hidden temporary folder beside it and renamed into place whole; into an existing folder
  each file is moved with ``os.replace`` (every file under its final name is complete; other
  files in the folder are left alone).
- :class:`OutputLocks`: an advisory lock (``fcntl.flock``) per output, taken before any work
  starts, so that a second run writing the same output refuses at once with a message naming
  the process that holds it, instead of both writing and the last one silently winning.

Character devices and FIFOs (``/dev/null``, ``/dev/stdout`` on a pipe) are written directly:
they cannot be replaced and hold no earlier content to protect.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import stat
import tempfile

from ..data import RecordingError

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows: no advisory locks, outputs are still atomic
    fcntl = None

_UMASK: int | None = None


def as_path(path) -> str:
    """``path`` (str, bytes or os.PathLike) as a str; TypeError naming the type otherwise.

    Args:
        path: a file system path.
    """
    try:
        return os.fsdecode(os.fspath(path))
    except TypeError:
        raise TypeError(f"a path must be a str, bytes or os.PathLike, not {type(path).__name__}") from None


def _umask() -> int:
    global _UMASK
    if _UMASK is None:
        mask = os.umask(0o022)
        os.umask(mask)
        _UMASK = mask
    return _UMASK


def is_stream(path: str) -> bool:
    """Whether ``path`` is an existing character device or FIFO (written directly, never replaced).

    Args:
        path: a path.
    """
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)


@contextlib.contextmanager
def _signals_deferred():
    """Hold SIGINT and SIGTERM back while a temporary file or lock is created or cleaned up, so that
    neither is left behind by a Ctrl-C that lands in between (the signal is delivered right after)."""
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:  # pragma: no cover - Windows
        yield
        return
    old = mask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


def _fsync_dir(folder: str) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_file(path, mode: str = "w", encoding: str | None = "utf-8", newline: str | None = None):
    """Open ``path`` for writing so that it appears under its name only when complete.

    ``with atomic_file("out.json") as fh: fh.write(text)``. On success the temporary file is
    flushed, fsynced and renamed over ``path``; on any exception (KeyboardInterrupt included) it
    is removed and the exception propagates, the old ``path`` untouched. The new file gets the
    permissions a plain ``open`` would give (0666 minus the umask).

    Args:
        path: the output file (its folder is created when missing).
        mode: ``"w"`` (text) or ``"wb"`` (bytes).
        encoding: text encoding (text mode).
        newline: newline translation (text mode), as :func:`open`.

    Raises:
        RecordingError: naming the file when it cannot be written.
    """
    path = as_path(path)
    binary = "b" in mode
    if is_stream(path):  # /dev/null, a pipe: nothing to replace
        with open(path, mode, **({} if binary else {"encoding": encoding, "newline": newline})) as fh:
            yield fh
        return
    folder = os.path.dirname(os.path.abspath(path))
    tmp = None
    try:
        with _signals_deferred():
            os.makedirs(folder, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
            fh = os.fdopen(fd, mode, **({} if binary else {"encoding": encoding, "newline": newline}))
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as exc:
        with _signals_deferred():
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, (BlockingIOError, InterruptedError)):
            raise RecordingError(path, f"cannot write ({exc.strerror or exc})") from None
        raise
    _fsync_dir(folder)


def write_text(path, text: str, encoding: str = "utf-8", newline: str | None = None) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_file`).

    Args:
        path: the output file.
        text: its content.
        encoding: text encoding.
        newline: newline translation, as :func:`open`.
    """
    with atomic_file(path, "w", encoding=encoding, newline=newline) as fh:
        fh.write(text)


def write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`atomic_file`).

    Args:
        path: the output file.
        data: its content.
    """
    with atomic_file(path, "wb") as fh:
        fh.write(data)


def _move_into(src_dir: str, dst_dir: str) -> None:
    """Move every file of ``src_dir`` into ``dst_dir`` (same file system), each with os.replace."""
    for root, dirs, files in os.walk(src_dir):
        rel = os.path.relpath(root, src_dir)
        target = dst_dir if rel == "." else os.path.join(dst_dir, rel)
        os.makedirs(target, exist_ok=True)
        for f in files:
            os.replace(os.path.join(root, f), os.path.join(target, f))


@contextlib.contextmanager
def staged_folder(path):
    """A temporary folder to write into, moved to ``path`` when the block ends without error.

    ``with staged_folder("report") as tmp: write files into tmp``. A ``path`` that does not exist
    (or is an empty folder) is replaced by the whole temporary folder in one rename; into a folder
    that holds files, each new file is moved in with ``os.replace`` (files not written are kept).
    On an exception the temporary folder is removed and ``path`` is as it was.

    Args:
        path: the final folder.

    Yields:
        The temporary folder's path (in the same file system as ``path``).

    Raises:
        RecordingError: naming the folder when it cannot be written.
    """
    path = os.path.abspath(as_path(path))
    parent = os.path.dirname(path)
    existing = os.path.isdir(path) and bool(os.listdir(path))
    tmp = None
    try:
        with _signals_deferred():
            os.makedirs(path if existing else parent, exist_ok=True)
            tmp = tempfile.mkdtemp(prefix=".phonenav-" if existing else "." + os.path.basename(path) + ".",
                                   suffix=".tmp", dir=path if existing else parent)
    except OSError as exc:
        raise RecordingError(path, f"cannot write ({exc.strerror or exc})") from None
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        if existing:
            _move_into(tmp, path)
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            if os.path.isdir(path):
                os.rmdir(path)  # empty (perhaps created by the lock): replaced whole
            os.rename(tmp, path)
    except BaseException as exc:
        with _signals_deferred():
            shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            raise RecordingError(path, f"cannot write ({exc.strerror or exc})") from None
        raise
    _fsync_dir(parent)


class OutputLocks:
    """Exclusive advisory locks on output paths, held until :meth:`release`.

    A file output ``dir/name`` is locked through ``dir/.name.lock``; a folder output through
    ``folder/.phonenav.lock`` (the folder is created; removed again on release if it stayed
    empty). The lock file holds the holder's process id, named in the refusal. Lock files are
    removed on release.
    """

    def __init__(self):
        self.held: list[tuple[str, int]] = []
        self.created: list[str] = []

    def _lock_path(self, path: str, folder: bool) -> str:
        path = os.path.abspath(path)
        if folder:
            return os.path.join(path, ".phonenav.lock")
        return os.path.join(os.path.dirname(path), "." + os.path.basename(path) + ".lock")

    def _make_dirs(self, folder: str) -> None:
        missing = []
        d = folder
        while d and not os.path.exists(d):
            missing.append(d)
            parent = os.path.dirname(d)
            if parent == d:
                break
            d = parent
        for d in reversed(missing):
            os.mkdir(d)
            self.created.append(d)

    def acquire(self, path, option: str, *, folder: bool = False) -> None:
        """Lock the output ``path``; RecordingError when another process holds it.

        Args:
            path: the output (file or folder).
            option: how the user named it (e.g. ``--json``), for the message.
            folder: ``path`` is a folder output.
        """
        path = as_path(path)
        if fcntl is None or is_stream(path):
            return
        lock = self._lock_path(path, folder)
        with _signals_deferred():
            self._acquire(path, option, lock)

    def _acquire(self, path: str, option: str, lock: str) -> None:
        try:
            self._make_dirs(os.path.dirname(lock))
            for _ in range(5):
                fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    holder = os.read(fd, 32).decode("ascii", "replace").strip() or "?"
                    os.close(fd)
                    raise RecordingError(path, f"{option}: another phonenav run (process {holder}) is writing "
                                               "this output now; wait for it to finish or choose another path") from None
                try:
                    same = os.path.samestat(os.fstat(fd), os.stat(lock))
                except OSError:
                    same = False
                if same:
                    break
                os.close(fd)  # the holder removed the lock file while we opened it: try again
            else:
                raise RecordingError(path, f"{option}: could not lock the output")
            os.ftruncate(fd, 0)
            os.write(fd, str(os.getpid()).encode("ascii"))
        except OSError as exc:
            raise RecordingError(path, f"{option}: cannot write there ({exc.strerror or exc})") from None
        self.held.append((lock, fd))

    def release(self) -> None:
        """Remove the lock files, unlock, and remove the folders created for them that stayed empty."""
        with _signals_deferred():
            self._release()

    def _release(self) -> None:
        for lock, fd in reversed(self.held):
            with contextlib.suppress(OSError):
                os.unlink(lock)
            with contextlib.suppress(OSError):
                os.close(fd)
        self.held.clear()
        for d in reversed(self.created):
            with contextlib.suppress(OSError):
                os.rmdir(d)  # only when empty
        self.created.clear()


__all__ = ["as_path", "is_stream", "atomic_file", "write_text", "write_bytes", "staged_folder", "OutputLocks"]
