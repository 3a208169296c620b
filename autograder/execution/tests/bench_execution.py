"""Seconds per run of a 15-cell notebook, honest and with one recovery, sequential and parallel.

``python -m autograder.execution.tests.bench_execution [runs] [--unsafe-no-sandbox]`` prints
one line per case. The notebook is 15 small numpy cells and 2 exports, like a graded exam
notebook; the recovery cases put a fatal cell (``os._exit``, or an endless loop with a 1 s
cell timeout) in cell 7, so the run restarts once and replays cells 0-6.

Examples
--------
>>> nb, exports = notebook(fatal=None)
>>> len(nb.cells), sorted(exports)
(15, ['q', 'total'])
"""

from __future__ import annotations

import sys
import time

from nbformat.v4 import new_code_cell, new_notebook

from autograder.execution.outcomes import Limits
from autograder.execution.runner import run_notebooks

FATAL = {"exit": "import os\nos._exit(1)", "loop": "while True:\n    pass"}


def notebook(fatal: str | None) -> tuple[object, dict[str, str]]:
    """The 15-cell notebook and its exports; ``fatal`` names the bad cell 7, if any."""
    cells = ["import numpy as np\nq = np.zeros(6)"]
    cells += [f"q[{i % 6}] += {i} * 0.1\nprint(q.sum())" for i in range(1, 14)]
    cells.append("total = float(q.sum())")
    if fatal is not None:
        cells[7] = FATAL[fatal]
    return new_notebook(cells=[new_code_cell(c) for c in cells]), {"q": "q", "total": "total"}


def measure(fatal: str | None, jobs: int, runs: int, sandbox: bool) -> float:
    """Wall-clock seconds per run for ``runs`` runs, ``jobs`` at a time."""
    limits = Limits(cell_timeout=1.0 if fatal == "loop" else 10.0)
    items = [notebook(fatal)] * runs
    started = time.perf_counter()
    results = run_notebooks(items, jobs=jobs, limits=limits, sandbox=sandbox)
    seconds = (time.perf_counter() - started) / runs
    want = 1 if fatal else 0
    bad = [r.message for r in results if r.restarts != want or set(r.exports) != {"q", "total"}]
    if bad:
        raise RuntimeError(f"unexpected run: {bad[0]}")
    return seconds


def main(argv: list[str]) -> None:
    sandbox = "--unsafe-no-sandbox" not in argv
    numbers = [a for a in argv if a.isdigit()]
    runs = int(numbers[0]) if numbers else 6
    print(
        f"15-cell notebook + 2 exports, {runs} runs per case, sandbox={'on' if sandbox else 'off'}"
    )
    for fatal, label in (
        (None, "honest"),
        ("exit", "one recovery (os._exit in cell 7)"),
        ("loop", "one recovery (loop in cell 7, 1 s timeout)"),
    ):
        for jobs in (1, 2):
            s = measure(fatal, jobs, runs, sandbox)
            print(f"  {label:44s} jobs={jobs}: {s:.2f} s/run")


if __name__ == "__main__":
    main(sys.argv[1:])
