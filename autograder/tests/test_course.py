"""The course through its command line: release, collect, grade, feedback, export."""

from __future__ import annotations

import csv
import io
import json
import re
import zipfile

import pytest

from autograder import cli, handin, notebooks
from autograder.course import Course
from autograder.protocol import Variant
from autograder.registry import get

from .conftest import ASSIGNMENTS, unsigned
from .fixtures.samples import ANSWERS, WRONG_LOSS


def _cli(capsys, *args) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def _solution_and_hidden_lines(assignment: str) -> set[str]:
    """Every line inside a solution or hidden-test region of the instructor source."""
    lines, inside = set(), False
    for cell in notebooks.read(get(assignment).source).cells:
        for line in cell.source.splitlines():
            if "### BEGIN SOLUTION" in line or "### BEGIN HIDDEN TESTS" in line:
                inside = True
            elif "### END SOLUTION" in line or "### END HIDDEN TESTS" in line:
                inside = False
            elif inside and line.strip():
                lines.add(line.strip())
    assert len(lines) > 3
    return lines


def _text_lines(text: str) -> set[str]:
    return {line.strip() for line in text.splitlines() if line.strip()}


def _graded_text(course: Course, assignment: str, student: str) -> str:
    """The text of the student's graded (current) version."""
    return course.store.read_bytes(course.store.current(assignment, student)).decode()


def _withdraw(course: Course, assignment: str, student: str) -> None:
    """Remove every stored version of a student (and their jobs): a test's hand-in undone."""
    for v in course.store.versions(assignment, student):
        with course.store.transaction() as db:
            db.execute("DELETE FROM jobs WHERE version_id = ?", (v.id,))
            db.execute("DELETE FROM versions WHERE id = ?", (v.id,))
        (course.root / v.file).unlink()


def test_cli_basics(tmp_path, capsys):
    course = tmp_path / "new"
    assert _cli(capsys, "--course", course, "assignments")[1].split() == ASSIGNMENTS
    code, out, _ = _cli(capsys, "--course", course, "variant", "cartesian_ik", "--student", "ann",
                        "--json")
    v = Variant.from_json(json.loads(out))
    assert code == 0 and set(v.params) == {"d_tcp", "p_d", "R_d"} and v.student == "ann"
    assert (course / "nbgrader_config.py").exists() and (course / "gradebook.db").exists()
    code, out, _ = _cli(capsys, "--course", course, "variant", "transmission", "--student", "ann")
    assert "not released yet" in out and "n_r =" in out
    roster = tmp_path / "roster.csv"
    roster.write_text("student,name\nann,Ann\nbo,Bo\n")
    code, out, _ = _cli(capsys, "--course", course, "release", "transmission", "--roster", roster)
    assert code == 0 and out.split() == [str(course / "release" / "transmission" / s /
                                             "transmission.ipynb") for s in ("ann", "bo")]
    code, _, err = _cli(capsys, "--course", course, "release", "nope", "--student", "x")
    assert code == 1 and "unknown assignment 'nope'" in err
    code, _, err = _cli(capsys, "--course", course, "release", "puma_dh", "--student", "../x")
    assert code == 1 and "invalid student id" in err
    code, _, err = _cli(capsys, "--course", course, "collect", "transmission", "--student",
                        "zed", tmp_path / "missing.ipynb")
    assert code == 1 and "missing.ipynb: no such file" in err


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_release_notebooks_hold_no_solution_and_no_hidden_test(graded_course, assignment):
    course, _ = graded_course
    secret = _solution_and_hidden_lines(assignment)
    for path in [course.release_path(assignment), course.release_path(assignment, "honest")]:
        nb = notebooks.read(path)
        text = "\n".join(c.source for c in nb.cells)
        assert not secret & _text_lines(text), path
        assert "BEGIN HIDDEN" not in text and "autograder.checks" not in text
        assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")
    student_nb = notebooks.read(course.release_path(assignment, "honest"))
    params = course.stored_variant(assignment, "honest").params
    assert notebooks.params_source(assignment, params) == student_nb.cells[1].source


def test_grades_in_the_gradebook(graded_course):
    course, records = graded_course
    with course.gradebook() as gb:
        for a in ASSIGNMENTS:
            full = get(a).max_score
            assert gb.find_submission(a, "honest").score == full
            assert gb.find_submission(a, "wrong").score == full - WRONG_LOSS[a]
            assert gb.find_submission(a, "untouched").score == 0
            assert records[a]["honest"].sha256
    assert records["workspace_3r"]["honest"].figures["answer_plot"]  # shown in the feedback
    assert records["transmission"]["broken"].status == "unreadable"
    assert records["transmission"]["other"].status == "wrong_assignment"


def test_export_reports_each_status(graded_course, capsys, tmp_path):
    course, _ = graded_course
    # A submission that was never graded, and a crash between check and record:
    handin.submit(course, "puma_dh", "late", course.release_path("puma_dh", "late").read_bytes())
    path = course.results_path("workspace_3r", "untouched")
    saved = path.read_text()
    record = json.loads(saved)
    path.write_text(json.dumps({**record, "recorded": False}))
    try:
        code, out, _ = _cli(capsys, "--course", course.root, "export", "--csv",
                            tmp_path / "g.csv")
        rows = list(csv.DictReader(io.StringIO((tmp_path / "g.csv").read_text())))
    finally:
        path.write_text(saved)
        _withdraw(course, "puma_dh", "late")
    status = {(r["student"], r["assignment"]): r for r in rows}
    assert list(rows[0])[:5] == ["student", "assignment", "score", "max_score", "status"]
    assert status[("honest", "cartesian_ik")]["status"] == "graded"
    assert status[("honest", "cartesian_ik")]["score"] == "12"
    assert status[("wrong", "transmission")]["score"] == "4"
    untouched = status[("untouched", "transmission")]
    assert {k: untouched[k] for k in list(rows[0])[:5]} == {
        "student": "untouched", "assignment": "transmission", "score": "0", "max_score": "6",
        "status": "graded"}
    # issue 10: no due date (late_by blank), no penalty, and each part's points
    assert (untouched["late_by"], untouched["penalty"], untouched["test_n_r"]) == ("", "0", "0")
    assert (status[("wrong", "transmission")]["test_J_2"],
            status[("wrong", "transmission")]["test_n_r"]) == ("0", "2")  # WRONG loses J_2
    assert status[("broken", "transmission")]["status"].startswith("unreadable:")
    assert status[("other", "transmission")]["status"].startswith("wrong_assignment:")
    assert status[("late", "transmission")]["status"] == "not submitted"
    assert status[("late", "puma_dh")]["status"] == "not graded"
    assert status[("untouched", "workspace_3r")]["status"].startswith("not recorded")


@pytest.mark.parametrize("assignment", ASSIGNMENTS)
def test_feedback_shows_what_was_wrong_and_no_secrets(graded_course, capsys, assignment):
    course, records = graded_course
    _cli(capsys, "--course", course.root, "feedback-policy", assignment, "--before-due", "full")
    code, out, _ = _cli(capsys, "--course", course.root, "feedback", assignment)
    assert code == 0
    secret = _solution_and_hidden_lines(assignment)
    for student in ("wrong", "untouched"):
        path = course.feedback_path(assignment, student)
        assert str(path) in out.split()
        html = path.read_text()
        submitted = _text_lines(_graded_text(course, assignment, student))
        from html import unescape

        text = unescape(re.sub(r"<[^>]+>", "\n", html))
        leaked = (secret - submitted) & _text_lines(text)
        assert not leaked, leaked
        assert "BEGIN HIDDEN" not in html and "autograder.checks" not in html
        assert not re.search(r"<script[^>]+src=\"https?:", html)
        for part in records[assignment][student].parts:
            assert unescape(part.message) in text or part.message in html
    hidden_probe = records[assignment]["wrong"]
    assert "Grading report" in course.feedback_path(assignment, "wrong").read_text()
    assert hidden_probe.status == "graded"


def test_collect_notebook_and_lms_zip(tmp_path, capsys):
    from datetime import UTC, datetime

    course = Course(tmp_path / "c")
    course.release("transmission", ["s1", "s2"])
    nb = course.release_path("transmission", "s1")
    code, out, err = _cli(capsys, "--course", course.root, "collect", "transmission",
                          "--student", "s1", nb)
    first = course.store.current("transmission", "s1")
    assert code == 0 and out.strip() == str(course.root / first.file), err
    assert course.store.read_bytes(first) == nb.read_bytes()
    assert first.time_from == "no --submitted-at: the time of collection"
    assert abs((datetime.now(UTC) - first.submitted).total_seconds()) < 60
    archive = tmp_path / "lms.zip"
    own = {s: course.release_path("transmission", s).read_text().replace(
        "# n_r = ...", f"# n_r = ... ({s} wrote this)") for s in ("s1", "s2")}
    assert own["s1"] != own["s2"]
    now = datetime.now(UTC).timetuple()[:6]  # the zip's DOS time, read as UTC

    def member(name: str) -> zipfile.ZipInfo:
        return zipfile.ZipInfo(name, date_time=now)

    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr(member("s2_attempt_2014-11-21_transmission.ipynb"), own["s2"])
        zf.writestr(member("s1/transmission.ipynb"), own["s1"])
    at = ("--submitted-at", datetime.now(UTC).isoformat())  # a member's date is no time
    code, out, err = _cli(capsys, "--course", course.root, "collect", "transmission", *at,
                          archive)
    assert code == 0, err
    current = {s: course.store.current("transmission", s) for s in ("s1", "s2")}
    assert sorted(out.split()) == sorted(str(course.root / current[s].file)
                                         for s in ("s1", "s2"))
    for s in ("s1", "s2"):  # each student's own file, not the other's
        assert _graded_text(course, "transmission", s) == own[s]
    # s1's notebook under s2's name: its release signature says whose it is, so it is not
    # filed as s2's (and the zip's other members are stored)
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr(member("s2/transmission.ipynb"), own["s1"].replace("wrote", "copied"))
    code, out, err = _cli(capsys, "--course", course.root, "collect", "transmission", *at,
                          archive)
    assert code == 0 and out == "" and "not filed: its release signature says it is s1's" in err
    assert course.store.versions("transmission", "s2") == [current["s2"]]
    # a name on no roster (an unsigned notebook: only its name says): listed and skipped;
    # --strict refuses the whole zip
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr(member("intruder/transmission.ipynb"), unsigned(nb.read_text()))
    code, out, err = _cli(capsys, "--course", course.root, "collect", "transmission", *at,
                          archive)
    assert code == 0 and out == "" and "intruder is not on the roster" in err, err
    code, _, err = _cli(capsys, "--course", course.root, "collect", "transmission", *at,
                        "--strict", archive)
    assert code == 1 and "intruder is not on the roster" in err and "lms.zip" in err


def test_grade_refuses_without_sandbox(tmp_path, capsys, monkeypatch):
    from autograder.execution import sandbox

    course = Course(tmp_path / "c")
    course.release("transmission", ["s1"])
    handin.submit(course, "transmission", "s1",
                  course.release_path("transmission", "s1").read_bytes())
    monkeypatch.setattr(sandbox, "sandbox_status", lambda: (False, "bwrap: no permission"))
    code, _, err = _cli(capsys, "--course", course.root, "grade", "transmission")
    assert code == 1 and "refusing" in err and "--unsafe-no-sandbox" in err
    assert not course.results_path("transmission", "s1").exists()


@pytest.mark.sandbox
def test_student_kernel_cannot_use_the_solvers(tmp_path):
    course = Course(tmp_path / "c")
    course.release("transmission", ["s1"])
    from autograder import grading

    from .conftest import submit

    cheat = {k: v for k, v in ANSWERS["transmission"].items()}
    cheat["answer_n_r"] = ("from solutions.transmission import reduction_ratio\n"
                           "n_r = reduction_ratio(n_bg, r_in, r_out)")
    submit(course, "transmission", "s1", cheat)
    (record,) = grading.grade(course, "transmission", ["s1"], sandbox=True)
    assert record.parts[0].points == 0
    assert any("ModuleNotFoundError" in c.message or "No module" in c.message
               for c in record.cells)


def test_grade_a_student_without_submission(graded_course, capsys):
    course, _ = graded_course
    code, out, _ = _cli(capsys, "--course", course.root, "grade", "cartesian_ik", "--student",
                        "late")
    assert code == 0 and "late\t0/0\tnot_submitted" in out
    assert not course.results_path("cartesian_ik", "late").exists()


def test_a_regrade_of_the_same_bytes_gives_the_same_grade(graded_course):
    """Probe inputs come from the course secret and the submission's bytes (issue 10)."""
    course, records = graded_course
    from autograder import grading

    for assignment in ("cartesian_ik", "workspace_3r"):
        again = {r.student: r for r in grading.grade(course, assignment, ["honest", "wrong"],
                                                     jobs=2)}
        for student, result in again.items():
            first = records[assignment][student]
            assert result.probe_seed == first.probe_seed != ""
            assert [(p.grade_id, p.points, p.message) for p in result.parts] == \
                [(p.grade_id, p.points, p.message) for p in first.parts], (
                    result.status, result.message, result.cells)
        assert again["honest"].probe_seed != again["wrong"].probe_seed  # other bytes
