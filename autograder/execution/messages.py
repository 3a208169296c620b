"""The sentences of a run: every status's wording in one place, so the runner's steps only
say *what* happened and this module says it to the student.

Examples
--------
>>> error_message(3, {"ename": "MemoryError", "evalue": ""}, Limits())
'cell 3 raised MemoryError (the memory limit is 2 GiB)'
>>> export_failure({"ename": "NameError", "evalue": "name 'x' is not defined"})
"NameError: name 'x' is not defined"
>>> ran_past("cell 4", 10.0)
'cell 4 ran past 10 s'
"""

from __future__ import annotations

import signal
from typing import Any

from .capture import one_line
from .outcomes import CellOutcome, Limits


def restarts_used(restarts: int) -> str:
    """Why a run starts no more kernels after the most restarts allowed."""
    return f"the kernel was restarted {restarts} times, the most allowed"


def ran_past(what: str, seconds: float) -> str:
    """A step (``"cell 4"``, ``"export 'x'"``) that overstayed its own time limit."""
    return f"{what} ran past {seconds:g} s"


def notebook_ran_past(limits: Limits) -> str:
    return f"the notebook ran past {limits.notebook_timeout:g} s"


def lost_cell_reply(index: int, frame_limit: int) -> str:
    return (f"cell {index} sent a reply over {frame_limit} bytes (a huge error message?),"
            " which was dropped")


def lost_export_reply(frame_limit: int) -> str:
    return f"the reply was over {frame_limit} bytes and was dropped"


def dropped_output(frame_limit: int) -> str:
    return f"(output over {frame_limit} bytes dropped)"


def error_message(index: int, reply: dict[str, Any], limits: Limits) -> str:
    """The sentence of a cell that raised, with the limit behind a resource error."""
    ename = one_line(str(reply.get("ename", "Error")), 80)
    evalue = one_line(str(reply.get("evalue", "")), 240)
    text = f"cell {index} raised {ename}: {evalue}" if evalue else f"cell {index} raised {ename}"
    if "MemoryError" in ename:
        text += f" (the memory limit is {limits.memory_bytes / 1024**3:.3g} GiB)"
    elif ename == "BlockingIOError" and "temporarily unavailable" in evalue:
        text += f" (the limit is {limits.max_processes} processes and threads)"
    return text


def export_failure(reply: dict[str, Any]) -> str:
    ename = one_line(str(reply.get("ename", "Error")), 80)
    evalue = one_line(str(reply.get("evalue", "")), 240)
    return f"{ename}: {evalue}" if evalue else ename


def death(sig: int | None, returncode: int | None, what: str,
          limits: Limits) -> tuple[str, str]:
    """(run status, sentence) for a kernel that died while running ``what``, from the signal
    that ended it (or its exit code)."""
    if sig == signal.SIGXCPU:
        return "limit", f"the kernel used up its {limits.cpu_seconds} s of CPU time in {what}"
    if sig == signal.SIGXFSZ:
        return "limit", f"{what} wrote a file larger than {limits.file_bytes} bytes"
    if sig == signal.SIGKILL:  # the grader kills only after it has named the cause itself
        return "limit", (
            f"the kernel was killed (SIGKILL) while running {what}: the CPU hard limit "
            f"({limits.cpu_seconds} s) and the out-of-memory killer end a process that way"
        )
    if sig is not None:
        name = signal.Signals(sig).name if sig in signal.valid_signals() else str(sig)
        return "dead_kernel", f"the kernel was killed by {name} while running {what}"
    return "dead_kernel", f"the kernel exited (code {returncode}) while running {what}"


def not_started(first: bool, log: str) -> str:
    what = "start" if first else "restart"
    return f"the kernel did not {what}" + (f": {log}" if log else "")


def grader_error(exc: BaseException) -> str:
    return "the grader could not run the notebook: " + one_line(f"{type(exc).__name__}: {exc}")


def summary(failures: list[tuple[str, str]], cells: list[CellOutcome], *, stop: str,
            kernels: int, interrupts: int, max_restarts: int) -> tuple[str, str]:
    """The first failure's status, and one sentence of all failures and what followed."""
    if not failures:
        return "ok", ""
    status = failures[0][0]
    sentences = [s for _, s in failures]
    message = "; ".join(sentences[:3])
    if len(sentences) > 3:
        message += f"; and {len(sentences) - 3} more failure(s)"
    skipped = [c.index for c in cells if c.status == "not_run"]
    if skipped and len(skipped) < len(cells):  # (none ran: the one sentence says why)
        why = stop or restarts_used(max_restarts)
        which = f"cell {skipped[0]}" if len(skipped) == 1 else f"the {len(skipped)} cells"
        which += f" from cell {skipped[0]} on" if len(skipped) > 1 else ""
        message += f"; {which} did not run" + ("" if why in sentences else f" ({why})")
    elif kernels > 1:
        message += "; the grader restarted the kernel and ran the other cells"
    if interrupts:
        message += "; the grader interrupted it and went on with what the kernel had computed"
    return status, message
