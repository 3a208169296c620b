"""The connection to ``DIR/course.db``: WAL, one writer at a time across processes, every
write a transaction that rolls back whole on any exception, and the schema brought up to date
(:mod:`.migrations`) when the store is opened.

Only this package imports :mod:`sqlite3`; the rest of the project calls the named functions
of :class:`~autograder.store.Store`.
"""

from __future__ import annotations

import contextlib
import sqlite3
from collections.abc import Iterator
from pathlib import Path

from ..errors import CourseError
from .files import StoreFull, full_disk
from .migrations import MIGRATIONS, SCHEMA_VERSION

DB_NAME = "course.db"
#: Seconds a connection waits for another writer before it gives up (a long recording holds
#: no transaction: every write here is a few statements).
BUSY_SECONDS = 60.0

Row = sqlite3.Row
Connection = sqlite3.Connection
#: SQLite's own errors: what a caller may catch around a store call.
DatabaseError = sqlite3.DatabaseError
OperationalError = sqlite3.OperationalError


class SchemaTooNew(CourseError):
    """The course was made or upgraded by a newer release of this project."""


class Database:
    """``DIR/course.db``, opened (and migrated) once; each call opens its own connection, so
    one object is safe to share between threads and processes."""

    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)
        self.path = self.root / DB_NAME
        self.root.mkdir(parents=True, exist_ok=True)
        try:
            self._migrate()
        except sqlite3.OperationalError as exc:
            if full_disk(exc):
                raise StoreFull("the course's disk is full: the store could not be "
                                "opened") from None
            raise

    # ------------------------------------------------------------------ connections
    @contextlib.contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path, timeout=BUSY_SECONDS, isolation_level=None)
        db.row_factory = sqlite3.Row
        db.execute("PRAGMA foreign_keys=ON")
        db.execute("PRAGMA synchronous=FULL")
        try:
            yield db
        finally:
            db.close()

    @contextlib.contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """A write transaction (``BEGIN IMMEDIATE``: one writer at a time, across processes).
        Any exception in the block rolls it back whole; SQLite's "disk is full" becomes
        :class:`StoreFull`."""
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                yield db
            except BaseException as exc:
                db.execute("ROLLBACK")
                if isinstance(exc, sqlite3.OperationalError) and full_disk(exc):
                    raise StoreFull("the course's disk is full: nothing was stored") from None
                raise
            try:
                db.execute("COMMIT")
            except sqlite3.OperationalError as exc:
                with contextlib.suppress(sqlite3.Error):
                    db.execute("ROLLBACK")
                if full_disk(exc):
                    raise StoreFull("the course's disk is full: nothing was stored") from None
                raise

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

    def _rows(self, sql: str, args: tuple = ()) -> list[sqlite3.Row]:
        with self._connect() as db:
            return db.execute(sql, args).fetchall()

    def inspect(self, sql: str, args: tuple = ()) -> list[dict]:
        """Rows of a read-only query, as dicts: for tests, benchmarks and an instructor's own
        questions (:func:`read_only_rows` on ``course.db``)."""
        return read_only_rows(self.path, sql, args)

    def checkpoint(self) -> None:
        """Move the write-ahead log into ``course.db`` (a file copy then needs only it)."""
        with self._connect() as db:
            db.execute("PRAGMA wal_checkpoint(TRUNCATE)")

    # ------------------------------------------------------------------ schema
    def schema_version(self) -> int:
        """The number of the last migration this course has had."""
        with self._connect() as db:
            return int(db.execute("PRAGMA user_version").fetchone()[0])

    def _migrate(self) -> None:
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            have = int(db.execute("PRAGMA user_version").fetchone()[0])
        if have > SCHEMA_VERSION:
            raise SchemaTooNew(
                f"{self.path} has schema {have}, newer than this release knows "
                f"({SCHEMA_VERSION}): a newer release of the autograder made or upgraded it; "
                "run that release (nothing was changed)")
        for step in MIGRATIONS:
            if step.number <= have:
                continue
            with self.transaction() as db:
                # Read again inside the write lock: another process may have migrated since.
                if int(db.execute("PRAGMA user_version").fetchone()[0]) >= step.number:
                    continue
                for statement in step.statements:
                    db.execute(statement)
                if step.after is not None:
                    step.after(db)
                db.execute(f"PRAGMA user_version = {int(step.number)}")


def copy_database(source: Path, target: Path) -> None:
    """A consistent copy of the SQLite database ``source`` at ``target`` (SQLite's online
    backup: safe while other processes write; the course's store and nbgrader's gradebook)."""
    src = sqlite3.connect(source, timeout=BUSY_SECONDS)
    try:
        dst = sqlite3.connect(target)
        try:
            src.backup(dst)
        finally:
            dst.close()
    finally:
        src.close()


@contextlib.contextmanager
def reading(path: Path) -> Iterator[sqlite3.Connection]:
    """A read-only connection to the SQLite file ``path`` (the store's, or nbgrader's
    gradebook), held for the block: it can change nothing."""
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=BUSY_SECONDS)
    db.row_factory = sqlite3.Row
    try:
        yield db
    finally:
        db.close()


def read_only_rows(path: Path, sql: str, args: tuple = ()) -> list[dict]:
    """The rows of one query on the SQLite file ``path``, read-only, as dicts (``PRAGMA
    integrity_check`` included)."""
    with reading(path) as db:
        return [dict(r) for r in db.execute(sql, args).fetchall()]

