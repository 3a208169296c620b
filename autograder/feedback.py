"""``feedback``: nbgrader's generate_feedback, with hidden tests cleared and nothing remote.

The autograded notebook already holds, per test cell, the grader's sentence and points (see
:mod:`autograder.nbgrader_ext`); hidden-test regions are removed (``ClearHiddenTests``) and the
HTML gets no CDN script (no MathJax/require.js URLs: the maths in feedback is plain text).
"""

from __future__ import annotations

import os
import re
import warnings
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from . import registry
from .course import Course, CourseError
from .store import file_lock

_REMOTE = re.compile(r"<script[^>]+src=\"https?://[^\"]*\"[^>]*>\s*</script>", re.S)
#: Added to every page: pictures shrink to the column (a student's drawing is 1080 px wide and
#: made the page scroll sideways), long code scrolls inside its block, tables get rules.
STYLE = """<style id="autograder-feedback">
img { max-width: 100%; height: auto; }
pre { white-space: pre; overflow-x: auto; max-width: 100%; }
.jp-RenderedMarkdown table, .feedback-drawing table { border-collapse: collapse; }
.jp-RenderedMarkdown th, .jp-RenderedMarkdown td { border: 1px solid #bbb; padding: 0.2em 0.6em; }
</style>"""


def polished(html: str) -> str:
    """The page without remote scripts, with :data:`STYLE` before ``</head>`` (once).

    >>> polished('<head><script src="https://cdn.x/y.js"></script></head>').count("<style")
    1
    >>> "cdn.x" in polished('<head><script src="https://cdn.x/y.js"></script></head>')
    False
    """
    html = _REMOTE.sub("", html)
    if 'id="autograder-feedback"' not in html:
        html = html.replace("</head>", STYLE + "\n</head>", 1)
    return html


def _api(course: Course):
    from nbconvert.preprocessors import CSSHTMLHeaderPreprocessor
    from nbgrader.preprocessors import ClearHiddenTests, GetGrades

    from .nbgrader_ext import AddDrawings

    return course.nbgrader_api(
        GenerateFeedback={"preprocessors": [AddDrawings, ClearHiddenTests, GetGrades,
                                            CSSHTMLHeaderPreprocessor]},
        AddDrawings={"course_root": str(course.root)},
        ClearHiddenTests={"enforce_metadata": False},
        HTMLExporter={"mathjax_url": ""},
    )


def generate(
    course: Course, assignment: str, progress: Callable[[int], Any] | None = None
) -> list[Path]:
    """One HTML page per graded student: ``DIR/feedback/<student>/<A>/<A>.html``."""
    registry.get(assignment)
    graded = course.autograded_dir()
    students = sorted(p.name for p in graded.iterdir()
                      if (p / assignment / f"{assignment}.ipynb").exists()) if graded.exists() \
        else []
    api = _api(course)
    written = []
    for student in students:
        with file_lock(course.lock_path("gradebook")):  # not while a version is recorded
            written.append(page(course, assignment, student, api))
        if progress:
            progress(1)
    return written


def page(course: Course, assignment: str, student: str, api: Any = None) -> Path:
    """nbgrader's feedback page of ``student``'s autograded notebook, polished; its path."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = (api or _api(course)).generate_feedback(assignment, student, force=True)
    path = course.feedback_path(assignment, student)
    if not result["success"] or not path.exists():
        raise CourseError(f"feedback for {student}/{assignment} failed: "
                          f"{(result.get('error') or result.get('log') or '')[-1500:]}")
    html = path.read_text()
    cleaned = polished(html)
    if cleaned != html:
        path.write_text(cleaned)
    return path


def check_zip_dest(dest: Path) -> Path:
    """``dest``, or CourseError when it cannot be the feedback archive (checked before any
    feedback is generated)."""
    dest = Path(dest)
    if dest.suffix.lower() != ".zip":
        raise CourseError(f"{dest}: the feedback archive's name must end in .zip")
    if not dest.parent.is_dir():
        raise CourseError(f"{dest.parent}: no such directory")
    return dest


def write_zip(course: Course, assignment: str, pages: list[Path], dest: Path) -> Path:
    """One archive for the LMS's bulk feedback upload: ``<student>/<A>.html`` and whatever
    nbgrader wrote beside it (its assets), one folder per student; written atomically."""
    dest = check_zip_dest(dest)
    tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for page in pages:
            folder = page.parent  # feedback/<student>/<A>/
            student = folder.parent.name
            for path in sorted(folder.rglob("*")):
                if path.is_file() and path.name != "timestamp.txt":
                    zf.write(path, f"{student}/{path.relative_to(folder).as_posix()}")
    tmp.replace(dest)
    return dest
