"""Writing files: whole or not at all, under names that are safe on any file system.

Every summary, spec, record and table fcctl writes goes through `replacing` (or `write_atomic`
for text): written to a temporary file next to the target and renamed over it, so that a
reader, or a sweep resumed after a kill, sees the old file or the whole new one, never half.

A process writing a directory holds it (`holding`, an advisory lock on the directory itself),
so that another command can tell a run in progress (`held`) from one whose process was
killed: the kernel drops the lock with the process, however it ends.
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path


@contextmanager
def replacing(path: Path) -> Iterator[Path]:
    """A temporary path next to `path` to write to; renamed over `path` when the block ends.

    The temporary file is hidden (``.NAME.PID.tmp``) and, on an error in the block, removed:
    `path` is then left as it was.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)  # only left over when the block failed


def remove_stale_temporaries(directory: Path) -> list[Path]:
    """Remove the temporary files `replacing` left in `directory` when its process was killed
    hard (SIGKILL between creating and renaming one); returns those removed.

    Only temporaries of processes that no longer run are removed: one another process is
    writing right now stays.
    """
    removed = []
    for tmp in Path(directory).glob(".*.tmp"):
        pid = tmp.name.removesuffix(".tmp").rpartition(".")[2]
        if pid.isdigit() and not _running(int(pid)):
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def write_atomic(path: Path, text: str) -> None:
    """Write `text` (UTF-8, as is) to `path` atomically, flushed to disk before the rename."""
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as stream:
        stream.write(text)
        stream.flush()
        os.fsync(stream.fileno())


def slug(text: str) -> str:
    """`text` as a file name: every character but letters, digits and ``._-`` becomes ``_``,
    and none is left at either end."""
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in text).strip("_")


@contextmanager
def holding(directory: Path) -> Iterator[None]:
    """Within the block, `directory` is held by this process: `held(directory)` is True
    in any other process until the block ends or this process dies (even by SIGKILL).

    The lock is `flock` on the directory itself, so it leaves no file behind. A file
    system without locks (some network mounts) holds nothing and is not an error.
    """
    try:
        fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        yield  # the caller's own writes will report what is wrong with the directory
        return
    try:
        with suppress(OSError):  # held by another process already, or no locks here
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield
    finally:
        os.close(fd)  # releases the lock


def held(directory: Path) -> bool:
    """Whether another process holds `directory` (`holding`): a run still being written."""
    try:
        fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:  # no locks on this file system: nobody can hold it
        return False
    finally:
        os.close(fd)
    return False
