"""The code the grader ships into the student's kernel (:mod:`autograder.execution.kernel_side`),
run here, in-process: directly, and as :mod:`autograder.execution.exports` ships it (its source
renamed, defined by exec in a fresh namespace as the export's cell defines it in the kernel).

The sandboxed runs of test_sandbox.py and test_attacks.py run the same code in real kernels.
"""

from __future__ import annotations

import ast
import base64
import inspect
import json
import math

import numpy as np
import pytest

from autograder.execution import exports, kernel_side
from autograder.execution.exports import (
    defined_as,
    export_request,
    figure_export,
    kernel_function,
    parse_value,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("value, text", [
    (np.array([[1.0, 2.5], [3.0, 4.0]]), "[[1.0, 2.5], [3.0, 4.0]]"),
    (np.float64(0.5), "0.5"),
    (np.int32(7), "7"),
    (np.bool_(True), "true"),
    ({"q": [np.float32(1.5), (1, 2)], "s": "é"}, '{"q": [1.5, [1, 2]], "s": "\\u00e9"}'),
    ([float("nan"), float("inf"), -math.inf], "[NaN, Infinity, -Infinity]"),
    (np.array([np.nan]), "[NaN]"),
    (None, "null"),
])
def test_the_dumper_makes_numpy_and_nan_plain_json(value, text):
    assert kernel_side.dump_json(value, 0) == text


@pytest.mark.parametrize("value, fragment", [
    ({1, 2}, "a set is not JSON-plain data"),
    (1 + 2j, "a complex is not JSON-plain data"),
    ([object()], "a object is not JSON-plain data"),
    (np.array([1, 2]).data, "a memoryview is not JSON-plain data"),  # not numpy's own type
])
def test_the_dumper_refuses_what_is_not_json(value, fragment):
    with pytest.raises(TypeError, match=fragment):
        kernel_side.dump_json(value, 0)


def test_the_dumper_refuses_a_value_over_the_limit_in_bytes_of_json():
    value = {"é": [1.5]}  # json.dumps escapes the é: '{"\\u00e9": [1.5]}', 17 bytes
    assert kernel_side.dump_json(value, 17) == json.dumps(value)
    with pytest.raises(ValueError, match="^the value is larger than 16 bytes of JSON$"):
        kernel_side.dump_json(value, 16)
    assert kernel_side.dump_json("x" * 100_000, 0)  # 0: no limit


def _kernel(code: str, expr: str, namespace: dict) -> str:
    """The export's cell and its user expression, run as the kernel runs them."""
    exec(code, namespace)  # noqa: S102 - our own shipped code
    return eval(expr, namespace)  # noqa: S307


def test_an_export_ships_the_dumper_under_the_runs_names_only():
    code, expr = export_request("import numpy as np\nnp.linspace(0, 1, 3)", nonce="f00d",
                                limit=1000)
    student = {"json": "the student's json", "dump_json": None, "plain": 3, "np": None}
    namespace = dict(student)
    text = _kernel(code, expr, namespace)
    assert parse_value(repr(text), 1000) == [0.0, 0.5, 1.0]
    added = set(namespace) - set(student) - {"__builtins__"}
    assert added == {"__ag_dump_f00d", "__ag_value_f00d"}
    assert {k: namespace[k] for k in student if k != "np"} == {
        k: v for k, v in student.items() if k != "np"}  # the export's own import rebinds np


def test_the_limit_of_a_run_reaches_the_shipped_dumper():
    code, expr = export_request("'x' * 50", nonce="n", limit=40)
    with pytest.raises(ValueError, match="larger than 40 bytes"):
        _kernel(code, expr, {})
    code, expr = export_request("'x' * 50", nonce="n", limit=0)
    assert _kernel(code, expr, {}) == json.dumps("x" * 50)


@pytest.mark.parametrize("function", [kernel_side.dump_json, kernel_side.figure_png])
def test_what_is_shipped_is_the_modules_function_renamed_without_its_docstring(function):
    shipped = ast.parse(defined_as(function.__name__, "__ag_renamed")).body[0]
    own = ast.parse(inspect.getsource(function)).body[0]
    assert own.body[0].value.value == function.__doc__ and shipped.name == "__ag_renamed"
    own.body, own.name = own.body[1:], shipped.name
    assert ast.dump(shipped) == ast.dump(own)


def test_the_shipped_dumper_runs_as_the_modules():
    shipped = defined_as("dump_json", "__ag_dump_1")
    assert shipped.splitlines()[0] == "def __ag_dump_1(value, limit):"
    namespace: dict = {}
    exec(shipped, namespace)  # noqa: S102
    assert namespace["__ag_dump_1"]({"a": np.arange(2)}, 0) == '{"a": [0, 1]}'


def test_a_function_the_module_does_not_define_once_is_not_shipped(tmp_path, monkeypatch):
    with pytest.raises(LookupError, match=r"nope\(\) once.*found 0"):
        kernel_function("nope")
    with pytest.raises(ValueError, match="cannot define"):
        defined_as("dump_json", "not a name")
    twice = tmp_path / "kernel_side.py"
    twice.write_text("def f(x):\n    return 1\n\n\ndef f(x):\n    return 2\n")
    monkeypatch.setattr(exports, "__file__", str(tmp_path / "exports.py"))
    kernel_function.cache_clear()
    try:
        with pytest.raises(LookupError, match="found 2"):
            kernel_function("f")
    finally:
        monkeypatch.undo()
        kernel_function.cache_clear()


@pytest.fixture
def figure():
    import matplotlib

    matplotlib.use("agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    yield fig
    plt.close(fig)


def test_a_figure_comes_back_as_a_png_under_the_limit(figure):
    text = kernel_side.figure_png(figure, 10**6)
    png = base64.b64decode(text)
    assert png.startswith(PNG_MAGIC)
    assert kernel_side.figure_png(figure, len(png) + 1) == text
    assert kernel_side.figure_png(figure, len(png)) is None  # the limit is exclusive


def test_the_figure_export_runs_as_a_cell_on_the_figures_variable(figure):
    source = figure_export("fig", 10**6)
    code, expr = export_request(source, nonce="ab", limit=10**7)
    namespace = {"fig": figure}
    text = parse_value(repr(_kernel(code, expr, namespace)), 10**7)
    assert base64.b64decode(text).startswith(PNG_MAGIC)
    assert set(namespace) - {"fig", "__builtins__"} == {
        "__ag_figure_png", "__ag_dump_ab", "__ag_value_ab"}
    code, expr = export_request(figure_export("fig", 10), nonce="ab", limit=10**7)
    assert parse_value(repr(_kernel(code, expr, {"fig": figure})), 10**7) is None
