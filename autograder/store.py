"""The course's store: one SQLite database (``DIR/course.db``, WAL) that every command and the
course server read and write, so it is the one truth of what was handed in, when, and what
each version scored.

- ``versions``: every notebook handed in (web, API, ``collect``), content-addressed on disk
  (``submitted/<student>/<A>/versions/<sha256>.ipynb``), with the time that counts
  (``submitted_at``), where that time came from, and the server's clock when it arrived. The
  same bytes of the same student and assignment are stored once and keep their first time.
- ``jobs``: a version to grade. A worker *leases* a job (owner, expiry); a lease that expires or
  whose owner is gone is taken again; after :data:`MAX_ATTEMPTS` the job ends in ``error``.
- ``results``: one row per finished job, tied to the version it graded (so to that version's
  time): a regrade adds a row, nothing is overwritten.
- ``releases``: when each student's variant was released (a hand-in may not predate it).
- ``dropped``: versions the instructor moved aside (``drop-version``): the file moves to
  ``submitted/<student>/<A>/dropped/``, the row stays (its results too), and no listing, no
  "graded version" and no hand-in count sees it again; the same bytes handed in again are
  that dropped version (stored once), so they stay aside.
- ``tokens``, ``attempts``, ``policies``: the course server's identities, its rate limit and
  the feedback policy (see :mod:`autograder.identity` and :mod:`autograder.server`).

A hand-in is a transaction: the bytes are written and fsynced (file and folder) before the
row commits, and the caller answers only after the commit. The graded version of a student is
the latest by submission time (compared at the zip format's two-second resolution, then the
order of arrival).

>>> import tempfile
>>> s = Store(Path(tempfile.mkdtemp()))
>>> v, new = s.add_version("a", "ann", b"{}", parse_time("2014-11-21T09:00Z"), "test", "cli", "x")
>>> new, s.add_version("a", "ann", b"{}", parse_time("2014-11-22T09:00Z"), "t", "cli", "y")[1]
(True, False)
>>> s.current("a", "ann").id == v.id, s.version(v.id).submitted_at
(True, '2014-11-21T09:00:00Z')
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import sqlite3
import time
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from .course import CourseError
from .deadlines import iso, parse_time

#: Grader failures (not the student's: those are graded results) before a job ends in error.
MAX_ATTEMPTS = 3
#: Seconds a worker's lease on a job lasts unless renewed (a run is bounded by its limits).
LEASE_SECONDS = 120.0
DB_NAME = "course.db"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS versions (
    id INTEGER PRIMARY KEY,
    assignment TEXT NOT NULL,
    student TEXT NOT NULL,
    sha256 TEXT NOT NULL,
    size INTEGER NOT NULL,
    file TEXT NOT NULL,
    submitted_at TEXT NOT NULL,
    submitted_epoch REAL NOT NULL,
    time_from TEXT NOT NULL,
    received_at TEXT NOT NULL,
    via TEXT NOT NULL,
    origin TEXT NOT NULL,
    UNIQUE (assignment, student, sha256)
);
CREATE INDEX IF NOT EXISTS versions_by_student ON versions (assignment, student);
CREATE TABLE IF NOT EXISTS jobs (
    id INTEGER PRIMARY KEY,
    version_id INTEGER NOT NULL REFERENCES versions (id),
    state TEXT NOT NULL CHECK (state IN ('queued', 'running', 'done', 'error', 'superseded')),
    attempts INTEGER NOT NULL DEFAULT 0,
    lease_owner TEXT,
    lease_until REAL,
    error TEXT NOT NULL DEFAULT '',
    created_at TEXT NOT NULL,
    finished_at TEXT
);
CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs (state, id);
CREATE INDEX IF NOT EXISTS jobs_by_version ON jobs (version_id);
CREATE TABLE IF NOT EXISTS results (
    id INTEGER PRIMARY KEY,
    job_id INTEGER NOT NULL UNIQUE REFERENCES jobs (id),
    version_id INTEGER NOT NULL REFERENCES versions (id),
    status TEXT NOT NULL,
    score REAL NOT NULL,
    max_score REAL NOT NULL,
    late_by REAL,
    penalty REAL,
    recorded INTEGER NOT NULL,
    feedback TEXT NOT NULL DEFAULT '',
    graded_at TEXT NOT NULL,
    result TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS results_by_version ON results (version_id);
CREATE TABLE IF NOT EXISTS releases (
    assignment TEXT NOT NULL,
    student TEXT NOT NULL,
    released_at TEXT NOT NULL,
    PRIMARY KEY (assignment, student)
);
CREATE TABLE IF NOT EXISTS tokens (
    hash TEXT PRIMARY KEY,
    kind TEXT NOT NULL CHECK (kind IN ('student', 'instructor')),
    student TEXT NOT NULL,
    generation INTEGER NOT NULL,
    created_at TEXT NOT NULL,
    revoked_at TEXT
);
CREATE TABLE IF NOT EXISTS attempts (
    id INTEGER PRIMARY KEY,
    student TEXT NOT NULL,
    assignment TEXT NOT NULL,
    at REAL NOT NULL,
    outcome TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS attempts_by_student ON attempts (student, at);
CREATE TABLE IF NOT EXISTS policies (
    assignment TEXT PRIMARY KEY,
    before_due TEXT NOT NULL,
    after_due TEXT NOT NULL,
    changed_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS dropped (
    version_id INTEGER PRIMARY KEY REFERENCES versions (id),
    dropped_at TEXT NOT NULL,
    was_file TEXT NOT NULL
);
"""
#: Versions that count: every stored one but those ``drop-version`` moved aside.
_LIVE = "id NOT IN (SELECT version_id FROM dropped)"


class StoreFull(CourseError):
    """The disk is full (or over quota): nothing of the hand-in was stored."""


@dataclass(frozen=True)
class Version:
    """One stored hand-in."""

    id: int
    assignment: str
    student: str
    sha256: str
    size: int
    file: str  # relative to the course directory
    submitted_at: str  # ISO UTC: the time that counts for lateness
    time_from: str
    received_at: str  # the store's clock when it arrived
    via: str  # web | api | collect | import
    origin: str

    @property
    def submitted(self) -> datetime:
        return parse_time(self.submitted_at)


@dataclass(frozen=True)
class Job:
    id: int
    version_id: int
    state: str
    attempts: int
    lease_owner: str | None
    error: str


@dataclass(frozen=True)
class StoredResult:
    """A finished grading of one version (``result``: the :class:`Result` JSON)."""

    job_id: int
    version_id: int
    status: str
    score: float
    max_score: float
    late_by: float | None
    penalty: float | None
    recorded: bool
    feedback: str
    graded_at: str
    result: dict[str, Any]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="microseconds").replace("+00:00", "Z")


def _sync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def durable_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically and durably (file and folder fsynced); a full disk
    raises :class:`StoreFull` and leaves nothing behind."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{time.monotonic_ns()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _sync_dir(path.parent)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            raise StoreFull("the course's disk is full: nothing was stored") from None
        raise


class Store:
    """The course's SQLite store (see the module docstring). Each call opens its own
    connection, so a Store is safe to share between threads and processes."""

    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)
        self.path = self.root / DB_NAME
        self.root.mkdir(parents=True, exist_ok=True)
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(_SCHEMA)

    # ------------------------------------------------------------------ connections
    @contextlib.contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
        db.row_factory = sqlite3.Row
        db.execute("PRAGMA foreign_keys=ON")
        db.execute("PRAGMA synchronous=FULL")
        try:
            yield db
        finally:
            db.close()

    @contextlib.contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """A write transaction (``BEGIN IMMEDIATE``: one writer at a time, across processes)."""
        with self._connect() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                yield db
            except BaseException:
                db.execute("ROLLBACK")
                raise
            db.execute("COMMIT")

    def query(self, sql: str, args: tuple = ()) -> list[sqlite3.Row]:
        with self._connect() as db:
            return db.execute(sql, args).fetchall()

    # ------------------------------------------------------------------ meta
    def meta(self, key: str) -> str | None:
        rows = self.query("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0]["value"] if rows else None

    def set_meta(self, key: str, value: str) -> None:
        with self.transaction() as db:
            db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, value))

    # ------------------------------------------------------------------ releases
    def record_release(self, assignment: str, student: str) -> None:
        """The first release time of ``student``'s variant (kept on a re-release)."""
        with self.transaction() as db:
            db.execute("INSERT OR IGNORE INTO releases VALUES (?, ?, ?)",
                       (assignment, student, iso(datetime.now(UTC))))

    def released_at(self, assignment: str, student: str) -> datetime | None:
        rows = self.query("SELECT released_at FROM releases WHERE assignment = ? AND "
                          "student = ?", (assignment, student))
        return parse_time(rows[0]["released_at"]) if rows else None

    # ------------------------------------------------------------------ versions
    def version_file(self, assignment: str, student: str, sha256: str) -> str:
        return f"submitted/{student}/{assignment}/versions/{sha256}.ipynb"

    def add_version(self, assignment: str, student: str, data: bytes, submitted: datetime,
                    time_from: str, via: str, origin: str, *,
                    enqueue: bool = True) -> tuple[Version, bool]:
        """Store one hand-in; ``(version, new)``. The same bytes again return the first
        version (``new`` False) and keep its time. ``enqueue``: a job to grade it, while older
        versions' queued jobs of the same student are superseded."""
        sha = hashlib.sha256(data).hexdigest()
        found = self._by_sha(assignment, student, sha)
        if found is not None:
            return found, False
        rel = self.version_file(assignment, student, sha)
        target = self.root / rel
        wrote = not (target.exists() and target.read_bytes() == data)
        if wrote:
            durable_write(target, data)
        when = submitted.astimezone(UTC).replace(microsecond=0)
        try:
            return self._insert_version(assignment, student, sha, len(data), rel, when,
                                        time_from, via, origin, enqueue)
        except sqlite3.OperationalError as exc:
            if "full" not in str(exc).lower():
                raise
            # SQLITE_FULL: no row, so no file either (unless a concurrent hand-in of the
            # same bytes committed its row meanwhile: then the file is theirs).
            if wrote and self._by_sha(assignment, student, sha) is None:
                with contextlib.suppress(OSError):
                    target.unlink()
            raise StoreFull("the course's disk is full: nothing was stored") from None

    def _insert_version(self, assignment: str, student: str, sha: str, size: int, rel: str,
                        when: datetime, time_from: str, via: str, origin: str,
                        enqueue: bool) -> tuple[Version, bool]:
        with self.transaction() as db:
            again = db.execute("SELECT * FROM versions WHERE assignment = ? AND student = ? "
                               "AND sha256 = ?", (assignment, student, sha)).fetchone()
            if again is not None:  # a concurrent hand-in of the same bytes won
                return _version(again), False
            cur = db.execute(
                "INSERT INTO versions (assignment, student, sha256, size, file, submitted_at, "
                "submitted_epoch, time_from, received_at, via, origin) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (assignment, student, sha, size, rel, iso(when), when.timestamp(),
                 time_from, _now(), via, origin))
            vid = cur.lastrowid
            if enqueue:
                current = _current(db, assignment, student)
                if current is not None and current["id"] == vid:
                    db.execute("UPDATE jobs SET state = 'superseded', finished_at = ? WHERE "
                               "state = 'queued' AND version_id IN (SELECT id FROM versions "
                               "WHERE assignment = ? AND student = ? AND id != ?)",
                               (_now(), assignment, student, vid))
                    db.execute("INSERT INTO jobs (version_id, state, created_at) VALUES "
                               "(?, 'queued', ?)", (vid, _now()))
            row = db.execute("SELECT * FROM versions WHERE id = ?", (vid,)).fetchone()
        return _version(row), True

    def _by_sha(self, assignment: str, student: str, sha: str) -> Version | None:
        rows = self.query("SELECT * FROM versions WHERE assignment = ? AND student = ? AND "
                          "sha256 = ?", (assignment, student, sha))
        return _version(rows[0]) if rows else None

    def version(self, vid: int) -> Version | None:
        rows = self.query("SELECT * FROM versions WHERE id = ?", (vid,))
        return _version(rows[0]) if rows else None

    def versions(self, assignment: str | None = None,
                 student: str | None = None) -> list[Version]:
        """Stored versions, oldest submission first (the graded one of a student is last)."""
        where, args = _filter(assignment, student, live=True)
        rows = self.query(f"SELECT * FROM versions {where} ORDER BY "
                          "CAST(submitted_epoch / 2 AS INTEGER), id", args)
        return [_version(r) for r in rows]

    def current(self, assignment: str, student: str) -> Version | None:
        """The version that counts: the latest by submission time (two-second resolution),
        then the last to arrive."""
        with self._connect() as db:
            row = _current(db, assignment, student)
        return _version(row) if row is not None else None

    def students_with_versions(self, assignment: str | None = None) -> list[str]:
        where, args = _filter(assignment, None, live=True)
        return [r["student"] for r in self.query(
            f"SELECT DISTINCT student FROM versions {where} ORDER BY student", args)]

    def handed_in(self) -> set[tuple[str, str]]:
        """Every (assignment, student) with a stored version."""
        return {(r["assignment"], r["student"]) for r in self.query(
            f"SELECT DISTINCT assignment, student FROM versions WHERE {_LIVE}")}

    def read_bytes(self, version: Version) -> bytes:
        return (self.root / version.file).read_bytes()

    def drop_version(self, assignment: str, student: str, vid: int) -> tuple[Version, Version]:
        """Move version ``vid`` aside (``submitted/<student>/<A>/dropped/``; the file is kept,
        the row stays); ``(the dropped version, the graded one now)``. The graded one now gets
        a queued job (the server grades it; ``grade`` records it). CourseError for a version
        that is not the student's, already dropped, or their only one."""
        live = {v.id: v for v in self.versions(assignment, student)}
        if vid not in live:
            raise CourseError(f"{student} has no stored version {vid} of {assignment} (see "
                              f"versions {assignment} --student {student})")
        if len(live) == 1:
            raise CourseError(f"version {vid} is {student}'s only version of {assignment}: "
                              "dropping it would leave nothing to grade")
        old = live[vid]
        rel = f"submitted/{student}/{assignment}/dropped/{old.sha256}.ipynb"
        (self.root / rel).parent.mkdir(parents=True, exist_ok=True)
        with self.transaction() as db:
            os.replace(self.root / old.file, self.root / rel)
            try:
                _sync_dir((self.root / rel).parent)
                db.execute("INSERT INTO dropped VALUES (?, ?, ?)", (vid, _now(), old.file))
                db.execute("UPDATE versions SET file = ? WHERE id = ?", (rel, vid))
                db.execute("UPDATE jobs SET state = 'superseded', finished_at = ? WHERE "
                           "state = 'queued' AND version_id = ?", (_now(), vid))
                now = _current(db, assignment, student)
                queued = db.execute("SELECT 1 FROM jobs WHERE version_id = ? AND state = "
                                    "'queued'", (now["id"],)).fetchone()
                if vid == max(live.values(), key=_order).id and queued is None:
                    db.execute("INSERT INTO jobs (version_id, state, created_at) VALUES "
                               "(?, 'queued', ?)", (now["id"], _now()))
            except BaseException:
                os.replace(self.root / rel, self.root / old.file)  # nothing changed
                raise
        return self.version(vid), _version(now)

    # ------------------------------------------------------------------ jobs
    def enqueue(self, version_id: int) -> int:
        """A new job for ``version_id`` (a regrade); its id."""
        with self.transaction() as db:
            return db.execute("INSERT INTO jobs (version_id, state, created_at) VALUES "
                              "(?, 'queued', ?)", (version_id, _now())).lastrowid

    def claim(self, owner: str, *, version_id: int | None = None,
              lease: float = LEASE_SECONDS) -> Job | None:
        """Lease the oldest queued job (or an expired lease), or the given version's queued job
        (creating one when it has none: a command-line ``grade``); None when none is ready."""
        now = time.time()
        with self.transaction() as db:
            if version_id is None:
                row = db.execute("SELECT * FROM jobs WHERE state = 'queued' OR (state = "
                                 "'running' AND lease_until < ?) ORDER BY id LIMIT 1",
                                 (now,)).fetchone()
            else:
                row = db.execute("SELECT * FROM jobs WHERE version_id = ? AND state = "
                                 "'queued' ORDER BY id LIMIT 1", (version_id,)).fetchone()
                if row is None:
                    jid = db.execute("INSERT INTO jobs (version_id, state, created_at) VALUES "
                                     "(?, 'queued', ?)", (version_id, _now())).lastrowid
                    row = db.execute("SELECT * FROM jobs WHERE id = ?", (jid,)).fetchone()
            if row is None:
                return None
            if version_id is None and row["attempts"] >= MAX_ATTEMPTS:
                _fail(db, row["id"], _gave_up(row["error"]))
                return None
            db.execute("UPDATE jobs SET state = 'running', attempts = attempts + 1, "
                       "lease_owner = ?, lease_until = ? WHERE id = ?",
                       (owner, now + lease, row["id"]))
            row = db.execute("SELECT * FROM jobs WHERE id = ?", (row["id"],)).fetchone()
        return _job(row)

    def renew(self, job_id: int, owner: str, lease: float = LEASE_SECONDS) -> bool:
        """Extend a lease still held by ``owner``; False when it was taken from them."""
        with self.transaction() as db:
            cur = db.execute("UPDATE jobs SET lease_until = ? WHERE id = ? AND lease_owner = ? "
                             "AND state = 'running'", (time.time() + lease, job_id, owner))
            return cur.rowcount == 1

    def release_job(self, job_id: int, owner: str, error: str = "") -> None:
        """Give a leased job back (a drain, or a grader failure): queued again, or ``error``
        after :data:`MAX_ATTEMPTS` attempts."""
        with self.transaction() as db:
            row = db.execute("SELECT * FROM jobs WHERE id = ? AND lease_owner = ? AND state = "
                             "'running'", (job_id, owner)).fetchone()
            if row is None:
                return
            if error and row["attempts"] >= MAX_ATTEMPTS:
                _fail(db, job_id, _gave_up(error))
            else:
                undo = 0 if error else 1  # a drain is no failed attempt
                db.execute("UPDATE jobs SET state = 'queued', lease_owner = NULL, lease_until = "
                           "NULL, attempts = attempts - ?, error = ? WHERE id = ?",
                           (undo, error or row["error"], job_id))

    def requeue_stale(self) -> int:
        """Jobs left ``running`` by a process that is gone (a ``kill -9``): queued again, or
        ``error`` after :data:`MAX_ATTEMPTS`."""
        with self.transaction() as db:
            rows = db.execute("SELECT * FROM jobs WHERE state = 'running'").fetchall()
            n = 0
            for row in rows:
                if _owner_alive(row["lease_owner"]):
                    continue
                why = "the grader stopped while grading this version"
                if row["attempts"] >= MAX_ATTEMPTS:
                    _fail(db, row["id"], _gave_up(why))
                else:
                    db.execute("UPDATE jobs SET state = 'queued', lease_owner = NULL, "
                               "lease_until = NULL, error = ? WHERE id = ?", (why, row["id"]))
                n += 1
            return n

    def complete(self, job_id: int, owner: str, result: dict[str, Any], *, recorded: bool,
                 late_by: float | None, penalty: float | None, feedback: str = "") -> bool:
        """Store the result of a leased job and mark it done, in one transaction; False (and
        nothing stored) when the lease was lost to another worker."""
        with self.transaction() as db:
            row = db.execute("SELECT * FROM jobs WHERE id = ? AND lease_owner = ? AND state = "
                             "'running'", (job_id, owner)).fetchone()
            if row is None:
                return False
            score = sum(float(p["points"]) for p in result.get("parts", []))
            top = sum(float(p["max_points"]) for p in result.get("parts", []))
            db.execute("INSERT INTO results (job_id, version_id, status, score, max_score, "
                       "late_by, penalty, recorded, feedback, graded_at, result) VALUES "
                       "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                       (job_id, row["version_id"], str(result.get("status", "")), score, top,
                        late_by, penalty, int(recorded), feedback, _now(),
                        json.dumps(result, sort_keys=True)))
            db.execute("UPDATE jobs SET state = 'done', finished_at = ?, lease_until = NULL "
                       "WHERE id = ?", (_now(), job_id))
            return True

    def job(self, job_id: int) -> Job | None:
        rows = self.query("SELECT * FROM jobs WHERE id = ?", (job_id,))
        return _job(rows[0]) if rows else None

    def latest_job(self, version_id: int) -> Job | None:
        rows = self.query("SELECT * FROM jobs WHERE version_id = ? ORDER BY id DESC LIMIT 1",
                          (version_id,))
        return _job(rows[0]) if rows else None

    def queue_position(self, version_id: int) -> int | None:
        """1 for the next job to be graded; None when the version has no queued job."""
        rows = self.query("SELECT id FROM jobs WHERE version_id = ? AND state = 'queued' "
                          "ORDER BY id LIMIT 1", (version_id,))
        if not rows:
            return None
        ahead = self.query("SELECT COUNT(*) AS n FROM jobs WHERE state = 'queued' AND id < ?",
                           (rows[0]["id"],))
        return int(ahead[0]["n"]) + 1

    def queue_counts(self) -> dict[str, int]:
        rows = self.query("SELECT state, COUNT(*) AS n FROM jobs GROUP BY state")
        return {r["state"]: int(r["n"]) for r in rows}

    # ------------------------------------------------------------------ results
    def result(self, version_id: int) -> StoredResult | None:
        """The latest result of a version, or None."""
        rows = self.query("SELECT * FROM results WHERE version_id = ? ORDER BY id DESC "
                          "LIMIT 1", (version_id,))
        return _result(rows[0]) if rows else None

    def set_feedback(self, job_id: int, path: str) -> None:
        with self.transaction() as db:
            db.execute("UPDATE results SET feedback = ? WHERE job_id = ?", (path, job_id))

    def state(self, version: Version) -> str:
        """``queued``, ``grading``, ``graded``, ``error`` or ``superseded`` (a newer version
        came before this one was graded)."""
        job = self.latest_job(version.id)
        if job is not None and job.state == "queued":
            return "queued"
        if job is not None and job.state == "running":
            return "grading"
        if self.result(version.id) is not None:
            return "graded"
        if job is not None and job.state == "error":
            return "error"
        return "superseded"


# ---------------------------------------------------------------------- rows
def _filter(assignment: str | None, student: str | None, *,
            live: bool = False) -> tuple[str, tuple]:
    clauses, args = [_LIVE] if live else [], []
    if assignment is not None:
        clauses.append("assignment = ?")
        args.append(assignment)
    if student is not None:
        clauses.append("student = ?")
        args.append(student)
    return ("WHERE " + " AND ".join(clauses)) if clauses else "", tuple(args)


def _current(db: sqlite3.Connection, assignment: str, student: str) -> sqlite3.Row | None:
    return db.execute(f"SELECT * FROM versions WHERE assignment = ? AND student = ? AND {_LIVE} "
                      "ORDER BY CAST(submitted_epoch / 2 AS INTEGER) DESC, id DESC LIMIT 1",
                      (assignment, student)).fetchone()


def _order(v: Version) -> tuple[int, int]:
    """The graded-version order of :func:`_current`: submission time (two seconds), then id."""
    return int(v.submitted.timestamp() // 2), v.id


def _fail(db: sqlite3.Connection, job_id: int, why: str) -> None:
    db.execute("UPDATE jobs SET state = 'error', error = ?, finished_at = ?, lease_owner = NULL, "
               "lease_until = NULL WHERE id = ?", (why, _now(), job_id))


def _gave_up(error: str) -> str:
    """The sentence of a job that failed :data:`MAX_ATTEMPTS` times.

    >>> _gave_up("the kernel could not start")[:62]
    'the grader failed 3 times on this version (last: the kernel co'
    """
    last = f" (last: {error})" if error else ""
    return (f"the grader failed {MAX_ATTEMPTS} times on this version{last}; the instructor can "
            "regrade it")


@contextlib.contextmanager
def file_lock(path: Path, shared: bool = False) -> Iterator[None]:
    """A lock between processes and threads (``flock`` on ``path``), held for the block:
    exclusive (e.g. one gradebook recorder at a time), or ``shared`` with other shared holders
    and never with an exclusive one (e.g. feedback pages that read the gradebook together,
    never while a version is recorded)."""
    import fcntl

    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_SH if shared else fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def owner_name() -> str:
    """A lease owner naming this process: ``<host>:<pid>:<start time>``."""
    return f"{os.uname().nodename}:{os.getpid()}:{_START}"


_START = f"{time.time():.6f}"


def _owner_alive(owner: str | None) -> bool:
    """Whether the process named by a lease owner may still run: a pid of this host that is
    alive (another process may have reused it: that lease then waits for its expiry), or this
    very process when the start time matches; another host's lease is left to expire."""
    if not owner:
        return False
    host, _, rest = owner.partition(":")
    pid_text, _, started = rest.partition(":")
    if host != os.uname().nodename or not pid_text.isdigit():
        return True  # another machine's lease: let it expire instead
    pid = int(pid_text)
    if pid == os.getpid():
        return started == _START
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _version(row: sqlite3.Row) -> Version:
    return Version(row["id"], row["assignment"], row["student"], row["sha256"], row["size"],
                   row["file"], row["submitted_at"], row["time_from"], row["received_at"],
                   row["via"], row["origin"])


def _job(row: sqlite3.Row) -> Job:
    return Job(row["id"], row["version_id"], row["state"], row["attempts"], row["lease_owner"],
               row["error"])


def _result(row: sqlite3.Row) -> StoredResult:
    return StoredResult(row["job_id"], row["version_id"], row["status"], row["score"],
                        row["max_score"], row["late_by"], row["penalty"], bool(row["recorded"]),
                        row["feedback"], row["graded_at"], json.loads(row["result"]))
