"""The execution layer without bubblewrap: input checks, capping, export parsing, unsafe mode."""

from __future__ import annotations

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from autograder.execution import Limits, run_notebook, run_notebooks, sandbox
from autograder.execution.capture import CappedText, student_traceback
from autograder.execution.exports import check_source, parse_value

from .test_sandbox_mounts import _read_only_roots


def test_limits_reject_nonsense():
    with pytest.raises(ValueError, match="cell_timeout"):
        Limits(cell_timeout=-1)
    with pytest.raises(TypeError, match="memory_bytes"):
        Limits(memory_bytes="2G")
    with pytest.raises(ValueError, match="notebook_timeout"):
        Limits(notebook_timeout=float("inf"))


def test_capped_text_keeps_the_head_and_counts_the_rest():
    buf = CappedText(5)
    for _ in range(1000):
        buf.add("abcdef")
    assert buf.text().startswith("abcde\n[... 5995 more bytes")
    wide = CappedText(4)
    wide.add("éé€")  # 2 + 2 + 3 bytes: the cut never splits a character
    assert wide.text().startswith("éé\n")


def test_traceback_keeps_only_student_frames():
    frames = [
        "\x1b[0;31m----\x1b[0m\n\x1b[0;31mValueError\x1b[0m  Traceback",
        "Cell In[3], line 2, in f(x)\n----> 2 raise ValueError(x)",
        "File /opt/venv/lib/python3.11/site-packages/numpy/core.py:12, in g()",
        "ValueError: bad",
    ]
    text = student_traceback(frames)
    assert "Cell In[3], line 2" in text and "numpy" not in text and "\x1b" not in text
    assert text.endswith("ValueError: bad")


@pytest.mark.parametrize(
    "source, fragment",
    [("x = 1", "must be an expression"), ("(", "does not parse"), ("", "got nothing")],
)
def test_bad_export_source_is_named(source, fragment):
    with pytest.raises(ValueError, match=fragment) as err:
        check_source("q_sol", source)
    assert "q_sol" in str(err.value)


@pytest.mark.parametrize(
    "text_plain, fragment",
    [
        (None, "no value"),
        ("[1, 2]", "JSON string"),
        ("__import__('os')", "JSON string"),
        (repr("{not json"), "not valid JSON"),
        (repr("[" * 5000 + "]" * 5000), "JSON"),
        (repr('"' + "x" * 200 + '"'), "larger than 100 bytes"),
    ],
)
def test_parse_value_refuses_what_is_not_plain_json(text_plain, fragment):
    with pytest.raises(ValueError, match=fragment):
        parse_value(text_plain, 100)


def test_parse_value_gives_plain_types():
    value = parse_value(repr('{"a": [1, 2.5, true, null, "s", Infinity]}'), 1000)
    assert value == {"a": [1, 2.5, True, None, "s", float("inf")]}
    assert [type(v) for v in value["a"]] == [int, float, bool, type(None), str, float]


def test_bad_notebooks_and_exports_are_refused_before_any_kernel():
    with pytest.raises(TypeError, match="cells"):
        run_notebook({"no": "cells"}, sandbox=False)
    with pytest.raises(ValueError, match="cell 0 has a source"):
        run_notebook({"cells": [{"cell_type": "code", "source": 3}]}, sandbox=False)
    with pytest.raises(ValueError, match="export 'x'"):
        run_notebook(new_notebook(), exports={"x": "x = 1"}, sandbox=False)
    with pytest.raises(TypeError, match="item 1"):
        run_notebooks([(new_notebook(), {}), "oops"], sandbox=False)
    with pytest.raises(ValueError, match="jobs"):
        run_notebooks([], jobs=0, sandbox=False)


@pytest.mark.slow  # starts kernels
def test_unsandboxed_run_keeps_going_after_errors_and_times_out():
    nb = new_notebook(
        cells=[
            new_markdown_cell("# not code"),
            new_code_cell("a = 2\nprint('a is', a)"),
            new_code_cell("1 / 0"),
            new_code_cell("b = a * 21", metadata={"tags": ["skip-execution"]}),
            new_code_cell("import time\nwhile True:\n    time.sleep(0.01)"),
            new_code_cell("c = 1"),
        ]
    )
    nbformat.validate(nb)
    limits = Limits(cell_timeout=1.0, notebook_timeout=20)
    result = run_notebook(nb, exports={"b": "b"}, limits=limits, sandbox=False)
    assert [c.index for c in result.cells] == [1, 2, 3, 4, 5]
    assert [c.status for c in result.cells] == ["ok", "error", "ok", "timeout", "ok"]
    assert result.cells[0].output == "a is 2\n"
    assert result.cells[1].message == "cell 2 raised ZeroDivisionError: division by zero"
    assert result.cells[1].traceback.startswith("cell 2, line 1\n")
    assert result.cells[3].message == "cell 4 ran past 1 s"
    assert result.status == "timeout" and result.message.startswith("cell 4 ran past 1 s; ")
    # tags are ignored; the loop answered the interrupt, so the kernel kept its state
    assert result.exports == {"b": 42} and result.restarts == 0
    assert result.sandboxed is False


@pytest.mark.slow  # starts kernels
def test_unsandboxed_exports_and_dead_kernel():
    nb = new_notebook(cells=[new_code_cell("import numpy as np\nq = np.array([0.5, -1.0])")])
    good = run_notebook(nb, exports={"q": "q", "n": "float(len(q))"}, sandbox=False)
    assert good.status == "ok", good.message
    assert good.exports == {"q": [0.5, -1.0], "n": 2.0}
    dead = new_notebook(cells=[new_code_cell("import os\nos._exit(0)"), new_code_cell("x = 1")])
    result = run_notebook(dead, exports={"x": "x"}, sandbox=False)
    assert result.status == "dead_kernel"
    assert [c.status for c in result.cells] == ["error", "ok"]
    assert result.cells[0].message == "the kernel exited (code 0) while running cell 0"
    assert result.message.startswith(result.cells[0].message) and result.exports == {"x": 1}


def test_the_command_line_binds_read_only_all_it_binds_but_the_socket_directory(tmp_path):
    """Without starting the sandbox, bwrap_args' binds: /usr, /etc and the Python roots
    read-only, the socket directory the only writable one (the mount table itself is read
    inside the sandbox in test_sandbox_mounts)."""
    ipc_dir = str(tmp_path / "k")
    args = sandbox.bwrap_args("bwrap", Limits(), ipc_dir)
    binds = {"ro": [], "rw": []}
    for i, arg in enumerate(args):
        if arg in ("--ro-bind", "--ro-bind-try"):
            binds["ro"].append(args[i + 2])
        elif arg in ("--bind", "--bind-try", "--dev-bind", "--dev-bind-try"):
            binds["rw"].append(args[i + 2])
    assert sorted(binds["ro"]) == sorted(_read_only_roots())
    assert binds["rw"] == [ipc_dir]


def test_each_check_of_the_layer_is_written_once():
    """Issue 20, item 4: "sandbox unavailable" is decided in sandbox.require_sandbox only, and
    a run's processes are found by uid in processes.uid_processes only (sandbox.allocate_uid
    scans every uid on the machine, a different question)."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    sources = {p.relative_to(root).as_posix(): p.read_text() for p in root.rglob("*.py")
               if "tests" not in p.parts}
    raising = sorted(n for n, text in sources.items()
                     if re.search(r"raise SandboxUnavailable\(", text))
    assert raising == ["execution/sandbox.py"], raising
    scanning = {n: len(re.findall(r"process_iter\(", text)) for n, text in sources.items()}
    assert {n: c for n, c in scanning.items() if c} == {"execution/processes.py": 1,
                                                        "execution/sandbox.py": 1}
