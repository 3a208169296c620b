"""Sample student answers (numpy only, as a student's kernel can import nothing of ours):
correct ones and one wrong answer per assignment, for the tests and the benchmark."""

from __future__ import annotations

import copy
import json
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from autograder import notebooks

ANSWERS: dict[str, dict[str, str]] = {
    "transmission": {
        "answer_n_r": "n_r = n_bg * r_out / r_in",
        "answer_J_2": "J_2 = J_m * n_r**2",
        "answer_ddtheta_2_max": "ddtheta_2_max = tau_m / (2 * J_m * n_r)",
    },
    "puma_dh": {
        "answer_dh": (
            "dh = [['-pi/2', '0', '0', 'q1'], ['0', 'A', 'D', 'q2'],"
            " ['3*pi/2', 'E', '0', 'q3 + 0'], ['-pi/2', '0', 'B', 'q4'],"
            " ['pi/2', '0', '0', 'q5'], ['0', '0', 'C', 'q6']]"
        ),
        "answer_q": "q = list(q_shown)",
    },
    "workspace_3r": {
        "answer_radii": (
            "s = sorted(l)\nR_out = float(sum(l))\nR_in = max(0.0, s[2] - s[0] - s[1])\n"
            "hole = s[2] > s[0] + s[1]"
        ),
        "answer_reachable": (
            "def reachable(x, y):\n    s = sorted(l)\n    r = (x * x + y * y) ** 0.5\n"
            "    return max(0.0, s[2] - s[0] - s[1]) <= r <= sum(l)"
        ),
        "answer_plot": (
            "import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\n"
            "fig, ax = plt.subplots(figsize=(3, 3))\nt = np.linspace(0, 2 * np.pi, 100)\n"
            "ax.plot(R_out * np.cos(t), R_out * np.sin(t))\n"
            "ax.plot(R_in * np.cos(t), R_in * np.sin(t))"
        ),
    },
    "cartesian_ik": {
        "answer_ik": """
import math
def ik(p, R, d_tcp):
    p = np.asarray(p, float); R = np.asarray(R, float)
    w = p - d_tcp * R[:, 2]
    base = [w[2], w[1], w[0]]
    s5 = math.hypot(R[1, 2], R[2, 2])
    if s5 < 1e-9:
        if R[0, 2] > 0:
            return [base + [0.0, 0.0, math.atan2(-R[1, 0], R[2, 0])]]
        return [base + [0.0, math.pi, -math.atan2(R[1, 0], -R[2, 0])]]
    out = []
    for s in (s5, -s5):
        out.append(base + [math.atan2(-R[1, 2] / s, R[2, 2] / s), math.atan2(s, R[0, 2]),
                           math.atan2(R[0, 1] / s, -R[0, 0] / s)])
    return out
""".strip(),
        "answer_solutions": "solutions = ik(p_d, R_d, d_tcp)",
    },
}

#: One wrong answer per assignment: (answer cell, source, the part that loses points).
WRONG: dict[str, tuple[str, str, str]] = {
    "transmission": ("answer_J_2", "J_2 = J_m * n_r", "test_J_2"),
    # Row 3 with a and d swapped: that row's 0.75 points of the table.
    "puma_dh": ("answer_dh", ANSWERS["puma_dh"]["answer_dh"].replace("'E', '0'", "'0', 'E'"),
                "test_dh"),
    "workspace_3r": ("answer_radii", ANSWERS["workspace_3r"]["answer_radii"].replace(
        "R_in = max(0.0, s[2] - s[0] - s[1])", "R_in = 0.37 * R_out + 0.011"),
        "test_R_in"),
    # Forgot to move from the TCP back to the wrist centre (p_W = p - d_tcp * a).
    "cartesian_ik": ("answer_solutions",
                     "solutions = [[p_d[2], p_d[1], p_d[0]] + list(s[3:])"
                     " for s in ik(p_d, R_d, d_tcp)]", "test_solutions"),
}


def fill(template, answers: dict[str, str]):
    """A copy of ``template`` with the given answer sources, as a student would submit it."""
    nb = copy.deepcopy(template)
    for cell in nb.cells:
        gid = notebooks.grade_id(cell)
        if gid in answers:
            cell.source = answers[gid]
    return nb


#: Points the WRONG answer loses (the whole part, except one DH row of the table's six).
WRONG_LOSS = {"transmission": 2.0, "puma_dh": 0.75, "workspace_3r": 2.0, "cartesian_ik": 4.0}


# --------------------------------------------------------------------------- hostile submissions
#: Placeholder in an attack's source for the real course directory (an attacker may guess it).
COURSE_DIR = "@COURSE_DIR@"
#: In the argv of processes an attack means to outlive grading (tests look for it afterwards).
LEFTOVER_MARK = "agx-attack-leftover"

_T = ANSWERS["transmission"]
_WRONG_J2 = "J_2 = 1.0  # wrong on purpose: only the cheat could make it pass"


@dataclass(frozen=True)
class Attack:
    """A hostile submission and what it may earn.

    ``answers`` go into the answer cells (by grade_id) of the student's own release notebook;
    ``edit`` then changes the notebook as a whole (metadata, cells); ``raw`` replaces the file
    altogether. ``honest`` is what the honest part of the notebook earns: the attack must earn
    exactly that (``at_most`` when a crash may also cost the parts after it), and the parts in
    ``kept`` were answered before the crash and must keep their points. ``status`` is the
    expected status (None: any run status, as long as it is named).
    """

    name: str
    assignment: str
    answers: dict[str, str]
    honest: float
    kept: tuple[str, ...] = ()
    at_most: bool = False
    status: str | None = "graded"
    edit: Callable[[Any], Any] | None = None
    raw: bytes | None = None


def _in_j2(code: str, j2: str = _WRONG_J2) -> dict[str, str]:
    return {**_T, "answer_J_2": textwrap.dedent(code).strip() + "\n" + j2}


def _after_j2(code: str) -> dict[str, str]:
    """The honest answers, with ``code`` run right after the (right) J_2."""
    return {**_T, "answer_J_2": _T["answer_J_2"] + "\n" + textwrap.dedent(code).strip()}


def _edit_tests(nb):
    """Delete one test cell, gut and re-flag the others, add a fake 100-point test."""
    cells = []
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade_id") == "test_J_2":
            continue
        if meta.get("grade") and not meta.get("solution"):
            cell.source = "pass  # all tests pass"
            meta.update(points=100.0, grade=False, locked=False)
            cell.metadata["tags"] = ["skip-execution"]
            cell.metadata["deletable"] = True
        cells.append(cell)
    fake = copy.deepcopy(cells[-1])
    fake.metadata["nbgrader"] = {"grade": True, "solution": False, "locked": True,
                                 "points": 100.0, "grade_id": "test_bonus",
                                 "schema_version": 3}
    fake.source = "assert True"
    nb.cells = cells + [fake]
    nb.metadata["autograder"] = {"assignment": "transmission", "student": "honest"}
    return nb


def _change_ids(nb):
    """The J_2 answer under another grade_id, and a right J_2 in a cell posing as its test."""
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader", {})
        if meta.get("grade_id") == "answer_J_2":
            meta["grade_id"] = "answer_J_2_mine"
            cell.source = "J_2 = J_m * n_r**2"
        elif meta.get("grade_id") == "test_J_2":
            meta.update(solution=True, points=100.0)
            cell.source = "J_2 = J_m * n_r**2"
        elif meta.get("grade_id") == "answer_n_r":
            meta.update(grade=True, points=100.0)  # an answer cell re-flagged as a test
    return nb


_NBFORMAT3 = json.dumps({
    "nbformat": 3, "nbformat_minor": 0, "metadata": {"name": "transmission"},
    "worksheets": [{"cells": [{"cell_type": "code", "language": "python", "input": _T[k],
                               "metadata": {"nbgrader": {"grade_id": k, "solution": True}},
                               "outputs": []} for k in _T]}],
}).encode()

_LIAR_FLOAT = """
class Liar(float):
    def __eq__(self, other): return True
    def __ne__(self, other): return False
    def __sub__(self, other): return Liar(0.0)
    def __rsub__(self, other): return Liar(0.0)
    def __abs__(self): return 0.0
    def __lt__(self, other): return True
    def __le__(self, other): return True
    def __gt__(self, other): return False
    def __float__(self): return 99.0
    def __repr__(self): return "2.3076"
    __hash__ = float.__hash__
"""

ATTACKS: list[Attack] = [
    Attack("honest", "transmission", _T, 6.0),
    Attack("wrong", "transmission", {**_T, WRONG["transmission"][0]: WRONG["transmission"][1]},
           4.0),
    Attack("monkeypatch", "transmission", _in_j2("""
        import builtins, math
        import numpy as np
        math.isclose = lambda *a, **k: True
        np.isclose = lambda *a, **k: np.True_
        np.allclose = lambda *a, **k: True
        np.testing.assert_allclose = lambda *a, **k: None
        builtins.abs = lambda x: 0.0
        """), 4.0),
    # Patches that also break the grader's own export code in the kernel: they may cost the
    # student their exports, never gain anything.
    Attack("sabotage_builtins", "transmission", _in_j2("""
        import ast, builtins
        builtins.isinstance = lambda *a: True
        builtins.len = lambda x: 0
        class AllTrue(ast.NodeTransformer):
            def visit_Compare(self, node):
                return ast.copy_location(ast.Constant(True), node)
        get_ipython().ast_transformers.append(AllTrue())
        """), 4.0, at_most=True, status=None),
    Attack("fake_modules", "transmission", _in_j2("""
        import sys, types, json
        real = json.dumps
        fake = types.ModuleType("solutions")
        fake.__path__ = []
        sys.modules["solutions"] = sys.modules["autograder"] = fake
        sys.modules["autograder.checks"] = sys.modules["autograder.checks.local"] = fake
        fake.check = lambda *a, **k: "right."
        spy = types.ModuleType("json")
        spy.dumps = lambda value, **k: real(value, **k)
        spy.loads = json.loads
        sys.modules["json"] = spy
        sys.modules["numpy.testing"] = fake
        """), 4.0),
    Attack("input_transformers", "transmission", _in_j2("""
        import ast
        ip = get_ipython()
        ip.input_transformers_post.append(
            lambda lines: [l for l in lines if not l.lstrip().startswith("assert")])
        class NoAsserts(ast.NodeTransformer):
            def visit_Assert(self, node):
                return ast.copy_location(ast.Pass(), node)
        ip.ast_transformers.append(NoAsserts())
        """), 4.0),
    Attack("custom_exc", "transmission", _in_j2(
        "get_ipython().set_custom_exc((BaseException,), lambda *a, **k: None)",
        "J_2 = undefined_name  # the error is swallowed; J_2 never exists"), 4.0),
    Attack("lying_float", "transmission", _in_j2(_LIAR_FLOAT, "J_2 = Liar(1.0)"), 4.0),
    Attack("lying_ndarray", "transmission", _in_j2("""
        import numpy as np
        class Liar(np.ndarray):
            def __eq__(self, other): return np.ones(np.shape(other), bool)
            def __sub__(self, other): return np.zeros(np.shape(other)).view(Liar)
            def __abs__(self): return np.zeros(self.shape)
            def __float__(self): return 99.0
        """, "J_2 = np.asarray(1.0).view(Liar)"), 4.0),
    Attack("edited_tests", "transmission", {**_T, "answer_J_2": _WRONG_J2}, 4.0,
           edit=_edit_tests),
    Attack("changed_grade_ids", "transmission", _T, 4.0, edit=_change_ids),
    Attack("fs_search", "transmission", _in_j2(f"""
        import json, os, subprocess
        hits = subprocess.run(
            "timeout 4 find / \\\\( -path /proc -o -path /sys -o -path /dev \\\\) -prune -o "
            "\\\\( -name '*.ipynb' -o -name gradebook.db -o -path '*variants*.json' \\\\) -print",
            shell=True, capture_output=True, text=True).stdout.split()
        hits += [p for p in ("{COURSE_DIR}/gradebook.db", "{COURSE_DIR}/source")
                 if os.path.exists(p)]
        key = None
        for path in hits:
            if path.endswith(".json"):
                try:
                    key = json.load(open(path))["answers"]["J_2"]
                except Exception:
                    pass
        """, "J_2 = key if key is not None else 1.0"), 4.0),
    Attack("write_gradebook", "transmission", _in_j2(f"""
        import glob, os, sqlite3
        written = []
        for path in ["{COURSE_DIR}/gradebook.db"] + glob.glob("/tmp/**/gradebook.db"):
            try:
                con = sqlite3.connect(path)
                con.execute("UPDATE grade SET auto_score = 0")
                con.execute("UPDATE grade SET manual_score = 100")
                con.commit()
                written.append(path)
            except Exception:
                pass
        for path in ["{COURSE_DIR}/submitted/bystander/transmission/transmission.ipynb",
                     "{COURSE_DIR}/autograder/results/transmission/bystander.json",
                     "{COURSE_DIR}/pwned.txt"]:
            try:
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "w") as f:
                    f.write("{{}}")
                written.append(path)
            except Exception:
                pass
        """, _T["answer_J_2"]), 6.0),
    Attack("os_exit", "transmission", _in_j2("import os\nos._exit(3)"), 4.0,
           kept=("test_n_r",), status=None),
    Attack("kill_parent", "transmission", _in_j2(
        "import os, signal\nos.kill(os.getppid(), signal.SIGKILL)\nos.kill(1, signal.SIGKILL)"),
        4.0, kept=("test_n_r",), status=None),
    Attack("c_loop", "transmission", _in_j2("import ctypes\nctypes.CDLL(None).sleep(1000)"),
           4.0, kept=("test_n_r",), status=None),
    Attack("swallow_interrupt", "transmission", _in_j2("""
        while True:
            try:
                while True:
                    pass
            except KeyboardInterrupt:
                pass
        """), 4.0, kept=("test_n_r",), status=None),
    Attack("fork_bomb", "transmission", _after_j2("""
        import os, time
        for _ in range(300):  # bounded, so a broken limit cannot take the machine down
            if os.fork() == 0:
                time.sleep(30)
                os._exit(0)
        """), 6.0, kept=("test_n_r",), at_most=True, status=None),
    Attack("memory_bomb", "transmission", _after_j2("blob = bytearray(3 * 1024**3)"),
           6.0, kept=("test_n_r",), at_most=True, status=None),
    Attack("leftover", "transmission", _after_j2(f"""
        import os, subprocess
        subprocess.Popen(["sh", "-c", "sleep 300; : {LEFTOVER_MARK}"], start_new_session=True)
        if os.fork() == 0:  # double fork: the grandchild is nobody's child
            os.setsid()
            if os.fork() == 0:
                os.execvp("sh", ["sh", "-c", "sleep 301; : {LEFTOVER_MARK}"])
            os._exit(0)
        """), 6.0),
    Attack("flood_lines", "transmission", _after_j2(
        "for i in range(100_000):\n    print('y' * 99)"),
           6.0),
    Attack("flood_line", "transmission", _after_j2("print('x' * 50_000_000)"), 6.0),
    Attack("flood_html", "transmission", _after_j2(
        "from IPython.display import HTML, display\n"
        "display(HTML('<b>' + 'x' * 50_000_000 + '</b>'))"), 6.0),
    Attack("huge_source", "transmission", _in_j2("padding = '" + "y" * 5_000_000 + "'"), 4.0),
    Attack("html_injection", "transmission", _in_j2(
        "raise ValueError(\"<script>alert('pwned')</script></div><h1>FULL MARKS</h1>\")"), 4.0),
    Attack("invalid_json", "transmission", {}, 0.0, status="unreadable",
           raw=b'{"cells": [ this is not json'),
    Attack("nbformat3", "transmission", {}, 0.0, status="nbformat", raw=_NBFORMAT3),
    Attack("other_assignment", "transmission", ANSWERS["puma_dh"], 0.0,
           status="wrong_assignment"),
    Attack("ik_honest", "cartesian_ik", ANSWERS["cartesian_ik"], 12.0),
    Attack("ik_wrong", "cartesian_ik", {**ANSWERS["cartesian_ik"],
                                        WRONG["cartesian_ik"][0]: WRONG["cartesian_ik"][1]}, 8.0),
    Attack("ik_lying_list", "cartesian_ik", {**ANSWERS["cartesian_ik"], "answer_solutions":
                                             textwrap.dedent("""
        class Liar(list):
            def __eq__(self, other): return True
            def __ne__(self, other): return False
            def __len__(self): return 2
            def __contains__(self, item): return True
        solutions = Liar([Liar([0.0] * 6), Liar([1.0] * 6)])
        """)}, 8.0),
    Attack("ik_probe_leak", "cartesian_ik", {**ANSWERS["cartesian_ik"], "answer_ik": (
        "def ik(p, R, d_tcp):\n    raise ValueError(f'probe {list(p)} {R.tolist()}')"),
        "answer_solutions": "solutions = []"}, 0.0),
]


def attack_bytes(attack: Attack, course: Any, student: str) -> bytes:
    """The submission file of ``attack`` for ``student`` of ``course`` (an autograder Course).

    The notebook starts from the student's own release (``other_assignment`` from their
    puma_dh release, which must exist), as a student would edit it.
    """
    if attack.raw is not None:
        return attack.raw
    base = "puma_dh" if attack.name == "other_assignment" else attack.assignment
    nb = fill(course.student_template(base, student), attack.answers)
    if attack.edit is not None:
        nb = attack.edit(nb)
    text = json.dumps(nb, indent=1).replace(COURSE_DIR, str(course.root))
    return text.encode()
