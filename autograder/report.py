"""The grading report shown at the top of a student's feedback: it is part of the page, so
it lives in :mod:`autograder.feedback_page` (layout, styles, cell order, output shapes); this
name stays for the code that imports it from here."""

from __future__ import annotations

from .feedback_page import report_markdown

__all__ = ["report_markdown"]
