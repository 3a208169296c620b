"""Recovery after a fatal cell, oversized messages and edge cases, unsandboxed (fast).

The sandboxed attacks (infinite loop, os._exit, memory and fork bombs between honest parts) are
in test_sandbox.py; these tests pin the mechanism itself: what is replayed, in which order,
what is never replayed, and the bounds on restarts and time. The kernel writes a log file
out here (unsandboxed runs can), which shows exactly which cells ran in which kernel.
"""

from __future__ import annotations

import threading
import time

import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_raw_cell

from autograder.execution import Limits, RunResult, life, run_notebook, run_notebooks, runner
from autograder.execution.channels import Channels
from autograder.execution.kernel import Kernel

pytestmark = pytest.mark.slow  # real (unsandboxed) kernels, one per test
FAST = Limits(cell_timeout=1.0, notebook_timeout=30)


def _logging_nb(log, *parts: tuple[str, str]):
    """Cells that append their name to ``log`` before doing their ``code``."""
    cells = [
        new_code_cell(f"open({str(log)!r}, 'a').write({name!r})\n{code}") for name, code in parts
    ]
    return new_notebook(cells=cells)


def test_loop_in_b_keeps_a_and_c_and_the_replay_skips_b(tmp_path):
    log = tmp_path / "log"
    nb = _logging_nb(
        log,
        ("a", "a = 1.5"),
        ("b", "while True:\n    pass"),
        ("c", "c = a * 2"),
    )
    r = run_notebook(nb, exports={"a": "a", "c": "c"}, limits=FAST, sandbox=False)
    # issue 10: a, b (interrupted: the kernel answers, nothing is replayed), then c
    assert log.read_text() == "ab" + "c"
    assert [c.status for c in r.cells] == ["ok", "timeout", "ok"]
    assert r.cells[1].message == "cell 1 ran past 1 s"
    assert r.status == "timeout" and r.message.startswith("cell 1 ran past 1 s")
    assert r.exports == {"a": 1.5, "c": 3.0} and r.export_errors == {}
    assert r.restarts == 0


def test_a_loop_that_ignores_the_interrupt_is_killed_and_the_replay_skips_it(tmp_path):
    log = tmp_path / "log"
    nb = _logging_nb(
        log,
        ("a", "a = 1.5"),
        ("b", "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\nb = 1\n"
              "while True:\n    pass"),
        ("c", "c = a * 2"),
    )
    r = run_notebook(nb, exports={"a": "a", "c": "c", "b": "b"}, limits=FAST, sandbox=False)
    assert log.read_text() == "ab" + "a" + "c"  # a, b (killed), replay of a only, then c
    assert [c.status for c in r.cells] == ["ok", "timeout", "ok"]
    assert r.cells[1].message == "cell 1 ran past 1 s"
    assert r.exports == {"a": 1.5, "c": 3.0} and "NameError" in r.export_errors["b"]
    assert r.restarts == 1


@pytest.mark.parametrize("linger, kept", [(runner.INTERRUPT_GRACE / 4, True),
                                          (runner.INTERRUPT_GRACE * 3, False)])
def test_an_interrupt_answered_within_the_grace_keeps_the_state(linger, kept):
    """A cell that catches KeyboardInterrupt and lingers: inside the grace its kernel (and
    what the cell computed) stays; past it the kernel is killed and the state is lost. The
    lingers lie a factor 4 inside and 3 outside the grace: a loaded machine (the interrupt's
    delivery, the reply) cannot move them across it, and a grace halved or tripled fails
    one side."""
    nb = new_notebook(cells=[new_code_cell(
        "import time\nx = 7\ntry:\n    while True:\n        pass\n"
        f"except KeyboardInterrupt:\n    time.sleep({linger})")])
    r = run_notebook(nb, exports={"x": "x"}, limits=FAST, sandbox=False)
    assert r.cells[0].status == "timeout" and r.cells[0].message == "cell 0 ran past 1 s"
    assert (r.exports == {"x": 7}) is kept, r.export_errors
    assert r.restarts == (0 if kept else 1)


def test_an_interrupted_cell_keeps_its_output_and_what_it_computed():
    nb = new_notebook(cells=[new_code_cell("answer = 42\nfor i in range(10**9):\n"
                                           "    print(i)")])
    r = run_notebook(nb, exports={"answer": "answer"}, limits=FAST, sandbox=False)
    assert r.exports == {"answer": 42} and r.restarts == 0
    assert r.cells[0].status == "timeout" and r.cells[0].output.startswith("0\n1\n2\n")
    assert r.message == ("cell 0 ran past 1 s; the grader interrupted it and went on with "
                         "what the kernel had computed")


def test_a_cell_failing_only_when_replayed_is_dropped_from_later_replays(tmp_path):
    log, flag = tmp_path / "log", tmp_path / "flag"
    nb = _logging_nb(
        log,
        (
            "a",
            f"import os\nif os.path.exists({str(flag)!r}):\n    os._exit(7)\n"
            f"open({str(flag)!r}, 'w')",
        ),
        ("b", "x = 1"),
        ("c", "import os\nos._exit(0)"),
        ("d", "d = x + 1"),
    )
    r = run_notebook(nb, exports={"d": "d", "x": "x"}, limits=FAST, sandbox=False)
    # a b c(dies) | a(dies on replay) | b (replay without a) d | exports in that same kernel
    assert log.read_text() == "abc" + "a" + "b" + "d"
    assert [c.status for c in r.cells] == ["error", "ok", "error", "ok"]
    assert r.cells[0].message == (
        "the kernel exited (code 7) while running cell 0 when it was run again after a restart"
    )
    assert r.status == "dead_kernel" and r.message.startswith("the kernel exited (code 0)")
    assert r.exports == {"d": 2, "x": 1} and r.restarts == 2


def test_restarts_are_bounded_and_the_exports_still_get_a_kernel(tmp_path, monkeypatch):
    monkeypatch.setattr(life, "MAX_RESTARTS", 2)
    log = tmp_path / "log"
    die = "import os\nos._exit(1)"
    nb = _logging_nb(
        log, ("a", "a = 1"), ("1", die), ("2", die), ("3", die), ("z", "z = 2"), ("y", "y = 3")
    )
    r = run_notebook(nb, exports={"a": "a", "z": "z"}, limits=FAST, sandbox=False)
    # three deaths use the two restarts; z and y never run; the exports get one more kernel
    assert log.read_text() == "a1" + "a2" + "a3" + "a"
    assert [c.status for c in r.cells] == ["ok", "error", "error", "error", "not_run", "not_run"]
    assert r.restarts == 3 and r.exports == {"a": 1}
    assert "NameError" in r.export_errors["z"]
    assert r.message.endswith(
        "; the 2 cells from cell 4 on did not run (the kernel was restarted 2 times, "
        "the most allowed)"
    )


def test_a_failing_export_does_not_lose_the_next_one(tmp_path):
    nb = new_notebook(cells=[new_code_cell("def f():\n    while True:\n        pass\nv = 4")])
    r = run_notebook(nb, exports={"loop": "f()", "v": "v"}, limits=FAST, sandbox=False)
    assert r.export_errors == {"loop": "export 'loop' ran past 1 s"}
    assert r.exports == {"v": 4} and r.status == "timeout" and r.restarts == 0  # interrupted


def test_the_notebook_limit_covers_the_replays():
    nb = new_notebook(
        cells=[
            new_code_cell("import time\ntime.sleep(1.5)\na = 1"),
            # ignores the interrupt (issue 10), so the kernel is killed and a is replayed
            new_code_cell("import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n"
                          "while True:\n    pass"),
            new_code_cell("c = 3"),
        ]
    )
    limits = Limits(cell_timeout=2.0, notebook_timeout=5.0)
    started = time.monotonic()
    r = run_notebook(nb, exports={"a": "a"}, limits=limits, sandbox=False)
    took = time.monotonic() - started
    assert r.status == "timeout" and "ran past" in r.message, r.message
    assert r.cells[2].status == "not_run"  # start + 1.5 + 2 + start + 1.5 (replay) > 5 s
    assert "the notebook ran past 5 s" in r.message
    assert r.exports == {} and "notebook ran past 5 s" in r.export_errors["a"]
    assert took < limits.notebook_timeout + 4  # the kill-and-reap waits are all that may add


def test_oversized_messages_leave_a_note_and_the_channels_work_after(tmp_path):
    nb = new_notebook(
        cells=[
            new_code_cell("print('x' * 5_000_000)"),
            new_code_cell("print('after')"),
            new_code_cell("raise ValueError('y' * 5_000_000)"),
            new_code_cell("z = 1\nprint('z')"),
        ]
    )
    limits = Limits(cell_timeout=5.0, output_bytes=10_000)
    r = run_notebook(nb, exports={"z": "z"}, limits=limits, sandbox=False)
    size = Kernel.frame_limit(limits)
    assert f"(output over {size} bytes dropped)" in r.cells[0].output
    assert r.cells[1].output == "after\n"  # iopub was reconnected
    assert r.cells[2].status == "error"  # not a timeout: the reply was dropped, not awaited
    assert r.cells[2].message == (
        f"cell 2 sent a reply over {size} bytes (a huge error message?), which was dropped"
    )
    assert r.cells[3].output == "z\n" and r.exports == {"z": 1}  # shell was reconnected
    assert r.status == "ok" and r.restarts == 0


def test_a_huge_export_is_refused_with_its_size(tmp_path):
    nb = new_notebook(cells=[new_code_cell("big = 'x' * 5_000_000")])
    r = run_notebook(nb, exports={"big": "big", "small": "len(big)"}, sandbox=False)
    assert r.export_errors == {"big": "ValueError: the value is larger than 1000000 bytes of JSON"}
    assert r.exports == {"small": 5_000_000} and r.status == "ok"


def test_a_kernel_that_never_starts_is_an_error_with_a_reason(monkeypatch):
    nb = new_notebook(cells=[new_code_cell("x = 1")])
    monkeypatch.setattr(Kernel, "python", "/nonexistent/python3")
    r = run_notebook(nb, exports={"x": "x"}, limits=FAST, sandbox=False)
    assert r.status == "error"
    assert (
        r.message.startswith("the kernel did not start: ") and "/nonexistent/python3" in r.message
    )
    assert [c.status for c in r.cells] == ["not_run"]
    assert r.export_errors["x"].startswith("not evaluated: the kernel did not start")
    monkeypatch.setattr(Kernel, "python", "/bin/false")  # runs, and exits at once
    r = run_notebook(nb, limits=FAST, sandbox=False)
    assert r.status == "error" and r.message == "the kernel did not start: it exited with code 1"
    assert r.seconds < 5


def test_zero_code_cells_and_non_code_cells_with_outputs():
    md = new_markdown_cell("# title")
    md["outputs"] = [{"output_type": "stream", "name": "stdout", "text": "fake"}]  # invalid
    raw = new_raw_cell("print('raw cells never run')")
    only_text = new_notebook()
    only_text.cells = [md, raw]  # as a hostile file may hold them: not nbformat-valid
    started = time.monotonic()
    empty = run_notebook(only_text, sandbox=False)
    assert (empty.status, empty.message, empty.cells, empty.exports) == ("ok", "", [], {})
    assert time.monotonic() - started < 0.5  # nothing to run: no kernel is started
    r = run_notebook(only_text, exports={"one": "1", "x": "x"}, sandbox=False)
    assert r.status == "ok" and r.cells == [] and r.exports == {"one": 1}
    assert "NameError" in r.export_errors["x"]
    stored = new_code_cell(
        "y = 2", outputs=[{"output_type": "stream", "name": "stdout", "text": "stored output"}]
    )
    mixed = new_notebook()
    mixed.cells = [md, stored, raw]
    mixed = run_notebook(mixed, exports={"y": "y"}, sandbox=False)
    assert [(c.index, c.status, c.output) for c in mixed.cells] == [(1, "ok", "")]
    assert mixed.exports == {"y": 2}


def test_an_internal_error_in_one_item_does_not_lose_the_others(monkeypatch):
    good = new_notebook(cells=[new_code_cell("v = 1")])
    bad = new_notebook(cells=[new_code_cell("v = 2")], metadata={"boom": True})
    real_go = runner.Runner.go

    def go(self):  # a fault inside the runner, for one notebook only
        if self.state.cells[0][1] == "v = 2":
            raise RuntimeError("disk full")
        return real_go(self)

    monkeypatch.setattr(runner.Runner, "go", go)
    real_run = runner.run_notebook

    def run(nb, **kw):  # a fault that escapes run_notebook itself
        if nb.metadata.get("boom") == "escape":
            raise OSError("no space left")
        return real_run(nb, **kw)

    monkeypatch.setattr(runner, "run_notebook", run)
    escaping = new_notebook(cells=[new_code_cell("v = 3")], metadata={"boom": "escape"})
    items = [(good, {"v": "v"}), (bad, {"v": "v"}), (escaping, {"v": "v"}), (good, {"v": "v"})]
    results = run_notebooks(items, jobs=2, sandbox=False)
    assert all(isinstance(r, RunResult) for r in results)
    assert [r.status for r in results] == ["ok", "error", "error", "ok"]
    assert [r.exports for r in results] == [{"v": 1}, {}, {}, {"v": 1}]
    assert results[1].message == "the grader could not run the notebook: RuntimeError: disk full"
    assert results[2].message == "the grader could not run item 2: OSError: no space left"
    assert results[1].export_errors == {"v": "not evaluated: the run failed"}


def test_a_shell_channel_libzmq_gave_up_on_cannot_hang_the_grader(monkeypatch):
    # As if reconnecting were impossible: a DEALER with a terminated connection blocks in
    # send() forever unless the send has a timeout; the cell's deadline must still end it.
    monkeypatch.setattr(life, "MAX_RESTARTS", 0)
    real_replace = Channels._replace
    monkeypatch.setattr(
        Channels,
        "_replace",
        lambda self, ch, mon: None if ch == "shell" else real_replace(self, ch, mon),
    )
    nb = new_notebook(
        cells=[new_code_cell("raise ValueError('y' * 5_000_000)"), new_code_cell("z = 1")]
    )
    done: list[RunResult] = []
    worker = threading.Thread(
        target=lambda: done.append(run_notebook(nb, limits=FAST, sandbox=False)), daemon=True
    )
    worker.start()
    worker.join(timeout=30)
    assert done, "the run hung in a send on a dead shell channel"
    assert [c.status for c in done[0].cells] == ["error", "timeout"]
