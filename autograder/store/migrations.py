"""The store's schema, as numbered migrations: the one file to read to know what the course
records. ``PRAGMA user_version`` holds the number of the last migration a course has had; at
open, :class:`~autograder.store.database.Database` runs the ones after it, each in its own
transaction, and refuses a course whose number is higher than this code knows (a newer
release made it) rather than write to a schema it cannot read.

Never edit a migration that has shipped: add the next one. Each has a test that opens a course
made by the version before it (``autograder/store/tests/test_migrations.py``; the course of
schema 0 is a committed fixture, made by the code of 23 December 2026).

The tables (what each row means):

- ``versions``: every notebook handed in (web, API, ``collect``), content-addressed on disk
  (``submitted/<student>/<A>/versions/<sha256>.ipynb``), with the time that counts
  (``submitted_at``), where that time came from, and the store's clock when it arrived.
- ``jobs``: a version to grade, leased by one worker at a time (owner, expiry); at most one
  running job per version (a unique index, migration 4).
- ``results``: one row per finished job, tied to the version it graded.
- ``releases``: when each student's variant was released (a hand-in may not predate it).
- ``dropped``: versions the instructor moved aside (``drop-version``).
- ``tokens``, ``attempts``, ``policies``, ``meta``: the server's identities, its rate limit,
  the feedback policy, and course-wide values.
- ``lti_*``: the LTI 1.3 platforms, launches, users, links, contexts and scores to post.

Every instant stored as text is :func:`autograder.utc.iso`'s form (``2014-11-21T08:00:00Z``);
instants compared to a fraction of a second (leases, the rate limit, expiries) are epoch
seconds (REAL).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Migration:
    """Schema ``number``: ``statements`` run in order, in one transaction."""

    number: int
    why: str
    statements: tuple[str, ...]
    #: Run after the statements, inside the same transaction (data rewrites SQL cannot say).
    after: Callable[[Any], None] | None = None


def _split(script: str) -> tuple[str, ...]:
    return tuple(s.strip() for s in script.split(";") if s.strip())


_COURSE_TABLES = """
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
)
"""

_LTI_TABLES = """
CREATE TABLE IF NOT EXISTS lti_platforms (
    issuer TEXT NOT NULL,
    client_id TEXT NOT NULL,
    deployment_ids TEXT NOT NULL,
    login_url TEXT NOT NULL,
    token_url TEXT NOT NULL,
    jwks_url TEXT NOT NULL,
    audience TEXT NOT NULL DEFAULT '',
    registered_at TEXT NOT NULL,
    PRIMARY KEY (issuer, client_id)
);
CREATE TABLE IF NOT EXISTS lti_kv (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL,
    expires REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS lti_users (
    issuer TEXT NOT NULL,
    sub TEXT NOT NULL,
    student TEXT NOT NULL,
    linked_at TEXT NOT NULL,
    PRIMARY KEY (issuer, sub)
);
CREATE TABLE IF NOT EXISTS lti_links (
    issuer TEXT NOT NULL,
    client_id TEXT NOT NULL,
    deployment_id TEXT NOT NULL,
    link_id TEXT NOT NULL,
    assignment TEXT NOT NULL,
    context_id TEXT NOT NULL DEFAULT '',
    lineitem TEXT NOT NULL DEFAULT '',
    lineitems TEXT NOT NULL DEFAULT '',
    scopes TEXT NOT NULL DEFAULT '[]',
    updated_at TEXT NOT NULL,
    PRIMARY KEY (issuer, deployment_id, link_id)
);
CREATE TABLE IF NOT EXISTS lti_link_users (
    issuer TEXT NOT NULL,
    deployment_id TEXT NOT NULL,
    link_id TEXT NOT NULL,
    sub TEXT NOT NULL,
    PRIMARY KEY (issuer, deployment_id, link_id, sub)
);
CREATE TABLE IF NOT EXISTS lti_contexts (
    issuer TEXT NOT NULL,
    client_id TEXT NOT NULL,
    deployment_id TEXT NOT NULL,
    context_id TEXT NOT NULL,
    title TEXT NOT NULL DEFAULT '',
    memberships_url TEXT NOT NULL DEFAULT '',
    updated_at TEXT NOT NULL,
    PRIMARY KEY (issuer, deployment_id, context_id)
);
CREATE TABLE IF NOT EXISTS lti_scores (
    id INTEGER PRIMARY KEY,
    result_id INTEGER NOT NULL,
    issuer TEXT NOT NULL,
    client_id TEXT NOT NULL,
    lineitem TEXT NOT NULL,
    sub TEXT NOT NULL,
    assignment TEXT NOT NULL,
    student TEXT NOT NULL,
    score_given REAL NOT NULL,
    score_maximum REAL NOT NULL,
    timestamp TEXT NOT NULL,
    state TEXT NOT NULL CHECK (state IN ('pending', 'sent', 'superseded')),
    attempts INTEGER NOT NULL DEFAULT 0,
    next_try REAL NOT NULL DEFAULT 0,
    last_error TEXT NOT NULL DEFAULT '',
    sent_at TEXT NOT NULL DEFAULT '',
    UNIQUE (result_id, lineitem)
)
"""

#: Where a course holds several running jobs of one version (two commands grading it at once,
#: the bug migration 4 ends), the one whose lease was renewed last (then the newest) keeps
#: running and the others are superseded: a grader still holding one finds its lease gone and
#: stores nothing, and the version keeps the kept job's result. Then the schema refuses a
#: second running job of a version.
_ONE_RUNNING_JOB = """
UPDATE jobs SET state = 'superseded', finished_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now'),
    lease_owner = NULL, lease_until = NULL, error = 'another job of this version was running'
WHERE state = 'running' AND EXISTS (
    SELECT 1 FROM jobs AS kept WHERE kept.version_id = jobs.version_id
    AND kept.state = 'running' AND (COALESCE(kept.lease_until, 0) > COALESCE(jobs.lease_until, 0)
    OR (COALESCE(kept.lease_until, 0) = COALESCE(jobs.lease_until, 0) AND kept.id > jobs.id)));
CREATE UNIQUE INDEX IF NOT EXISTS jobs_one_running ON jobs (version_id) WHERE state = 'running'
"""

#: Text columns holding instants, per table: migration 2 brings them to one form.
TIME_COLUMNS = {
    "versions": ("submitted_at", "received_at"),
    "jobs": ("created_at", "finished_at"),
    "results": ("graded_at",),
    "releases": ("released_at",),
    "tokens": ("created_at", "revoked_at"),
    "policies": ("changed_at",),
    "dropped": ("dropped_at",),
    "lti_platforms": ("registered_at",),
    "lti_users": ("linked_at",),
    "lti_links": ("updated_at",),
    "lti_contexts": ("updated_at",),
    "lti_scores": ("timestamp", "sent_at"),
}


def _one_time_form(db: Any) -> None:
    """Every stored instant in :func:`autograder.utc.iso`'s form: the store of 2026 wrote
    three (``...Z`` to the second, ``...Z`` to the microsecond, ``...+00:00``)."""
    from ..utc import from_iso, iso

    for table, columns in TIME_COLUMNS.items():
        for column in columns:
            rows = db.execute(f"SELECT rowid, {column} AS t FROM {table} WHERE {column} "
                              f"IS NOT NULL AND {column} != ''").fetchall()
            for row in rows:
                try:
                    fixed = iso(from_iso(row["t"]))
                except ValueError:
                    continue  # not an instant: left as it was, never guessed
                if fixed != row["t"]:
                    db.execute(f"UPDATE {table} SET {column} = ? WHERE rowid = ?",
                               (fixed, row["rowid"]))


MIGRATIONS: tuple[Migration, ...] = (
    # A course made before schema versions has its tables (all IF NOT EXISTS, so this is the
    # same on a new course and on one of before): it keeps every row.
    Migration(1, "the tables of the course and of LTI, as the store of 2026 made them",
              _split(_COURSE_TABLES) + _split(_LTI_TABLES)),
    Migration(2, "every stored instant in one form: UTC to the second with Z", (),
              after=_one_time_form),
    # Numbered 4, not 3: migration 3 was another branch's when this was written. It needs
    # nothing of 3 (the jobs table is migration 1's), so either order of the two is the same.
    Migration(4, "at most one running job per version: two graders never grade one version at "
                 "once (the schema refuses a second)", _split(_ONE_RUNNING_JOB)),
)

#: The schema this code writes: a course with a higher ``user_version`` is refused.
SCHEMA_VERSION = MIGRATIONS[-1].number
