"""The course server's people and rules: link tokens (hashed), the hand-in rate limit's
attempts, each assignment's feedback policy, and course-wide values (``meta``)."""

from __future__ import annotations

import time

from ..utc import now_iso


class PeopleRecords:
    """The ``tokens``, ``attempts``, ``policies`` and ``meta`` tables (a part of
    :class:`Store`)."""

    # ------------------------------------------------------------------ meta
    def meta(self, key: str) -> str | None:
        rows = self._rows("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0]["value"] if rows else None

    def set_meta(self, key: str, value: str) -> None:
        with self.transaction() as db:
            db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, value))

    # ------------------------------------------------------------------ tokens
    def token_generation(self, kind: str, student: str) -> int | None:
        """The latest generation of a person's tokens (revoked or not), or None."""
        rows = self._rows("SELECT MAX(generation) AS g FROM tokens WHERE kind = ? AND "
                          "student = ?", (kind, student))
        return rows[0]["g"] if rows and rows[0]["g"] is not None else None

    def add_token(self, digest: str, kind: str, student: str, generation: int, *,
                  revoke_others: bool = False) -> None:
        """Store a token's hash (kept when already there); ``revoke_others``: every earlier
        token of the person is revoked in the same transaction (a rotation)."""
        with self.transaction() as db:
            if revoke_others:
                db.execute("UPDATE tokens SET revoked_at = ? WHERE kind = ? AND student = ? "
                           "AND revoked_at IS NULL", (now_iso(), kind, student))
            db.execute("INSERT OR IGNORE INTO tokens VALUES (?, ?, ?, ?, ?, NULL)",
                       (digest, kind, student, generation, now_iso()))

    def token_owner(self, digest: str) -> tuple[str, str, int] | None:
        """``(kind, student, generation)`` of a token's hash that is not revoked, or None."""
        rows = self._rows("SELECT kind, student, generation FROM tokens WHERE hash = ? AND "
                          "revoked_at IS NULL", (digest,))
        return (rows[0]["kind"], rows[0]["student"], rows[0]["generation"]) if rows else None

    def token_live(self, kind: str, student: str, generation: int) -> bool:
        """Whether the person's token of that generation is stored and not revoked."""
        return bool(self._rows("SELECT 1 FROM tokens WHERE kind = ? AND student = ? AND "
                               "generation = ? AND revoked_at IS NULL",
                               (kind, student, generation)))

    # ------------------------------------------------------------------ the rate limit
    def attempts_since(self, student: str, since: float) -> list[float]:
        """The epoch times of ``student``'s hand-in attempts after ``since``, oldest first."""
        return [r["at"] for r in self._rows("SELECT at FROM attempts WHERE student = ? AND "
                                            "at > ? ORDER BY at", (student, since))]

    def count_attempt(self, student: str, assignment: str, outcome: str,
                      at: float | None = None) -> None:
        """One hand-in attempt of ``student`` (stored or refused), for the rate limit."""
        with self.transaction() as db:
            db.execute("INSERT INTO attempts (student, assignment, at, outcome) VALUES "
                       "(?, ?, ?, ?)", (student, assignment, time.time() if at is None else at,
                                        outcome[:200]))

    # ------------------------------------------------------------------ feedback policy
    def feedback_policy(self, assignment: str) -> tuple[str, str] | None:
        """``(before_due, after_due)`` levels set for ``assignment``, or None (the default)."""
        rows = self._rows("SELECT before_due, after_due FROM policies WHERE assignment = ?",
                          (assignment,))
        return (rows[0]["before_due"], rows[0]["after_due"]) if rows else None

    def set_feedback_policy(self, assignment: str, before_due: str, after_due: str) -> None:
        with self.transaction() as db:
            db.execute("INSERT OR REPLACE INTO policies VALUES (?, ?, ?, ?)",
                       (assignment, before_due, after_due, now_iso()))
