"""One writer per run result: an exclusive lock file beside the output, held for the whole run.

``<file>.lock`` is locked with ``fcntl.flock``, so the operating system releases it when the
process that holds it dies however it dies: a lock file left behind by a dead process is
taken over (a stale lock), one held by a live process refuses the second writer before it
touches any file. The holder writes its process id into the file (for the refusal's message)
and removes the file before it releases the lock; a writer that locked a file removed
meanwhile (the holder finished between its open and its lock) opens the path again.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from nlrom.errors import NlromInputError


def lock_path(output: Path) -> Path:
    """The lock file of the result ``output``."""
    return output.with_name(output.name + ".lock")


def _holder(path: Path) -> str:
    """The process id written into a held lock file ('unknown' when unreadable)."""
    try:
        return path.read_text().strip() or "unknown"
    except OSError:
        return "unknown"


def _acquire(path: Path) -> int:
    """A descriptor of ``path`` holding its exclusive lock.

    Raises
    ------
    NlromInputError
        When another process holds it.
    """
    try:
        import fcntl  # POSIX only: the rest of nlrom imports without it
    except ImportError:
        raise NlromInputError(
            f"-o {path.with_suffix('')}: a run locks its result with POSIX file locks (fcntl), which this "
            "system lacks; allowed: Linux or macOS (on Windows: WSL)"
        ) from None
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)  # never truncated: another may hold it
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise NlromInputError(
                f"-o {path.with_suffix('')}: another nlrom process (pid {_holder(path)}) is writing it "
                f"(lock {path}); wait until it ends or stop it"
            ) from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # the holder removed the file between our open and our lock: open it again


@contextlib.contextmanager
def output_lock(output: Path):
    """Hold the lock of the result ``output`` (:func:`lock_path`) inside the ``with`` block;
    the lock file is removed on leaving it.

    Raises
    ------
    NlromInputError
        When another process is writing ``output``.
    """
    path = lock_path(output)
    fd = _acquire(path)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield path
    finally:
        path.unlink(missing_ok=True)
        os.close(fd)


def check_no_writer(output: Path) -> None:
    """Refuse ``output`` when another process holds its lock (before any work; the run itself
    then takes the lock, :func:`output_lock`).

    Raises
    ------
    NlromInputError
        When another nlrom process is writing ``output``.
    """
    if output.parent.is_dir():
        with output_lock(output):
            pass
