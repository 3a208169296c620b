"""Run a notebook's code cells, then its exports, in a fresh kernel; hand back plain data.

The loop is ours rather than nbclient's: outputs are capped as they arrive and never stored in
the notebook, every wait has a wall-clock deadline (per cell and per notebook), and a cell that
overstays is answered by killing the kernel, which no C-level loop or swallowed
KeyboardInterrupt can resist. Cell metadata and tags are ignored on purpose.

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
import secrets
import signal
import time
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from .capture import CappedText, one_line, student_traceback
from .exports import check_source, export_request, parse_value
from .kernel import Kernel, KernelDied
from .results import CellOutcome, Limits, RunResult
from .sandbox import SandboxUnavailable, sandbox_status

DEFAULT_LIMITS = Limits()
_IDLE_GRACE = 1.0  # after the reply, how long to wait for the last outputs on iopub


@dataclass
class _Exec:
    """The raw outcome of one execute_request."""

    status: str  # ok | error | timeout | died
    output: str = ""
    reply: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0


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


def _execute(
    k: Kernel, code: str, deadline: float, limits: Limits, *, user_expressions: dict | None = None
) -> _Exec:
    start = time.monotonic()
    msg_id = k.send(
        "execute_request",
        {
            "code": code,
            "silent": False,
            "store_history": user_expressions is None,
            "user_expressions": user_expressions or {},
            "allow_stdin": False,
            "stop_on_error": False,
        },
    )
    out = CappedText(limits.output_bytes)
    reply: dict[str, Any] | None = None
    idle = False
    wait_until = deadline
    while reply is None or not idle:
        try:
            got = k.recv(wait_until)
        except KernelDied:
            return _Exec("died", out.text(), seconds=time.monotonic() - start)
        if got is None:
            if reply is not None:  # iopub lost its idle (e.g. an oversized frame): reply counts
                break
            return _Exec("timeout", out.text(), seconds=time.monotonic() - start)
        channel, msg = got
        if msg.get("parent_header", {}).get("msg_id") != msg_id:
            continue
        content = msg.get("content")
        if not isinstance(content, dict):
            continue
        kind = msg.get("header", {}).get("msg_type")
        if channel == "shell":
            if kind == "execute_reply":
                reply = content
                wait_until = min(deadline, time.monotonic() + _IDLE_GRACE)
        elif kind == "stream":
            out.add(content.get("text"))
        elif kind in ("execute_result", "display_data", "update_display_data"):
            data = content.get("data")
            if isinstance(data, dict) and isinstance(data.get("text/plain"), str):
                out.add(data["text/plain"] + "\n")
        elif kind == "status" and content.get("execution_state") == "idle":
            idle = True
    assert reply is not None
    status = "ok" if reply.get("status") == "ok" else "error"
    return _Exec(status, out.text(), reply, time.monotonic() - start)


def _wait_ready(k: Kernel, deadline: float) -> bool:
    """Until the kernel answers on shell and its iopub reaches us (its welcome or a status)."""
    shell_ok = iopub_ok = False
    next_ask = 0.0
    while not (shell_ok and iopub_ok):
        now = time.monotonic()
        if now >= next_ask and not (shell_ok and iopub_ok):
            k.send("kernel_info_request", {})
            next_ask = now + 0.25
        got = k.recv(min(deadline, next_ask))
        if got is None:
            if time.monotonic() >= deadline:
                return False
            continue
        channel, msg = got
        if channel == "shell" and msg["header"].get("msg_type") == "kernel_info_reply":
            shell_ok = True
        elif channel == "iopub":
            iopub_ok = True
    return True


def _error_message(index: int, reply: dict[str, Any], limits: Limits) -> str:
    ename = one_line(str(reply.get("ename", "Error")), 80)
    evalue = one_line(str(reply.get("evalue", "")), 240)
    text = f"cell {index} raised {ename}: {evalue}" if evalue else f"cell {index} raised {ename}"
    if "MemoryError" in ename:
        text += f" (the memory limit is {limits.memory_bytes / 1024**3:.3g} GiB)"
    elif ename == "BlockingIOError" and "temporarily unavailable" in evalue:
        text += f" (the limit is {limits.max_processes} processes and threads)"
    return text


def _death(k: Kernel, what: str, limits: Limits) -> tuple[str, str]:
    """(run status, sentence) for a kernel that died while running ``what``."""
    sig = k.exit_signal()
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
    rc = k.proc.returncode if k.proc is not None else None
    return "dead_kernel", f"the kernel exited (code {rc}) while running {what}"


def _not_run(cells: list[tuple[int, str]], start: int) -> list[CellOutcome]:
    return [CellOutcome(i, "not_run") for i, _ in cells[start:]]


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
        their metadata and tags are ignored.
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
        Plain data; an error in one cell does not stop the later ones.
    """
    started = time.monotonic()
    if not isinstance(limits, Limits):
        raise TypeError(f"limits must be a Limits, got {type(limits)}")
    cells = _cells(nb)
    wanted = _check_exports(exports)
    if sandbox:
        works, why = sandbox_status()
        if not works:
            raise SandboxUnavailable(why)
    with Kernel(limits, sandbox=sandbox) as k:
        try:
            return _run(k, cells, wanted, limits, started)
        except SandboxUnavailable:
            raise
        except Exception as exc:  # a grader fault: say so as data, the batch goes on
            return RunResult(
                "error",
                "the grader could not run the notebook: "
                + one_line(f"{type(exc).__name__}: {exc}"),
                _not_run(cells, 0),
                {},
                {name: "not evaluated: the run failed" for name in wanted},
                time.monotonic() - started,
                sandboxed=sandbox,
            )


def _run(
    k: Kernel, cells: list[tuple[int, str]], wanted: dict[str, str], limits: Limits, started: float
) -> RunResult:
    nb_deadline = started + limits.notebook_timeout
    outcomes: list[CellOutcome] = []
    values: dict[str, Any] = {}
    export_errors: dict[str, str] = {}

    def result(status: str, message: str) -> RunResult:
        return RunResult(
            status,
            message,
            outcomes,
            values,
            export_errors,
            time.monotonic() - started,
            sandboxed=k.sandbox,
        )

    def skip_exports(reason: str) -> None:
        for name in wanted:
            if name not in values and name not in export_errors:
                export_errors[name] = f"not evaluated: {reason}"

    k.start()
    try:
        ready = _wait_ready(k, min(nb_deadline, started + limits.start_timeout))
    except KernelDied:
        ready = False
    if not ready:
        log = one_line(k.log_tail())
        k.kill()
        if k.sandbox:
            works, why = sandbox_status()
            if not works:
                raise SandboxUnavailable(why)
        outcomes.extend(_not_run(cells, 0))
        reason = "the kernel did not start" + (f": {log}" if log else "")
        skip_exports(reason)
        return result("error", reason)
    k.lock_files()

    cell_names: dict[int, int] = {}  # IPython's execution count -> our cell index
    for pos, (index, source) in enumerate(cells):
        if not source.strip():
            outcomes.append(CellOutcome(index, "ok"))
            continue
        now = time.monotonic()
        cell_deadline = min(now + limits.cell_timeout, nb_deadline)
        ex = _execute(k, source, cell_deadline, limits)
        cell = CellOutcome(index, ex.status, output=ex.output, seconds=ex.seconds)
        outcomes.append(cell)
        count = ex.reply.get("execution_count")
        if isinstance(count, int):
            cell_names[count] = index
        if ex.status == "error":
            cell.message = _error_message(index, ex.reply, limits)
            cell.traceback = student_traceback(ex.reply.get("traceback"), cell_names)
            continue
        if ex.status == "ok":
            continue
        k.kill()
        rest = len(cells) - pos - 1
        after = f"; the {rest} cell(s) after it did not run" if rest else ""
        if ex.status == "timeout":
            if cell_deadline >= nb_deadline:
                limit = limits.notebook_timeout
                cell.message = f"the notebook ran past {limit:g} s in cell {index}"
            else:
                cell.message = f"cell {index} ran past {limits.cell_timeout:g} s"
            status, message = "timeout", cell.message + after
        else:
            cell.status = "error"
            status, message = _death(k, f"cell {index}", limits)
            cell.message = message
            message += after
        outcomes.extend(_not_run(cells, pos + 1))
        skip_exports(message)
        return result(status, message)

    nonce = secrets.token_hex(8)
    for name, source in wanted.items():
        code, expr = export_request(source, nonce=nonce)
        now = time.monotonic()
        deadline = min(now + limits.cell_timeout, nb_deadline)
        ex = _execute(k, code, deadline, limits, user_expressions={nonce: expr})
        if ex.status == "ok":
            answer = ex.reply.get("user_expressions", {})
            answer = answer.get(nonce) if isinstance(answer, dict) else None
            if not isinstance(answer, dict) or answer.get("status") != "ok":
                err = answer if isinstance(answer, dict) else {}
                export_errors[name] = _export_failure(err)
                continue
            data = answer.get("data")
            try:
                values[name] = parse_value(
                    data.get("text/plain") if isinstance(data, dict) else None,
                    limits.export_bytes,
                )
            except ValueError as exc:
                export_errors[name] = str(exc)
        elif ex.status == "error":
            export_errors[name] = _export_failure(ex.reply)
        else:
            k.kill()
            if ex.status == "timeout":
                limit = limits.cell_timeout if deadline < nb_deadline else limits.notebook_timeout
                what = "the export" if deadline < nb_deadline else "the notebook"
                export_errors[name] = f"{what} ran past {limit:g} s"
                message = f"export {name!r}: {export_errors[name]}"
                status = "timeout"
            else:
                status, message = _death(k, f"export {name!r}", limits)
                export_errors[name] = message
            skip_exports(message)
            return result(status, message)
    return result("ok", "")


def _export_failure(reply: dict[str, Any]) -> str:
    ename = one_line(str(reply.get("ename", "Error")), 80)
    evalue = one_line(str(reply.get("evalue", "")), 240)
    return f"{ename}: {evalue}" if evalue else ename


def run_notebooks(
    items: list[tuple[Any, Mapping[str, str] | None]],
    *,
    jobs: int | None = None,
    limits: Limits = DEFAULT_LIMITS,
    sandbox: bool = True,
) -> list[RunResult]:
    """:func:`run_notebook` for each (notebook, exports), ``jobs`` at a time, in input order.

    Each run owns its kernel; threads overlap one run's kernel start with another's cells.
    Every input is checked, and the sandbox probed, before any kernel starts.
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
        works, why = sandbox_status()
        if not works:
            raise SandboxUnavailable(why)
    if jobs == 1 or len(checked) <= 1:
        return [run_notebook(nb, exports=ex, limits=limits, sandbox=sandbox) for nb, ex in checked]
    with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="agx-run") as pool:
        futures = [
            pool.submit(run_notebook, nb, exports=ex, limits=limits, sandbox=sandbox)
            for nb, ex in checked
        ]
        return [f.result() for f in futures]
