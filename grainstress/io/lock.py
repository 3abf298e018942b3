"""One writer per results file: an exclusive OS lock on ``OUT.lock``, held for the whole run.

A second run on the same path (another process, or another thread of this one) is refused at
once, before it reads, writes or deletes anything, with the process id of the holder.  The lock
is ``flock(2)`` on the lock file, so the kernel releases it when the holder dies, even by
``kill -9``: a stale lock file then blocks nobody, and the next run on the path takes it.

The lock file is deleted on release, while still locked, so that no run leaves it behind; a run
that opened the file just before it was deleted finds, once it holds the lock, that the path no
longer names the file it locked, and starts again with a new one (the usual flock-and-unlink
protocol).  The ``filelock`` package keeps its lock files for that reason (deleting them
after release would let two runs hold locks on two different files), which would leave an
``OUT.lock`` beside every results file; hence fcntl here.  On file systems without ``flock``
(some network mounts) the run goes on unlocked, with a warning.
"""
from __future__ import annotations

import errno
import fcntl
import logging
import os
from contextlib import contextmanager
from pathlib import Path

from grainstress.io.hdf5 import ResultsFileError

log = logging.getLogger("grainstress")

_CONTENDED = (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES)
_UNSUPPORTED = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL)


def lock_path(path: Path) -> Path:
    return path.with_name(path.name + ".lock")


@contextmanager
def writer_lock(path: str | Path | None):
    """Hold the writer's lock on ``path`` (nothing when ``path`` is None) for the body of the ``with``."""
    if path is None:
        yield
        return
    path = Path(path)
    lock = lock_path(path)
    fd = _acquire(lock, path)        # flock locks an open file: two runs of one process exclude each other too
    try:
        yield
    finally:
        _release(lock, fd)


def _acquire(lock: Path, path: Path) -> int | None:
    parent = path.resolve().parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise ResultsFileError(f"cannot write results to {path}: {parent} {what}")
    for _ in range(64):
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as err:
            raise ResultsFileError(f"cannot write results to {path}: cannot create its lock file {lock.name}: "
                                   f"{err.strerror or err}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in _CONTENDED:
                raise ResultsFileError(f"{path} is being written by another run{_holder(lock)}; refusing to write "
                                       f"it too (one writer per file; nothing was changed)") from None
            if err.errno in _UNSUPPORTED:
                log.warning("cannot lock %s (%s): concurrent runs on it are not detected", lock, err.strerror)
                _unlink(lock)
                return None
            raise ResultsFileError(f"cannot lock {path}: {err.strerror or err}") from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(lock))
        except FileNotFoundError:
            same = False
        if same:
            try:                                   # who holds it, for the message of a second run
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
            except OSError:
                pass                               # a full disk: the lock holds all the same
            return fd
        os.close(fd)                               # released and deleted meanwhile: lock a new one
    raise ResultsFileError(f"cannot lock {path}: its lock file {lock.name} keeps being replaced")


def _release(lock: Path, fd: int | None) -> None:
    if fd is None:
        return
    _unlink(lock)          # while still locked: whoever opened it meanwhile will find it gone
    os.close(fd)


def _unlink(lock: Path) -> None:
    try:
        os.unlink(lock)
    except OSError:
        pass


def _holder(lock: Path) -> str:
    try:
        pid = lock.read_text().strip()
    except OSError:
        return ""
    return f" (process {pid})" if pid.isdigit() else ""
