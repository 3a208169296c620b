"""Bounded collection of a cell's output, and the trimming of tracebacks to the student's cells.

Examples
--------
>>> buf = CappedText(10)
>>> buf.add("hello ")
>>> buf.add("world, and more")
>>> buf.text()
'hello worl\\n[... 11 more bytes of output dropped]'
>>> student_traceback(["\\x1b[31m---------\\x1b[0m", "File /venv/numpy/x.py:3, in f()",
...                    "Cell In[2], line 1\\n----> 1 1/0", "ZeroDivisionError: division by zero"],
...                   {2: 5})
'cell 5, line 1\\n----> 1 1/0\\nZeroDivisionError: division by zero'
"""

from __future__ import annotations

import re

_CELL = re.compile(r"Cell In\[(\d+)\]")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")


class CappedText:
    """Text that keeps its first ``cap`` bytes (UTF-8) and counts the rest."""

    def __init__(self, cap: int) -> None:
        self.cap = cap
        self._parts: list[str] = []
        self._size = 0
        self.dropped = 0

    def add(self, text: object) -> None:
        if not isinstance(text, str):
            return
        room = self.cap - self._size
        if room <= 0:
            self.dropped += len(text.encode("utf-8", "replace"))
            return
        data = text.encode("utf-8", "replace")
        if len(data) > room:
            self.dropped += len(data) - room
            text = data[:room].decode("utf-8", "ignore")
            data = data[:room]
        self._parts.append(text)
        self._size += len(data)

    def text(self) -> str:
        out = "".join(self._parts)
        if self.dropped:
            out += f"\n[... {self.dropped} more bytes of output dropped]"
        return out


def strip_ansi(text: str) -> str:
    return _ANSI.sub("", text)


def student_traceback(
    frames: object, cell_names: dict[int, int] | None = None, cap: int = 20_000
) -> str:
    """The frames of an IPython traceback that lie in notebook cells, plus the error line.

    Library frames (``File /path...``) and the banner are left out: they say nothing to the
    student and name paths of the grading machine. ``cell_names`` maps IPython's execution
    counts to cell indices, so ``Cell In[7]`` reads as the ``cell 9`` of the messages.
    """
    if not isinstance(frames, list):
        return ""
    lines = [strip_ansi(f) for f in frames if isinstance(f, str)]
    kept = [f.strip("\n") for f in lines if f.lstrip().startswith("Cell In[")]
    if lines:
        kept.append(lines[-1].strip("\n"))
    names = cell_names or {}

    def rename(m: re.Match[str]) -> str:
        n = int(m.group(1))
        return f"cell {names[n]}" if n in names else m.group(0)

    kept = [_CELL.sub(rename, f) for f in kept]
    buf = CappedText(cap)
    buf.add("\n".join(kept))
    return buf.text()


def one_line(text: str, limit: int = 300) -> str:
    """A single line of at most ``limit`` characters, for a feedback sentence."""
    flat = " ".join(strip_ansi(text).split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"
