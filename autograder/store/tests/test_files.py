"""The store's files: new folders are made durable, and the sweep removes only what no row
names and only once it is old enough."""

from __future__ import annotations

import os
import time
from datetime import UTC, datetime

from autograder.store import Store, durable_write, files

WHEN = datetime(2014, 11, 21, 9, tzinfo=UTC)


def test_a_write_into_new_folders_fsyncs_each_new_folder_s_parent(tmp_path, monkeypatch):
    synced: list[str] = []
    real_fsync = os.fsync

    def observe(fd: int) -> None:
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", observe)
    target = tmp_path / "submitted" / "ann" / "a" / "versions" / "x.ipynb"
    (tmp_path / "submitted").mkdir()
    durable_write(target, b"{}")
    folders = [p for p in synced if os.path.isdir(p)]
    # submitted/ann, submitted/ann/a and .../versions are new: their parents are fsynced,
    # and the file's own folder after the rename
    assert folders == [str(tmp_path / "submitted"), str(tmp_path / "submitted" / "ann"),
                       str(tmp_path / "submitted" / "ann" / "a"), str(target.parent)]


def test_the_sweep_keeps_what_rows_name_and_what_is_young(tmp_path) -> None:
    store = Store(tmp_path / "c")
    kept, _ = store.add_version("a", "ann", b"{}", WHEN, "t", "web", "o")
    folder = (store.root / kept.file).parent
    orphan = folder / ("0" * 64 + ".ipynb")
    temp = folder / f".{orphan.name}.1.2{files.TEMP_SUFFIX}"
    young = folder / ("1" * 64 + ".ipynb")
    for p in (orphan, temp, young):
        p.write_text("{}")
    old = time.time() - 61
    for p in (orphan, temp, store.root / kept.file):
        os.utime(p, (old, old))
    assert store.sweep_leftovers(older_than=60.0) == (1, 1)
    assert sorted(p.name for p in folder.iterdir()) == sorted([young.name, kept.sha256 +
                                                              ".ipynb"])
    assert store.read_bytes(kept) == b"{}"

