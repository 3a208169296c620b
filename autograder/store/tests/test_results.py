"""Which stored result each view reads: the one last recorded into nbgrader's gradebook (the
feedback pages), and the one a student's grade shows (export, similarity)."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

from autograder.store import Store

T = datetime(2014, 11, 21, 9, tzinfo=UTC)


def _graded(store: Store, version_id: int, score: float, *, recorded: bool) -> None:
    job = store.claim_version("a test", version_id).job
    result = {"status": "graded", "parts": [{"points": score, "max_points": 6.0}]}
    assert store.complete(job.id, "a test", result, recorded=recorded, late_by=None,
                          penalty=None)


def test_the_recorded_result_is_the_newest_recorded_row_not_the_newest_row(tmp_path) -> None:
    store = Store(tmp_path / "c")
    v1, _ = store.add_version("a", "ann", b"1", T, "t", "web", "o")
    _graded(store, v1.id, 4.0, recorded=True)
    _graded(store, v1.id, 5.0, recorded=False)  # a regrade whose recording failed
    assert store.recorded_result("a", "ann").score == 4.0
    assert store.result(v1.id).score == 5.0  # the version's newest, whatever its recording
    _graded(store, v1.id, 6.0, recorded=True)
    assert store.recorded_result("a", "ann").score == 6.0
    assert store.recorded_result("a", "bob") is None
    assert store.recorded_result("b", "ann") is None


def test_an_older_version_finishing_late_is_not_the_recorded_one(tmp_path) -> None:
    store = Store(tmp_path / "c")
    old, _ = store.add_version("a", "ann", b"1", T, "t", "web", "o")
    new, _ = store.add_version("a", "ann", b"2", T + timedelta(minutes=1), "t", "web", "o")
    _graded(store, new.id, 6.0, recorded=True)
    _graded(store, old.id, 2.0, recorded=False)  # stored only: never the gradebook's
    recorded = store.recorded_result("a", "ann")
    assert (recorded.version_id, recorded.score) == (new.id, 6.0)
