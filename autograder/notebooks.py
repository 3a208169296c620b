"""Notebook surgery: the parameters cell, per-student release copies, and the rebuilt notebook
that is actually executed for grading (release template + only the student's answer sources).
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import nbformat
from nbformat import NotebookNode

from .assignments import PARAMS_CELL, get

NB_VERSION = 4


def _num(x: float) -> str:
    """A float as Python source: ``pi/4`` multiples symbolically, else its shortest repr.

    >>> _num(3 * math.pi / 4), _num(-math.pi), _num(0.011)
    ('3*pi/4', '-pi', '0.011')
    """
    k = x / (math.pi / 4)
    if x != 0 and abs(k - round(k)) < 1e-12 and (round(k) * math.pi / 4) == x:
        k = round(k)
        sign = "-" if k < 0 else ""
        k = abs(k)
        text = {1: "pi/4", 2: "pi/2", 3: "3*pi/4", 4: "pi", 8: "2*pi"}.get(k, f"{k}*pi/4")
        return sign + text
    return repr(float(x))


_COMMENTS = {
    "n_bg": "reduction ratio of the bevel gear",
    "r_in": "m, radius of the small (input) spur wheel",
    "r_out": "m, radius of the large (output) spur wheel",
    "J_m": "kg m^2, rotor inertia of motor 2",
    "tau_m": "N m, maximum rated motor torque",
    "q_shown": "rad, the configuration shown in the picture",
    "l": "m, link lengths (l1, l2, l3)",
    "d_tcp": "m, distance of the TCP from the wrist centre W",
    "p_d": "m, desired TCP position",
    "R_d": "desired orientation 0R6",
}


def params_source(assignment: str, params: dict[str, Any]) -> str:
    """The locked first code cell of a notebook: the student's parameters as Python.

    >>> print(params_source("workspace_3r", {"l": [1.0, 0.4, 0.3]}))
    # Your parameters (locked). The grader uses its own stored copy of these numbers.
    from math import pi
    <BLANKLINE>
    import numpy as np
    <BLANKLINE>
    l = [1.0, 0.4, 0.3]  # m, link lengths (l1, l2, l3)
    """
    spec = get(assignment)
    lines = [
        "# Your parameters (locked). The grader uses its own stored copy of these numbers.",
        "from math import pi",
        "",
        "import numpy as np",
        "",
    ]
    for name in spec.params:
        value = params[name]
        if isinstance(value, list) and value and isinstance(value[0], list):
            rows = ",\n    ".join("[" + ", ".join(_num(v) for v in row) + "]" for row in value)
            text = f"np.array([\n    {rows},\n])"
        elif isinstance(value, list):
            inner = ", ".join(_num(v) for v in value)
            text = f"np.array([{inner}])" if name == "p_d" else f"[{inner}]"
        else:
            text = _num(value)
        lines.append(f"{name} = {text}  # {_COMMENTS.get(name, '')}".rstrip(" #"))
    return "\n".join(lines)


def parse(raw: bytes, name: str) -> NotebookNode:
    """A notebook from its file's bytes, as nbformat 4 (a clear ValueError naming ``name``)."""
    try:
        return nbformat.reads(raw.decode("utf-8"), as_version=NB_VERSION)
    except Exception as exc:  # nbformat (and the decoder) raise many kinds
        raise ValueError(f"{name}: not a readable notebook ({type(exc).__name__}: "
                         f"{str(exc)[:200]})") from None


def read(path: Path | str) -> NotebookNode:
    """Read a notebook as nbformat 4 (a clear ValueError for anything unreadable)."""
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ValueError(f"{path}: not a readable notebook ({exc.strerror or exc})") from None
    return parse(raw, str(path))


def write(nb: NotebookNode, path: Path | str) -> Path:
    """Write atomically (a crash never leaves half a notebook)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".ipynb.tmp")
    nbformat.write(nb, str(tmp))
    tmp.replace(path)
    return path


def grade_id(cell: NotebookNode) -> str | None:
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return meta.get("grade_id") if isinstance(meta, dict) else None


def find_cell(nb: NotebookNode, gid: str) -> NotebookNode:
    for cell in nb.cells:
        if grade_id(cell) == gid:
            return cell
    raise KeyError(f"the notebook has no cell {gid!r}")


def is_answer(cell: NotebookNode) -> bool:
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return bool(meta.get("solution")) and cell.cell_type == "code"


def is_test(cell: NotebookNode) -> bool:
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return bool(meta.get("grade")) and not meta.get("solution")


def personalize(
    release: NotebookNode, variant: dict[str, Any], *, scene: bool = True
) -> NotebookNode:
    """A student's copy of the release notebook: their parameters in the locked cell (and, for
    puma_dh, the picture of their configuration unless ``scene`` is False)."""
    nb = copy.deepcopy(release)
    find_cell(nb, PARAMS_CELL).source = params_source(variant["assignment"], variant["params"])
    nb.metadata["autograder"] = {
        "assignment": variant["assignment"],
        "student": variant["student"],
        "generator_version": variant["generator_version"],
    }
    if variant["assignment"] == "puma_dh" and scene:
        from .scene import attach_configuration

        attach_configuration(nb, variant["params"]["q_shown"])
    return nb


#: Characters one answer cell may hold (an honest answer is a few hundred): a larger source
#: would be run, stored and shown in feedback whole.
MAX_ANSWER_CHARS = 50_000


def oversized_answer(length: int) -> str:
    """The source that stands in for an answer cell over :data:`MAX_ANSWER_CHARS`.

    >>> oversized_answer(60_000).startswith("raise RuntimeError(")
    True
    """
    return (
        f'raise RuntimeError("this answer cell held {length:,} characters; the grader takes at '
        f'most {MAX_ANSWER_CHARS:,} per answer cell, so it was not run")\n'
    )


def answer_sources(submission: NotebookNode | None, template: NotebookNode) -> dict[str, str]:
    """The sources of the student's answer cells, matched by grade_id from the template.

    Only the ``source`` text is taken, from the first code cell carrying each answer grade_id;
    the student's metadata, outputs, tags, extra cells and test cells are ignored. A source
    over :data:`MAX_ANSWER_CHARS` is replaced by :func:`oversized_answer`, which says so.
    """
    wanted = {grade_id(c) for c in template.cells if is_answer(c)}
    found: dict[str, str] = {}
    if submission is None:
        return found
    for cell in submission.get("cells", []):
        try:
            gid = grade_id(cell)
        except AttributeError:
            continue
        if gid in wanted and gid not in found and cell.get("cell_type") == "code":
            source = cell.get("source", "")
            source = "".join(source) if isinstance(source, list) else str(source)
            too_long = len(source) > MAX_ANSWER_CHARS
            found[gid] = oversized_answer(len(source)) if too_long else source
    return found


def rebuild(template: NotebookNode, answers: dict[str, str]) -> NotebookNode:
    """The template with the given answer sources in place (others stay as released)."""
    nb = copy.deepcopy(template)
    for cell in nb.cells:
        if is_answer(cell) and grade_id(cell) in answers:
            cell.source = answers[grade_id(cell)]
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    return nb


def for_execution(rebuilt: NotebookNode) -> NotebookNode:
    """What the kernel runs: test cells emptied (checks run in the grader), indices kept."""
    nb = copy.deepcopy(rebuilt)
    for cell in nb.cells:
        if is_test(cell):
            cell.source = ""
        cell.metadata = {}
    nb.metadata = {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                  "language": "python"}}
    return nb


def dumps(nb: NotebookNode) -> str:
    return json.dumps(nb, sort_keys=True)
