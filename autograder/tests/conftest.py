"""Shared fixtures: a course graded once per test session (under pytest's tmp_path)."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from autograder import grading, handin, notebooks
from autograder.course import Course

from .fixtures.engine import planar  # noqa: F401 - the engine's tests on planar_2r
from .fixtures.samples import fill, honest, wrong
from .machine import TEST_SEED  # the session's seed (shown on failure)

ASSIGNMENTS = ["transmission", "puma_dh", "workspace_3r", "cartesian_ik"]
#: An exercise folder for the copy tests, not a test package (its doctests run in
#: test_exercise_folder.py, loaded the way the engine loads an exercise).
collect_ignore = ["fixtures/planar_2r"]


def submit(course: Course, assignment: str, student: str, answers: dict[str, str]) -> None:
    nb = fill(course.student_template(assignment, student), answers)
    handin.submit(course, assignment, student, notebooks.dumps(nb))


def release_at(course: Course, assignment: str, when: str) -> None:
    """Date the release of ``assignment`` (every student released so far) at ``when`` (ISO
    UTC), as if it had been released then: a hand-in may not predate its release, and the
    tests of a term hand in at 2014 times."""
    from autograder.deadlines import iso, parse_time

    with course.store.transaction() as db:
        db.execute("UPDATE releases SET released_at = ? WHERE assignment = ?",
                   (iso(parse_time(when)), assignment))


def unsigned(text: str | bytes) -> str:
    """A notebook's text without its release signature (``metadata.autograder``): a notebook
    whose owner only its name (or the hand-in) can tell."""
    nb = notebooks.parse(text.encode() if isinstance(text, str) else text, "notebook")
    nb.metadata.pop("autograder", None)
    return notebooks.dumps(nb)


@pytest.fixture(scope="session")
def graded_course(tmp_path_factory):
    """honest: all right; wrong: one wrong part; untouched: the release as it came;
    broken: invalid JSON; other: a notebook of another assignment; late: never submitted.

    Graded in the sandbox: tests using this fixture are marked ``sandbox``."""
    course = Course(tmp_path_factory.mktemp("graded") / "course")
    for a in ASSIGNMENTS:
        course.release(a, ["honest", "wrong", "untouched", "late"])
    course.release("transmission", ["broken", "other"])
    for a in ASSIGNMENTS:
        for student, answers in (("honest", honest), ("wrong", wrong)):
            submit(course, a, student, answers(a, course.stored_variant(a, student)))
        handin.submit(course, a, "untouched", course.release_path(a, "untouched").read_bytes())
    handin.submit(course, "transmission", "broken", '{"cells": [ this is not json')
    # a classmate's signed notebook is refused at hand-in; an unsigned one gets this far
    other = notebooks.read(course.release_path("puma_dh", "honest"))
    del other.metadata["autograder"]
    handin.submit(course, "transmission", "other", notebooks.dumps(other))
    records = {a: {r.student: r for r in grading.grade(course, a, jobs=2, sandbox=True)}
               for a in ASSIGNMENTS}
    return course, records




@pytest.fixture
def rng(request) -> np.random.Generator:
    """A generator of this test's own, from the session seed and the test's id."""
    return np.random.default_rng([TEST_SEED, zlib.crc32(request.node.nodeid.encode())])


@pytest.hookimpl(tryfirst=True)  # before -m deselects by marker
def pytest_collection_modifyitems(config, items):
    """Tests on the sandbox-graded course are sandbox tests, and slow ones."""
    for item in items:
        if "graded_course" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.sandbox)
            item.add_marker(pytest.mark.slow)
