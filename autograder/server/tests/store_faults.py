"""A full disk as the store meets it, for the server's tests: every transaction fails with
SQLite's own error, raised inside the store's real transaction (so its rollback and its
conversion to :class:`~autograder.store.StoreFull` are what is tested)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import pytest

import autograder.store


@contextlib.contextmanager
def full_store(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Within the block, every write of the store fails as SQLite does on a full disk."""
    real = autograder.store.Store.transaction

    @contextlib.contextmanager
    def full(self):
        with real(self):
            raise autograder.store.OperationalError("database or disk is full")
            yield  # pragma: no cover

    with monkeypatch.context() as m:
        m.setattr(autograder.store.Store, "transaction", full)
        yield
