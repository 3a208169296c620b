"""The grading report shown at the top of a student's feedback (plain Markdown)."""

from __future__ import annotations

from typing import Any

STATUS_TEXT = {
    "graded": "graded",
    "timeout": "stopped: time limit",
    "dead_kernel": "stopped: the kernel died",
    "limit": "stopped: a resource limit was exceeded",
    "error": "stopped: an error in the grader's run",
    "unreadable": "not readable as a notebook",
    "nbformat": "not an nbformat 4 notebook",
    "wrong_assignment": "the notebook of another assignment",
    "no_answers": "no answer cell of this assignment found",
}
#: Lines of a trimmed traceback shown per failing cell (the record caps its characters too).
MAX_TRACEBACK_LINES = 25


def report_markdown(results: dict[str, Any]) -> str:
    """A short report: status, total, one line per part, failing cells.

    >>> print(report_markdown({"status": "graded", "message": "", "parts": [
    ...     {"grade_id": "t", "points": 1.0, "max_points": 2.0, "message": "x: wrong."}],
    ...     "cells": []}))
    ## Grading report
    <BLANKLINE>
    Status: graded. Score: 1 of 2.
    <BLANKLINE>
    - 1 / 2: x: wrong.
    """
    score = sum(p["points"] for p in results["parts"])
    total = sum(p["max_points"] for p in results["parts"])
    status = STATUS_TEXT.get(results["status"], results["status"])
    lines = ["## Grading report", "", f"Status: {status}. Score: {score:g} of {total:g}."]
    if results.get("message"):
        lines += ["", _escape(results["message"])]
    lines.append("")
    lines += [f"- {p['points']:g} / {p['max_points']:g}: {_escape(p['message'])}"
              for p in results["parts"]]
    for cell in results.get("cells", []):
        lines.append(f"- cell {cell['index']}: {_escape(cell['message'])}")
        lines += _code_block(cell.get("traceback", ""))
    return "\n".join(lines)


def _code_block(text: str) -> list[str]:
    """An indented Markdown code block (literal text: every line is indented, so student text
    cannot end it), capped in lines.

    >>> for line in _code_block("cell 4, line 1\\n----> 1 1/0\\nZeroDivisionError: x"):
    ...     print(repr(line))
    ''
    '        cell 4, line 1'
    '        ----> 1 1/0'
    '        ZeroDivisionError: x'
    ''
    """
    rows = [r.rstrip() for r in str(text or "").splitlines() if r.strip()]
    if not rows:
        return []
    if len(rows) > MAX_TRACEBACK_LINES:
        rows = rows[:MAX_TRACEBACK_LINES - 1] + [f"[... {len(rows) - MAX_TRACEBACK_LINES + 1} "
                                                 "more lines]"]
    return [""] + ["        " + r[:300] for r in rows] + [""]


def _escape(text: str) -> str:
    """Student-influenced text, capped and kept from being read as Markdown/HTML."""
    text = str(text)[:500].replace("\n", " ")
    for ch in "\\`*_[]<>#|":
        text = text.replace(ch, "\\" + ch)
    return text
