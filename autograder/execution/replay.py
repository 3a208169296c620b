"""Replay after a crash: a fresh kernel runs the cells that completed before it, in order and
under the same limits, so the student keeps what came before the bad cell.

A cell that now fails (it behaves differently the second time) is marked and never replayed
again; a replay cut short by the notebook's wall clock only says so.
"""

from __future__ import annotations

from . import messages
from .life import KernelLife


def replay(life: KernelLife) -> None:
    """Run ``life``'s completed cells again in its new kernel; stop at the first that fails."""
    s = life.state
    for index, source in list(s.done):
        ex, deadline = life.execute(source, index)
        if ex.status in ("ok", "error"):
            continue
        status, sentence = life.fatal(ex, f"cell {index}", deadline)
        if not sentence.startswith(messages.notebook_ran_past(s.limits)):
            # The cell's own doing: mark it, and never replay it again.
            sentence += " when it was run again after a restart"
            cell = s.outcomes[index]
            cell.status = "timeout" if ex.status == "timeout" else "error"
            cell.message = sentence
            s.done.remove((index, source))
        else:
            sentence += " (run again after a restart)"
        s.failures.append((status, sentence))
        return
