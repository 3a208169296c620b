"""The instructor's self-check, called from the hidden part of a source notebook's test cells.

Runs the grader's own checks in-process on the notebook's namespace (trusted instructor code
only: the student's kernel never sees this module, and release notebooks never call it).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from ..assignments import get
from ..variants import answer_key
from . import grade, plan


def _evaluate(source: str, namespace: dict[str, Any]) -> Any:
    *body, last = source.rstrip().splitlines()
    scope = dict(namespace)
    exec("\n".join(body), scope)  # noqa: S102 - instructor notebook, trusted
    return json.loads(json.dumps(eval(last, scope)))  # noqa: S307 - idem


def check(assignment: str, grade_id: str, namespace: dict[str, Any]) -> str:
    """Assert that the part ``grade_id`` earns full marks for the notebook's answers.

    Returns the feedback sentence of that part.
    """
    spec = get(assignment)
    params = {name: _plain(namespace[name]) for name in spec.params}
    variant = {"assignment": assignment, "student": "source", "generator_version": 1,
               "params": params, "answers": answer_key(assignment, params)}
    exports, private = plan(variant, np.random.default_rng())
    exported, errors = {}, {}
    for name, source in exports.items():
        try:
            exported[name] = _evaluate(source, namespace)
        except Exception as exc:  # noqa: BLE001 - becomes the part's message
            errors[name] = f"{type(exc).__name__}: {exc}"
    result = next(r for r in grade(variant, exported, errors, private) if r.grade_id == grade_id)
    assert result.points == result.max_points, result.message
    return result.message


def _plain(value: Any) -> Any:
    return json.loads(json.dumps(np.asarray(value).tolist() if hasattr(value, "tolist")
                                 else value))
