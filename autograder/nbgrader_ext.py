"""nbgrader preprocessors: how this grader plugs into nbgrader 0.9.6 through config only.

:class:`RecordChecks` takes the place of nbgrader's ``Execute`` in
``Autograde.autograde_preprocessors``: instead of running the notebook (whose asserts a student
could defeat), it writes the results of the grader's own checks into the test cells (a
one-sentence message on stdout and the points as the cell's single ``execute_result``, which
``nbgrader.utils.determine_grade`` reads as partial credit), puts the student's parameters back
into the locked cell (nbgrader restored the master copy), and adds a grading report on top.
nbgrader's ``SaveAutoGrades`` then fills the gradebook and ``generate_feedback`` renders it.
"""

from __future__ import annotations

import json
from pathlib import Path

from nbformat import NotebookNode
from nbformat.v4 import new_markdown_cell, new_output
from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets import Unicode

from . import notebooks
from .assignments import PARAMS_CELL
from .report import report_markdown


class RecordChecks(NbGraderPreprocessor):
    """Write the stored check results of (assignment, student) into the notebook."""

    course_root = Unicode("", help="The course directory").tag(config=True)

    def preprocess(self, nb: NotebookNode, resources: dict) -> tuple[NotebookNode, dict]:
        info = resources["nbgrader"]
        assignment, student = info["assignment"], info["student"]
        root = Path(self.course_root)
        results_file = root / "autograder" / "results" / assignment / f"{student}.json"
        variant_file = root / "variants" / assignment / f"{student}.json"
        if not results_file.exists() or not variant_file.exists():
            raise ValueError(f"no check results for {student}/{assignment}: run grade first")
        results = json.loads(results_file.read_text())
        variant = json.loads(variant_file.read_text())
        parts = {p["grade_id"]: p for p in results["parts"]}
        for cell in nb.cells:
            gid = notebooks.grade_id(cell)
            if gid == PARAMS_CELL:
                cell.source = notebooks.params_source(assignment, variant["params"])
            if cell.cell_type != "code":
                continue
            cell.outputs = []
            if gid in parts and notebooks.is_test(cell):
                part = parts[gid]
                cell.outputs = [
                    new_output("stream", name="stdout", text=part["message"] + "\n"),
                    new_output("execute_result", data={"text/plain": repr(float(part["points"]))},
                               execution_count=None),
                ]
            elif gid == "answer_plot" and results.get("plot_png"):
                cell.outputs = [new_output("display_data",
                                           data={"image/png": results["plot_png"],
                                                 "text/plain": "<your figure>"})]
        nb.cells.insert(0, new_markdown_cell(report_markdown(results)))
        return nb, resources
