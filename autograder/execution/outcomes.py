"""The plain-data types of the execution layer: what a run may use and what it hands back.

Nothing here refers to kernels or sandboxes, so the grading layer can build, store and compare
these objects without starting anything.

Examples
--------
>>> limits = Limits(cell_timeout=2.0)
>>> limits.cell_timeout, limits.memory_bytes // 1024**3
(2.0, 2)
>>> Limits(cell_timeout=0)
Traceback (most recent call last):
...
ValueError: Limits.cell_timeout must be > 0, got 0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

CELL_STATUSES = ("ok", "error", "timeout", "not_run")
RUN_STATUSES = ("ok", "timeout", "dead_kernel", "limit", "error")


@dataclass(frozen=True)
class Limits:
    """Resource limits of one notebook run.

    Parameters
    ----------
    cell_timeout
        Wall-clock seconds one cell (or one export) may run before the kernel is killed.
    notebook_timeout
        Wall-clock seconds for the whole run, kernel start and exports included.
    cpu_seconds
        ``RLIMIT_CPU`` of every process in the kernel's sandbox.
    memory_bytes
        ``RLIMIT_AS`` (address space) of every process in the sandbox.
    max_processes
        ``RLIMIT_NPROC``; threads count too. Enforced only in the sandbox, where the kernel runs
        under a uid of its own (root ignores this limit).
    output_bytes
        Stream/text output kept per cell; the rest is dropped as it arrives.
    file_bytes
        ``RLIMIT_FSIZE``: the largest file a process may write.
    open_files
        ``RLIMIT_NOFILE``.
    export_bytes
        Largest JSON text accepted for one export value.
    tmp_bytes
        Size of the sandbox's private ``/tmp`` (memory-backed), which is also the writable cwd.
    start_timeout
        Wall-clock seconds the kernel may take to answer its first request.
    """

    cell_timeout: float = 10.0
    notebook_timeout: float = 120.0
    cpu_seconds: int = 120
    memory_bytes: int = 2 * 1024**3
    max_processes: int = 64
    output_bytes: int = 200_000
    file_bytes: int = 64 * 1024**2
    open_files: int = 256
    export_bytes: int = 1_000_000
    tmp_bytes: int = 256 * 1024**2
    start_timeout: float = 30.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise TypeError(f"Limits.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"Limits.{f.name} must be > 0, got {value!r}")


@dataclass
class CellOutcome:
    """What happened to one code cell.

    ``index`` is the cell's index in the notebook given (markdown cells count), and ``message``
    uses that same number. ``traceback`` holds the error's frames that lie in the student's own
    cells, as plain text, capped like ``output``.
    """

    index: int
    status: str
    message: str = ""
    output: str = ""
    traceback: str = ""
    seconds: float = 0.0


@dataclass
class RunResult:
    """The outcome of one notebook run, as plain data.

    ``status`` is ``"ok"`` when the kernel lived through every code cell and every export (cells
    may still have failed: see ``cells``). Otherwise it names the first failure (``"timeout"``,
    ``"dead_kernel"``, ``"limit"``, or ``"error"`` for a kernel that did not start or a fault of
    the grader), and ``message`` holds that failure's sentence first ("cell 4 ran past 10 s"),
    then any later ones and what became of the rest. After such a failure the run goes on in a
    fresh kernel (``restarts`` counts them): the failing cell is marked ``"timeout"`` or
    ``"error"`` with its sentence in its ``message``, and only cells that could not be reached
    within the restart and time budget are ``"not_run"``.
    """

    status: str
    message: str
    cells: list[CellOutcome]
    exports: dict[str, Any] = field(default_factory=dict)
    export_errors: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0
    sandboxed: bool = True
    restarts: int = 0
