"""The course's store: one SQLite database (``DIR/course.db``, WAL) that every command and the
course server read and write, so it is the one record of what was handed in, when, what each
version scored, who may sign in, and what LTI needs kept. Only this package speaks SQL.

Read :mod:`.migrations` for the tables; each module holds the functions of a few of them:

- :mod:`.versions`: hand-ins (``versions``, ``releases``, ``dropped``, ``origins``);
- :mod:`.jobs`: the one grading queue (``jobs``) and its ``results``;
- :mod:`.people`: tokens, the rate limit, the feedback policy, ``meta``;
- :mod:`.lti`: what LTI 1.3 keeps;
- :mod:`.database`: connections, transactions, migrations at open;
- :mod:`.files`: durable writes, locks, the sweep of leftovers.

A hand-in is a transaction: the bytes are written and fsynced (file and folder) before the
row commits, and the caller answers only after the commit.

>>> import tempfile
>>> from autograder.utc import from_iso
>>> s = Store(tempfile.mkdtemp())
>>> v, new = s.add_version("a", "ann", b"{}", from_iso("2014-11-21T09:00Z"), "test", "cli", "x")
>>> new, s.add_version("a", "ann", b"{}", from_iso("2014-11-22T09:00Z"), "t", "cli", "y")[1]
(True, False)
>>> s.current("a", "ann").id == v.id, s.version(v.id).submitted_at
(True, '2014-11-21T09:00:00Z')
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import dataclass

from ..utc import from_iso
from .database import (
    DB_NAME,
    Database,
    DatabaseError,
    OperationalError,
    SchemaTooNew,
    copy_database,
    read_only_rows,
    reading,
)
from .files import (
    StoreFull,
    durable_write,
    file_lock,
    free_bytes,
    full_disk,
    no_room,
    sweep,
    sync_dir,
)
from .jobs import LEASE_SECONDS, MAX_ATTEMPTS, Job, JobRecords, StoredResult, owner_name
from .lti import LtiRecords
from .migrations import SCHEMA_VERSION
from .people import PeopleRecords, Session
from .versions import Origin, Upload, Version, VersionRecords

__all__ = [
    "DB_NAME", "LEASE_SECONDS", "MAX_ATTEMPTS", "SCHEMA_VERSION", "DatabaseError", "Job",
    "OperationalError", "Origin", "QueueHealth", "SchemaTooNew", "Session", "Store",
    "StoreFull", "StoredResult", "Upload", "Version", "copy_database", "durable_write",
    "file_lock", "free_bytes", "full_disk", "no_room", "owner_name", "read_only_rows", "reading",
    "sweep", "sync_dir",
]


@dataclass(frozen=True)
class QueueHealth:
    """The grading queue as ``/healthz`` reports it: jobs waiting, jobs leased, and the age in
    seconds of the oldest of them (None when there is none)."""

    queued: int
    running: int
    oldest_age: float | None


class Store(VersionRecords, JobRecords, PeopleRecords, LtiRecords, Database):
    """The course's store (see the module docstring). Each call opens its own connection,
    so a Store is safe to share between threads and processes."""

    def queue_health(self, now: float | None = None) -> QueueHealth:
        """How long the queue is and how old its oldest unfinished job is (queued or leased:
        a job that stays leased for ever is as stuck as one never taken).

        >>> import tempfile
        >>> from autograder.utc import from_iso
        >>> s = Store(tempfile.mkdtemp())
        >>> s.queue_health()
        QueueHealth(queued=0, running=0, oldest_age=None)
        >>> _ = s.add_version("a", "ann", b"{}", from_iso("2014-11-21T09:00Z"), "t", "cli", "x")
        >>> h = s.queue_health(now=time.time() + 100)
        >>> h.queued, h.running, 99 <= h.oldest_age <= 102
        (1, 0, True)
        """
        rows = self._rows("SELECT state, COUNT(*) AS n, MIN(created_at) AS oldest FROM jobs "
                          "WHERE state IN ('queued', 'running') GROUP BY state")
        counts = {r["state"]: int(r["n"]) for r in rows}
        oldest = [from_iso(r["oldest"]).timestamp() for r in rows if r["oldest"]]
        now = time.time() if now is None else now
        return QueueHealth(counts.get("queued", 0), counts.get("running", 0),
                           max(0.0, now - min(oldest)) if oldest else None)

    @contextlib.contextmanager
    def kept_open(self) -> Iterator[None]:
        """One connection held open for the block (the course server's life). SQLite deletes
        the WAL and its shared-memory file when a database's last connection closes and makes
        them again at the next open; on a full disk that open fails ("disk I/O error"), so
        without a connection kept open even a read fails. Held open, reads keep working on a
        full disk, and writes fail only once the WAL cannot grow (as :class:`StoreFull`)."""
        with self._connect() as db:
            db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()  # maps the WAL index
            yield

    def sweep_leftovers(self, older_than: float = 60.0) -> tuple[int, int]:
        """Remove version files no row names and unfinished temporary files (what a
        ``kill -9`` between the bytes and the row leaves); ``(orphans, temporaries)``."""
        orphans, temporaries = sweep(self.root, self.version_files(), older_than=older_than)
        return len(orphans), len(temporaries)
