"""Run a notebook's code cells, then its exports, in a fresh kernel; hand back plain data.

This module is the thin entry point (as nbgrader's execute preprocessor is on nbclient): it
checks the inputs and the sandbox and hands back data. The work is one job per module:
:mod:`.kernel` (one kernel: :mod:`.processes` controls it, :mod:`.channels` talks to it),
:mod:`.call` (one execute_request), :mod:`.life` (the run's kernels and the steps run in
them), :mod:`.replay` (the completed cells run again after a crash), :mod:`.phases` (the
cells, then the exports) and :mod:`.messages` (every sentence).

The loop is ours rather than nbclient's: outputs are capped as they arrive and never stored in
the notebook, every wait has a wall-clock deadline (per cell and per notebook), and a cell that
overstays is first interrupted (SIGINT to the kernel process, as Jupyter's interrupt button):
if the kernel answers within :data:`.life.INTERRUPT_GRACE` seconds, the cell is marked ``timeout``,
the processes it started are killed, and the run goes on in the same kernel with everything
computed so far (an answer assigned before a long loop counts). Otherwise (a C-level loop, a
swallowed KeyboardInterrupt) the kernel is killed, which nothing can resist. An export that
overstays is treated the same way. Cell metadata and tags are ignored on purpose.

Recovery: when a cell ignores the interrupt, kills its kernel or hits a limit, the student
keeps what came before. The run starts a fresh kernel, replays the cells that completed (same
order, same limits; never a cell that caused a failure), marks the bad cell, skips it and goes
on; the exports run at the end as usual. At most :data:`.life.MAX_RESTARTS` restarts serve the
cells, plus one for the exports, and the notebook's wall-clock limit covers everything,
replays included, so no notebook can make grading take longer than ``notebook_timeout`` plus a
few kill-and-reap waits of a few seconds each.

Edge cases, each with a status and a sentence (tested in tests/test_recovery.py):

- a kernel that never starts (bad interpreter, broken install): status ``"error"``, "the
  kernel did not start: it exited with code 1: <its last log line>"; cells ``"not_run"``,
  exports "not evaluated: ..." (in the sandbox, a sandbox that stopped working raises
  SandboxUnavailable instead);
- no code cells: no kernel is started unless there are exports, which then run alone;
- markdown/raw cells, and stored outputs of any cell, are never read, whatever they hold;
- a message over the grader's frame cap (``Kernel.frame_limit``): libzmq drops it and the
  channel is reconnected; the cell's output ends with "(output over N bytes dropped)", and a
  lost reply (a huge traceback) makes the cell an ``"error"`` saying so, not a timeout;
- an export value over ``Limits.export_bytes``: that export's error says "the value is larger
  than N bytes of JSON" (the kernel refuses it, and the grader checks again);
- in :func:`run_notebooks`, a fault of the grader in one item is that item's status
  ``"error"`` with a message naming the exception; the other items are unaffected.

Examples
--------
>>> import nbformat
>>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 6 * 7\\nprint(x)")])
>>> result = run_notebook(nb, exports={"x": "x"}, sandbox=False)
>>> result.status, result.cells[0].output, result.exports
('ok', '42\\n', {'x': 42})
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from . import life, messages, phases
from .exports import check_source
from .life import INTERRUPT_GRACE, KernelLife, RunState
from .outcomes import CellOutcome, Limits, RunResult
from .replay import replay
from .sandbox import SandboxUnavailable, require_sandbox

__all__ = ["INTERRUPT_GRACE", "Runner", "run_notebook", "run_notebooks"]

DEFAULT_LIMITS = Limits()


def _cells(nb: Any) -> list[tuple[int, str]]:
    """(index, source) of each code cell; a clear error for anything that is not a notebook."""
    cells = nb.get("cells") if isinstance(nb, Mapping) else None
    if not isinstance(cells, list):
        raise TypeError(f"run_notebook needs a notebook with a 'cells' list, got {type(nb)}")
    code = []
    for i, cell in enumerate(cells):
        if not isinstance(cell, Mapping) or "cell_type" not in cell:
            raise ValueError(f"cell {i} of the notebook has no cell_type")
        if cell["cell_type"] != "code":
            continue
        source = cell.get("source", "")
        if isinstance(source, list) and all(isinstance(s, str) for s in source):
            source = "".join(source)
        if not isinstance(source, str):
            raise ValueError(f"cell {i} has a source that is not text")
        code.append((i, source))
    return code


def _check_exports(exports: Mapping[str, str] | None) -> dict[str, str]:
    if exports is None:
        return {}
    if not isinstance(exports, Mapping):
        raise TypeError(f"exports must map names to Python source, got {type(exports)}")
    for name, source in exports.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"export name {name!r} is not a non-empty string")
        check_source(name, source)
    return dict(exports)


def run_notebook(
    nb: Any,
    *,
    exports: Mapping[str, str] | None = None,
    limits: Limits = DEFAULT_LIMITS,
    sandbox: bool = True,
) -> RunResult:
    """Run every code cell of ``nb`` in order in a fresh kernel, then evaluate ``exports``.

    Parameters
    ----------
    nb
        A notebook (``nbformat.NotebookNode`` or the same as plain dicts). Only code cells run;
        their metadata, tags and stored outputs are ignored, and so are other cells entirely.
    exports
        Name -> Python source whose last line is an expression; each runs after the cells as
        a cell of its own, with its own timeout, and its value comes back JSON-plain.
    limits
        Timeouts and resource limits.
    sandbox
        Run inside bubblewrap (the default). If bwrap does not work, SandboxUnavailable is
        raised; ``False`` is the instructor's explicit unsafe mode (limits and timeouts stay).

    Returns
    -------
    RunResult
        Plain data. An error in one cell does not stop the later ones; a timeout, a dead
        kernel or a limit is survived by restarting (see the module's docstring), and
        ``status``/``message`` name the first such failure. A fault of the grader itself comes
        back as status ``"error"`` with a message naming it, never as an exception.
    """
    started = time.monotonic()
    if not isinstance(limits, Limits):
        raise TypeError(f"limits must be a Limits, got {type(limits)}")
    cells = _cells(nb)
    wanted = _check_exports(exports)
    if sandbox:
        require_sandbox()
    run = Runner(RunState(cells, wanted, limits, sandbox, started))
    try:
        return run.go()
    except SandboxUnavailable:
        raise
    except Exception as exc:  # a grader fault: say so as data, the batch goes on
        return _grader_error(cells, wanted, exc, started, sandbox)
    finally:
        run.life.drop()


def _grader_error(
    cells: list[tuple[int, str]],
    wanted: Mapping[str, str],
    exc: BaseException,
    started: float,
    sandbox: bool,
) -> RunResult:
    return RunResult(
        "error",
        messages.grader_error(exc),
        [CellOutcome(i, "not_run") for i, _ in cells],
        {},
        {name: "not evaluated: the run failed" for name in wanted},
        time.monotonic() - started,
        sandboxed=sandbox,
    )


class Runner:
    """One notebook run: the cells phase, then the exports phase, in the run's kernels."""

    def __init__(self, state: RunState) -> None:
        self.state = state
        self.life = KernelLife(state, on_restart=replay)

    def go(self) -> RunResult:
        s = self.state
        if s.cells or s.wanted:  # nothing to run needs no kernel
            phases.run_cells(self.life)
            phases.run_exports(self.life)
        cells = [s.outcomes.get(index) or CellOutcome(index, "not_run") for index, _ in s.cells]
        status, message = messages.summary(
            s.failures, cells, stop=s.stop, kernels=self.life.kernels,
            interrupts=s.interrupts, max_restarts=life.MAX_RESTARTS)  # read now: tests lower it
        return RunResult(status, message, cells, s.values, s.export_errors,
                         time.monotonic() - s.started, sandboxed=s.sandbox,
                         restarts=max(0, self.life.kernels - 1))


def run_notebooks(
    items: list[tuple[Any, Mapping[str, str] | None]],
    *,
    jobs: int | None = None,
    limits: Limits = DEFAULT_LIMITS,
    sandbox: bool = True,
) -> list[RunResult]:
    """:func:`run_notebook` for each (notebook, exports), ``jobs`` at a time, in input order.

    Each run owns its kernel; threads overlap one run's kernel start with another's cells.
    Every input is checked, and the sandbox probed, before any kernel starts. An item whose run
    fails inside the grader gets a RunResult with status ``"error"`` naming the problem; the
    other items are not affected. Only SandboxUnavailable stops the batch.
    """
    jobs = jobs if jobs is not None else (os.cpu_count() or 1)
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    checked = []
    for n, item in enumerate(items):
        if not isinstance(item, tuple | list) or len(item) != 2:
            raise TypeError(f"item {n} is not a (notebook, exports) pair")
        _cells(item[0])
        checked.append((item[0], _check_exports(item[1])))
    if sandbox:
        require_sandbox()

    def one(n: int, nb: Any, ex: dict[str, str]) -> RunResult:
        # run_notebook turns its own faults into data already; this also covers anything that
        # escapes it, so that one item can never lose the results of the others. A sandbox
        # that stops working is not an item's problem: it still stops the batch.
        started = time.monotonic()
        try:
            return run_notebook(nb, exports=ex, limits=limits, sandbox=sandbox)
        except SandboxUnavailable:
            raise
        except Exception as exc:
            result = _grader_error(_cells(nb), ex, exc, started, sandbox)
            result.message = result.message.replace("the notebook", f"item {n}", 1)
            return result

    if jobs == 1 or len(checked) <= 1:
        return [one(n, nb, ex) for n, (nb, ex) in enumerate(checked)]
    with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="agx-run") as pool:
        futures = [pool.submit(one, n, nb, ex) for n, (nb, ex) in enumerate(checked)]
        return [f.result() for f in futures]
