"""Tests of the exercises' own checks (``exercises/<name>/tests/test_*.py``, and those of all
exercises in ``exercises/tests``), graded in-process.

pytest collects only the test files here: the exercises' modules are loaded by the registry as
packages (their doctests run in autograder/tests/test_exercise_folder.py), and each folder's
``tests/samples.py`` is read through autograder/tests/fixtures/samples.py.

The fixtures grade an exercise's sample answers with its checks in this process, no kernel:
the parameters cell the student gets (:func:`autograder.notebooks.params_code`), then the
answers, then the grader's own exports and checks (:func:`autograder.checks.run.judge`).
"""

from __future__ import annotations

import math
import re
import sys
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from autograder import checks, notebooks, registry
from autograder.checks.run import evaluate_exports, judge
from autograder.protocol import Variant, fmt
from autograder.tests.machine import TEST_SEED
from autograder.variants import exam_variant

HERE = Path(__file__).resolve().parent


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Only ``<exercise>/tests/test_*.py``: the exercise modules are not importable alone."""
    path = Path(collection_path)
    if path.suffix == ".py" and path != Path(__file__):
        return not (path.parent.name == "tests" and path.name.startswith("test_"))
    return None


@pytest.fixture
def rng(request) -> np.random.Generator:
    """A generator of this test's own, from the session seed and the test's id."""
    return np.random.default_rng([TEST_SEED, zlib.crc32(request.node.nodeid.encode())])


def grade(name: str, answers: dict[str, str], rng: np.random.Generator,
          variant: Variant | None = None) -> SimpleNamespace:
    """The parts of ``name`` graded on ``answers`` (answer cell -> source), in-process.

    Returns ``parts`` (grade id -> PartResult), ``exported``, ``plan`` and ``variant``.
    """
    exercise = registry.get(name)
    variant = variant or exam_variant(name)
    namespace: dict[str, Any] = {"__name__": "__main__"}
    exec(notebooks.params_code(exercise.params, variant.params), namespace)  # noqa: S102
    for source in answers.values():
        try:  # as in a kernel: a failing cell is recorded by the exports, not fatal
            exec(source, namespace)  # noqa: S102 - our own samples
        except Exception:  # noqa: BLE001
            pass
    plan = checks.plan(variant, rng)
    results = judge(exercise.checks, variant, plan, namespace)
    exported, _ = evaluate_exports(plan.exports, namespace)
    if "matplotlib.pyplot" in sys.modules:  # a sample's figure, drawn for nothing here
        sys.modules["matplotlib.pyplot"].close("all")
    return SimpleNamespace(parts={r.grade_id: r for r in results}, exported=exported,
                           plan=plan, variant=variant)


@pytest.fixture
def graded(rng) -> Callable[..., SimpleNamespace]:
    """:func:`grade` with the test's own ``rng``."""
    return lambda name, answers, variant=None: grade(name, answers, rng, variant)


def _floats(value: Any) -> Iterator[float]:
    """Every non-integral float in nested JSON-plain data (integral ones, like a count or a
    0.0 entry, cannot be told from the counts a sentence may give)."""
    if isinstance(value, dict):
        for v in value.values():
            yield from _floats(v)
    elif isinstance(value, list | tuple):
        for v in value:
            yield from _floats(v)
    elif isinstance(value, float) and math.isfinite(value) and value != int(value):
        yield value


def _texts(x: float) -> set[str]:
    """A number as the feedback may print it: fmt()'s 5 digits, 3 and 4 significant digits;
    but a one- or two-digit integer (0.9999 at 3 digits is "1"), which a sentence's counts,
    rows and joints use."""
    forms = {form for v in (x, abs(x)) for form in (fmt(v), f"{v:.3g}", f"{v:.4g}")}
    return {f for f in forms if not re.fullmatch(r"-?\d{1,2}", f)}


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def numbers_leaked(result: SimpleNamespace) -> dict[str, set[str]]:
    """Per part, the numbers of its hint that are key or private-plan values (and not the
    student's own exported values nor the public parameters, which a hint may repeat)."""
    secret = set().union(*map(_texts, _floats([result.variant.answers, result.plan.private])))
    public = set().union(*map(_texts, _floats([result.exported, result.variant.params])))
    found = {}
    for gid, part in result.parts.items():
        bad = (set(NUMBER.findall(part.hint)) & secret) - public
        if bad:
            found[gid] = bad
    return found


@pytest.fixture
def leaked() -> Callable[[SimpleNamespace], dict[str, set[str]]]:
    """:func:`numbers_leaked`: per part, the key's or the private plan's numbers in its hint."""
    return numbers_leaked
