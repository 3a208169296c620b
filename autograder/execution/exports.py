"""Exports: values the grader asks the kernel for after the cells, as JSON-plain data.

Each export is Python source whose last line is an expression. Inside the kernel it runs as a
cell of its own; the value is serialised there to a JSON string, which comes back through the
reply's ``user_expressions`` under a per-run random name, and is parsed and checked here. The
grader therefore never holds a kernel object (whose ``__eq__`` or ``__float__`` might lie),
only ``None``/``bool``/``int``/``float``/``str``/``list``/``dict`` (NaN and infinities allowed).

Examples
--------
>>> code, expr = export_request("import math\\nmath.pi / 2", nonce="n1")
>>> print(code.splitlines()[-1])
__ag_value_n1 = math.pi / 2
>>> expr
'__ag_dump_n1(__ag_value_n1, 0)'
>>> parse_value(repr('{"q": [1.5, NaN]}'), 1000)
{'q': [1.5, nan]}
>>> export_request("x = 1", nonce="n1")
Traceback (most recent call last):
...
ValueError: an export's last line must be an expression, got Assign
"""

from __future__ import annotations

import ast
import functools
import json
import threading
from pathlib import Path
from typing import Any

#: Held around every ast.parse in the grader's process: CPython 3.11's conversion to Python
#: AST objects keeps one recursion counter for all threads (gh-106905), and parsing in the
#: grading threads at once once failed a submission with "SystemError: AST constructor
#: recursion depth mismatch".
AST_LOCK = threading.Lock()

#: The module whose functions run inside the kernel (read from its file, never imported there).
KERNEL_SIDE = "kernel_side.py"


@functools.cache
def kernel_function(function: str) -> str:
    """The code of :mod:`.kernel_side`'s top-level ``function``, read from its file, without
    its docstring and comments.

    The kernel runs it once per export, and it reads, compiles and keeps in its history each
    cell's text: with its documentation the dumper's cell took 0.81 ms there, without it
    0.67 ms, what the code took as a string (IPython's shell, in-process). The syntax tree is
    the file's, so the code is the code the tests exercise.

    Read, not imported, and found only when called: this module travels in practice notebooks
    (for :data:`AST_LOCK`), where it has no ``__file__`` and its folder no kernel_side.py, and
    nothing calls this there.

    Raises
    ------
    LookupError
        When the file does not define ``function`` exactly once at its top level.

    Examples
    --------
    >>> print(kernel_function("dump_json").splitlines()[0])
    def dump_json(value, limit):
    """
    path = Path(__file__).with_name(KERNEL_SIDE)
    with AST_LOCK:
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found = [node for node in tree.body
             if isinstance(node, ast.FunctionDef) and node.name == function]
    if len(found) != 1 or found[0].decorator_list:
        raise LookupError(f"{path} must define {function}() once, undecorated, at its top "
                          f"level to ship it (found {len(found)})")
    node = found[0]
    if ast.get_docstring(node, clean=False) is not None:
        node.body = node.body[1:] or [ast.Pass()]
    return ast.unparse(node)


def defined_as(function: str, name: str) -> str:
    """:func:`kernel_function` ``function``'s source with the function renamed ``name``.

    The ``def`` line's name is the one thing changed (the values of a run are the call's
    arguments, never spliced into the code).

    >>> print(defined_as("figure_png", "__ag_png").splitlines()[0])
    def __ag_png(figure, limit):
    """
    source = kernel_function(function)
    head = f"def {function}("
    if not source.startswith(head) or not name.isidentifier():
        raise ValueError(f"cannot define {function}() as {name!r}")
    return f"def {name}(" + source[len(head):]


def figure_export(figure: str, limit: int) -> str:
    """Export source whose value is the figure ``figure`` (its variable, or an expression) as
    base64 PNG, None when ``limit`` bytes or more: :func:`.kernel_side.figure_png`, defined in
    the export's cell, called on it.

    >>> figure_export("fig", 1000).splitlines()[-1]
    '__ag_figure_png(fig, 1000)'
    """
    call = f"__ag_figure_png({figure}, {int(limit)})"
    return defined_as("figure_png", "__ag_figure_png") + "\n" + call


def check_source(name: str, source: str) -> None:
    """Raise ValueError naming the export if ``source`` is not code ending in an expression."""
    try:
        export_request(source, nonce="check")
    except ValueError as exc:
        raise ValueError(f"export {name!r}: {exc}") from None


def export_request(source: str, *, nonce: str, limit: int = 0) -> tuple[str, str]:
    """The cell code and the user expression that return ``source``'s value as JSON text.

    ``limit`` (bytes of JSON, 0 for none) makes the kernel refuse a larger value itself.
    """
    if not isinstance(source, str):
        raise ValueError(f"an export's source must be a string, got {type(source).__name__}")
    try:
        with AST_LOCK:
            tree = ast.parse(source)
    except SyntaxError as exc:
        where = f"{exc.msg} (line {exc.lineno})"
        raise ValueError(f"an export's source does not parse: {where}") from None
    if not tree.body or not isinstance(tree.body[-1], ast.Expr):
        kind = type(tree.body[-1]).__name__ if tree.body else "nothing"
        raise ValueError(f"an export's last line must be an expression, got {kind}")
    last = tree.body[-1]
    assert isinstance(last, ast.Expr)
    target = ast.Name(id=f"__ag_value_{nonce}", ctx=ast.Store())
    tree.body[-1] = ast.Assign(targets=[target], value=last.value, lineno=last.lineno)
    # The dumper is defined in the export's own cell, under a per-run name no student's code
    # can have taken (kernel_side.dump_json, renamed).
    dump = f"__ag_dump_{nonce}"
    code = defined_as("dump_json", dump) + "\n" + ast.unparse(ast.fix_missing_locations(tree))
    return code, f"{dump}(__ag_value_{nonce}, {int(limit)})"


def parse_value(text_plain: object, limit: int) -> Any:
    """The export value from the ``text/plain`` repr of the JSON string the kernel made.

    Raises ValueError with a one-line reason when it is not a JSON string of at most
    ``limit`` bytes holding plain data.
    """
    if not isinstance(text_plain, str):
        raise ValueError("the kernel sent no value")
    if len(text_plain) > 6 * limit + 2:  # a repr escapes each byte into at most 4-6 chars
        raise ValueError(f"the value is larger than {limit} bytes of JSON")
    try:
        with AST_LOCK:
            text = ast.literal_eval(text_plain)
    except (ValueError, SyntaxError, MemoryError, RecursionError, TypeError):
        raise ValueError("the kernel did not send a JSON string") from None
    if not isinstance(text, str):
        raise ValueError("the kernel did not send a JSON string")
    if len(text.encode("utf-8", "replace")) > limit:
        raise ValueError(f"the value is larger than {limit} bytes of JSON")
    try:
        value = json.loads(text)
    except (ValueError, RecursionError):
        raise ValueError("the value is not valid JSON") from None
    _check_plain(value, 0)
    return value


def _check_plain(value: Any, depth: int) -> None:
    # json.loads builds nothing but these types; checking again costs little and guards the
    # promise to the grading layer if the parsing above ever changes.
    if depth > 100:
        raise ValueError("the value is nested more than 100 levels deep")
    if value is None or type(value) in (bool, int, str):
        return
    if type(value) is float:
        return
    if type(value) is list:
        for item in value:
            _check_plain(item, depth + 1)
        return
    if type(value) is dict:
        for key, item in value.items():
            if type(key) is not str:
                raise ValueError("a dict key is not a string")
            _check_plain(item, depth + 1)
        return
    raise ValueError(f"a {type(value).__name__} is not JSON-plain data")
