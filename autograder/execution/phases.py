"""The two phases of a run: the notebook's code cells in order, then the exports, each step in
the run's current kernel (:class:`.life.KernelLife`), each outcome recorded in its state.
"""

from __future__ import annotations

import secrets

from . import messages
from .capture import student_traceback
from .channels import Channels
from .exports import export_request, parse_value
from .life import KernelLife
from .outcomes import CellOutcome


def run_cells(life: KernelLife) -> None:
    """Every code cell in order; an error goes on, a timeout or death restarts the kernel."""
    s = life.state
    for index, source in s.cells:
        if not source.strip():
            s.outcomes[index] = CellOutcome(index, "ok")
            continue
        if life.kernel(for_exports=False) is None:
            break
        ex, deadline = life.execute(source, index)
        interrupted = life.interrupt(ex, deadline)
        if interrupted is not None:  # its state stays; it is never replayed
            sentence = messages.ran_past(f"cell {index}", s.limits.cell_timeout)
            s.outcomes[index] = CellOutcome(index, "timeout", output=interrupted.output,
                                            message=sentence, seconds=ex.seconds)
            s.failures.append(("timeout", sentence))
            continue
        cell = CellOutcome(index, ex.status, output=ex.output, seconds=ex.seconds)
        s.outcomes[index] = cell
        if ex.status in ("ok", "error"):
            s.done.append((index, source))
        if ex.status == "error":
            if ex.lost_reply:
                cell.message = messages.lost_cell_reply(index, Channels.frame_limit(s.limits))
            else:
                cell.message = messages.error_message(index, ex.reply, s.limits)
                cell.traceback = student_traceback(ex.reply.get("traceback"), life.cell_names)
        elif ex.status != "ok":
            status, sentence = life.fatal(ex, f"cell {index}", deadline)
            cell.status = "timeout" if ex.status == "timeout" else "error"
            cell.message = sentence
            s.failures.append((status, sentence))


def run_exports(life: KernelLife) -> None:
    """Each export as a step of its own; its value, or a sentence saying why there is none."""
    s = life.state
    nonce = secrets.token_hex(8)
    for name, source in s.wanted.items():
        if life.kernel(for_exports=True) is None:
            reason = s.stop or (s.failures[-1][1] if s.failures else "no kernel")
            s.export_errors[name] = f"not evaluated: {reason}"
            continue
        code, expr = export_request(source, nonce=nonce, limit=s.limits.export_bytes)
        ex, deadline = life.execute(code, user_expressions={nonce: expr})
        if life.interrupt(ex, deadline) is not None:
            sentence = messages.ran_past(f"export {name!r}", s.limits.cell_timeout)
            s.export_errors[name] = sentence
            s.failures.append(("timeout", sentence))
            continue
        if ex.status == "ok":
            _take_value(life, name, nonce, ex.reply)
        elif ex.status == "error":
            s.export_errors[name] = (
                messages.lost_export_reply(Channels.frame_limit(s.limits)) if ex.lost_reply
                else messages.export_failure(ex.reply))
        else:
            status, sentence = life.fatal(ex, f"export {name!r}", deadline)
            s.export_errors[name] = sentence
            s.failures.append((status, sentence))


def _take_value(life: KernelLife, name: str, nonce: str, reply: dict) -> None:
    """The export's value from its reply's user expression, checked again here."""
    s = life.state
    answer = reply.get("user_expressions", {})
    answer = answer.get(nonce) if isinstance(answer, dict) else None
    if not isinstance(answer, dict) or answer.get("status") != "ok":
        s.export_errors[name] = messages.export_failure(answer if isinstance(answer, dict)
                                                        else {})
        return
    data = answer.get("data")
    try:
        s.values[name] = parse_value(data.get("text/plain") if isinstance(data, dict) else None,
                                     s.limits.export_bytes)
    except ValueError as exc:
        s.export_errors[name] = str(exc)
