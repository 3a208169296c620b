"""The life of a run's kernels: one at a time, started when a step needs one, restarted within
a budget of restarts and the notebook's wall clock, and the steps run in it (a cell or an
export) with their deadline, interrupt and kill.

A fresh kernel after a failure gets the completed cells replayed (:mod:`.replay`) before any
new step runs in it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from . import messages
from .call import Call, Exec
from .capture import one_line
from .channels import KernelDied
from .kernel import Kernel
from .outcomes import CellOutcome, Limits
from .sandbox import require_sandbox

#: Fresh kernels a run may start to go on with the cells after a failure. The exports may use
#: one more, so that a failing last cell still leaves a kernel to evaluate them in.
MAX_RESTARTS = 3
#: After a cell or export runs past its time, the kernel is interrupted (SIGINT, a
#: KeyboardInterrupt in the student's code) and has this long to answer before it is killed.
INTERRUPT_GRACE = 2.0


@dataclass
class RunState:
    """What one notebook run has got so far: outcomes, failures, values."""

    cells: list[tuple[int, str]]
    wanted: dict[str, str]
    limits: Limits
    sandbox: bool
    started: float
    outcomes: dict[int, CellOutcome] = field(default_factory=dict)
    done: list[tuple[int, str]] = field(default_factory=list)  # completed: what a replay runs
    failures: list[tuple[str, str]] = field(default_factory=list)  # (run status, sentence)
    stop: str = ""  # set when no kernel may start any more, and why
    values: dict[str, Any] = field(default_factory=dict)
    export_errors: dict[str, str] = field(default_factory=dict)
    interrupts: int = 0  # steps interrupted that left the kernel alive

    @property
    def deadline(self) -> float:
        return self.started + self.limits.notebook_timeout


class KernelLife:
    """The run's kernel, started on demand, and the steps that run in it."""

    def __init__(self, state: RunState, on_restart: Callable[[KernelLife], None]) -> None:
        self.state = state
        self.on_restart = on_restart  # the replay, given each fresh kernel
        self.k: Kernel | None = None
        self.kernels = 0  # started so far; restarts = kernels - 1
        self.cell_names: dict[int, int] = {}  # this kernel's execution count -> cell index
        self.call: Call | None = None  # the request in flight

    def drop(self) -> None:
        if self.k is not None:
            k, self.k = self.k, None
            k.close()

    def kernel(self, *, for_exports: bool) -> Kernel | None:
        """The live kernel, or a fresh one with the completed cells replayed (None: no more)."""
        s = self.state
        while self.k is None:
            if s.stop:
                return None
            restarts = self.kernels - 1
            if restarts >= MAX_RESTARTS + (1 if for_exports else 0):
                if not for_exports:
                    return None  # the exports may still have their own restart
                s.stop = messages.restarts_used(restarts)
                return None
            if time.monotonic() >= s.deadline:
                s.stop = messages.notebook_ran_past(s.limits)
                return None
            self.k = self._start()
            if self.k is not None:
                self.on_restart(self)
        return self.k

    def _start(self) -> Kernel | None:
        """A fresh kernel that answers, or None with the failure (and ``stop``) recorded."""
        s = self.state
        first = self.kernels == 0
        self.kernels += 1
        k = Kernel(s.limits, sandbox=s.sandbox)
        problem = ""
        try:
            k.start()
            ready = k.wait_ready(min(s.deadline, time.monotonic() + s.limits.start_timeout))
        except KernelDied:
            ready = False
        except OSError as exc:  # the interpreter cannot be executed at all
            ready, problem = False, one_line(f"{exc.strerror or exc}: {exc.filename or ''}")
        if ready:
            self.cell_names = {}
            return k
        log = problem or one_line(k.log_tail())
        if not problem and k.proc is not None and k.proc.poll() is not None:
            log = f"it exited with code {k.proc.returncode}" + (f": {log}" if log else "")
        k.close()
        if s.sandbox:  # a sandbox that stopped working is no student's failure
            require_sandbox()
        if time.monotonic() >= s.deadline:
            status = "timeout"
            reason = messages.notebook_ran_past(s.limits) + " while the kernel was starting"
        else:
            status, reason = "error", messages.not_started(first, log)
        s.failures.append((status, reason))
        s.stop = reason
        return None

    # -- steps --------------------------------------------------------------------------------
    def execute(self, code: str, index: int | None = None,
                user_expressions: dict | None = None) -> tuple[Exec, float]:
        """Run one cell (``index``) or export; tracebacks later name the cell by its index."""
        assert self.k is not None and self.k.channels is not None
        s = self.state
        deadline = min(time.monotonic() + s.limits.cell_timeout, s.deadline)
        self.call = Call(self.k.channels, code, s.limits, user_expressions)
        ex = self.call.wait(deadline)
        count = ex.reply.get("execution_count")
        if index is not None and isinstance(count, int):
            self.cell_names[count] = index
        return ex, deadline

    def interrupt(self, ex: Exec, deadline: float) -> Exec | None:
        """After a step's own timeout (not the notebook's): interrupt the kernel and wait
        :data:`INTERRUPT_GRACE` for its reply. The step's outcome if the kernel answered
        (it lives on, with what the step had computed; the processes the step started are
        killed), else None (the caller kills the kernel)."""
        s = self.state
        if ex.status != "timeout" or deadline >= s.deadline or self.k is None:
            return None
        process = self.k.process
        pid = process.interrupt() if process is not None else None
        if pid is None or self.call is None:
            return None
        after = self.call.wait(min(s.deadline, time.monotonic() + INTERRUPT_GRACE))
        if after.status not in ("ok", "error") or not self.k.alive():
            return None
        process.kill_others(pid)  # type: ignore[union-attr]
        s.interrupts += 1
        return after

    def fatal(self, ex: Exec, what: str, deadline: float) -> tuple[str, str]:
        """(run status, sentence) for a step that timed out or lost its kernel; kills it."""
        assert self.k is not None
        s = self.state
        if ex.status == "timeout":
            self.k.kill()
            if deadline >= s.deadline:
                s.stop = messages.notebook_ran_past(s.limits)
                result = "timeout", f"{s.stop} in {what}"
            else:
                result = "timeout", messages.ran_past(what, s.limits.cell_timeout)
        else:
            process = self.k.process
            result = messages.death(process.exit_signal() if process else None,
                                    process.proc.returncode if process else None,
                                    what, s.limits)
        self.drop()
        return result
