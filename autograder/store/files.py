"""The store's files: durable writes (file and folder fsynced), the locks between processes,
and the sweep of what a killed process left behind.

A version's bytes are written before its row commits (:meth:`Store.add_version`); a process
killed between the two leaves a file no row names, and one killed inside a write leaves a
temporary file. :func:`sweep` finds both on the next start, so nothing the store does not know
of stays on disk.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

from ..errors import CourseError

#: errno values that mean "no room": a full disk, or over quota.
NO_ROOM = (errno.ENOSPC, errno.EDQUOT)
#: The suffix of a file :func:`durable_write` has not finished (``.<name>.<pid>.<ns>.tmp``).
TEMP_SUFFIX = ".tmp"


class StoreFull(CourseError):
    """The disk is full (or over quota): nothing of the write was stored."""


def full_disk(exc: BaseException) -> bool:
    """Whether ``exc`` says the disk has no room (an OSError's errno, or SQLite's
    ``database or disk is full``)."""
    if isinstance(exc, OSError) and exc.errno in NO_ROOM:
        return True
    return "full" in str(exc).lower() and type(exc).__name__ == "OperationalError"


def free_bytes(folder: Path) -> int:
    """Bytes an unprivileged writer may still write on ``folder``'s file system (statvfs;
    a quota is not seen here, only when a write fails with EDQUOT)."""
    st = os.statvfs(folder)
    return st.f_bavail * st.f_frsize


def no_room(exc: BaseException, folder: Path, below: int) -> bool:
    """Whether ``exc`` is the store failing for want of room on ``folder``'s disk: a
    :class:`StoreFull`, what :func:`full_disk` recognises, or SQLite's bare ``disk I/O error``
    while fewer than ``below`` bytes are free (SQLite says only that when it cannot grow the
    WAL's shared-memory file on a full disk, e.g. opening a connection on a full tmpfs).

    >>> import sqlite3, tempfile
    >>> here = Path(tempfile.mkdtemp())
    >>> no_room(StoreFull("x"), here, 0), no_room(OSError(errno.ENOSPC, "full"), here, 0)
    (True, True)
    >>> io_error = sqlite3.OperationalError("disk I/O error")
    >>> no_room(io_error, here, 0), no_room(io_error, here, free_bytes(here) + 1)
    (False, True)
    >>> no_room(ValueError("disk I/O error"), here, free_bytes(here) + 1)
    False
    """
    if isinstance(exc, StoreFull) or full_disk(exc):
        return True
    if type(exc).__name__ != "OperationalError" or "disk i/o error" not in str(exc).lower():
        return False
    try:
        return free_bytes(folder) < below
    except OSError:
        return False


def sync_dir(folder: Path) -> None:
    """fsync a folder, so that a rename or a new file in it survives a power cut."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def make_dirs(folder: Path) -> None:
    """``mkdir -p`` whose new folders survive a power cut: each new one's parent is fsynced
    (a new student's ``versions/`` is an entry of a folder that was just made, too)."""
    missing = []
    probe = folder
    while not probe.exists():
        missing.append(probe)
        probe = probe.parent
    folder.mkdir(parents=True, exist_ok=True)
    for made in reversed(missing):
        sync_dir(made.parent)


def durable_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically and durably (file and folder fsynced); a full disk
    raises :class:`StoreFull` and leaves nothing behind.

    >>> import tempfile
    >>> target = Path(tempfile.mkdtemp()) / "a" / "b.txt"
    >>> durable_write(target, b"x")
    >>> target.read_bytes(), [p.name for p in target.parent.iterdir()]
    (b'x', ['b.txt'])
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{time.monotonic_ns()}{TEMP_SUFFIX}")
    try:
        make_dirs(path.parent)
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        sync_dir(path.parent)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if exc.errno in NO_ROOM:
            raise StoreFull("the course's disk is full: nothing was stored") from None
        raise


@contextlib.contextmanager
def file_lock(path: Path, shared: bool = False) -> Iterator[None]:
    """A lock between processes and threads (``flock`` on ``path``), held for the block:
    exclusive (e.g. one gradebook recorder at a time), or ``shared`` with other shared holders
    and never with an exclusive one (e.g. feedback pages that read the gradebook together,
    never while a version is recorded)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_SH if shared else fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def sweep(root: Path, known: Iterable[str], *, older_than: float = 60.0,
          now: float | None = None) -> tuple[list[Path], list[Path]]:
    """Remove what a killed process left under ``root/submitted``: version files no row names
    (``known``: the files the rows name, relative to ``root``) and unfinished temporary files.
    Only files older than ``older_than`` seconds go, so a hand-in that is between its bytes and
    its row right now is left alone. Returns ``(orphans, temporaries)`` removed.

    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp()); folder = root / "submitted" / "ann" / "a" / "versions"
    >>> folder.mkdir(parents=True)
    >>> for name in ("kept.ipynb", "orphan.ipynb", ".x.ipynb.1.2.tmp"):
    ...     _ = (folder / name).write_text("{}")
    >>> gone = sweep(root, ["submitted/ann/a/versions/kept.ipynb"], now=time.time() + 120)
    >>> [p.name for p in gone[0]], [p.name for p in gone[1]], [p.name for p in folder.iterdir()]
    (['orphan.ipynb'], ['.x.ipynb.1.2.tmp'], ['kept.ipynb'])
    """
    now = time.time() if now is None else now
    wanted = {str(root / k) for k in known}
    orphans: list[Path] = []
    temporaries: list[Path] = []
    top = root / "submitted"
    if not top.is_dir():
        return orphans, temporaries
    for path in sorted(top.glob("*/*/*/*")):
        if not path.is_file() or path.parent.name not in ("versions", "dropped"):
            continue
        try:
            if now - path.stat().st_mtime < older_than:
                continue
            if path.name.startswith(".") and path.name.endswith(TEMP_SUFFIX):
                path.unlink()
                temporaries.append(path)
            elif path.suffix == ".ipynb" and str(path) not in wanted:
                path.unlink()
                orphans.append(path)
        except FileNotFoundError:  # another process swept it first
            continue
    return orphans, temporaries
