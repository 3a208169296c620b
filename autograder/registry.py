"""Discovery of the exercises: every ``exercises/<name>/exercise.py`` is one assignment.

The engine names no exercise: it lists the folders, loads each definition by its file path
(see :mod:`autograder.protocol` for what a definition holds) and checks it once, so a broken
exercise is reported with its folder and its problem, and the others still work.

>>> first = get(names()[0])
>>> first.max_score == sum(p.points for p in first.parts) > 0
True
"""

from __future__ import annotations

import importlib.util
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any

from .protocol import Param, Part, Variant

#: Where the exercise folders live: ``exercises/<name>/exercise.py`` beside ``<name>.ipynb``.
EXERCISES_DIR = Path(__file__).resolve().parent.parent / "exercises"
#: The graded checks of an exercise, beside exercise.py: what practice notebooks carry (so it
#: must not import exercise.py, the variant draw and key).
CHECKS_FILE = "checks.py"
#: grade_id of the locked cell that holds a student's parameters (first code cell).
PARAMS_CELL = "params"
#: A folder name that is also a valid nbgrader assignment and Python identifier.
NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")
_REQUIRED = {"TITLE": str, "ORDER": int, "VERSION": int, "PARAMS": dict, "EXAM": dict}
_FUNCTIONS = ("draw", "key", "plan", "exam_sheet", "exam_key")


class ExerciseError(ValueError):
    """An exercise folder that cannot be used (the message names the folder and the problem)."""


@dataclass(frozen=True)
class Exercise:
    """One loaded exercise definition (read-only view of its ``exercise.py``)."""

    name: str
    folder: Path
    module: ModuleType
    checks_module: ModuleType
    parts: tuple[Part, ...]
    checks: tuple[Callable, ...]

    @property
    def title(self) -> str:
        return self.module.TITLE

    @property
    def version(self) -> int:
        return self.module.VERSION

    @property
    def params(self) -> dict[str, Param]:
        return self.module.PARAMS

    @property
    def figures(self) -> dict[str, str]:
        return dict(getattr(self.module, "FIGURES", {}))

    @property
    def max_score(self) -> float:
        return float(sum(p.points for p in self.parts))

    @property
    def source(self) -> Path:
        """The nbgrader source notebook."""
        return self.folder / f"{self.name}.ipynb"

    def part(self, grade_id: str) -> Part:
        for p in self.parts:
            if p.grade_id == grade_id:
                return p
        raise KeyError(f"assignment {self.name!r} has no part {grade_id!r}")

    def hook(self, name: str) -> Callable | None:
        """An optional function of the definition (``personalize``, ``release_files``...)."""
        fn = getattr(self.module, name, None)
        return fn if callable(fn) else None

    # The definition's own functions (see autograder.protocol for what each must do).
    def draw(self, rng: Any) -> dict[str, Any]:
        return self.module.draw(rng)

    def key(self, params: dict[str, Any]) -> dict[str, Any]:
        return self.module.key(params)

    def plan(self, variant: Variant, rng: Any) -> Any:
        return self.module.plan(variant, rng)

    def exam_sheet(self, variant: Variant) -> str:
        return self.module.exam_sheet(variant)

    def exam_key(self, variant: Variant) -> str:
        return self.module.exam_key(variant)


def _folders() -> list[Path]:
    if not EXERCISES_DIR.is_dir():
        return []
    return [p for p in EXERCISES_DIR.iterdir() if (p / "exercise.py").is_file()]


def _load(folder: Path) -> Exercise:
    name = folder.name
    if not NAME.match(name):
        raise ExerciseError(f"{folder}: an exercise folder's name must be a letter then letters, "
                            "digits or _ (it is the nbgrader assignment name)")
    if not (folder / CHECKS_FILE).is_file():
        raise ExerciseError(f"{folder}: {CHECKS_FILE} is missing (the graded checks, one @check "
                            "per part)")
    module_name = f"autograder_exercise_{name}"
    # A package whose __path__ is the folder: exercise.py may import its siblings relatively.
    spec = importlib.util.spec_from_file_location(
        module_name, folder / "exercise.py", submodule_search_locations=[str(folder)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    where = folder / "exercise.py"
    try:
        spec.loader.exec_module(module)
        where = folder / CHECKS_FILE
        checks = importlib.import_module(f"{module_name}.{CHECKS_FILE[:-3]}")
    except Exception as exc:
        for loaded in [m for m in sys.modules if m == module_name or
                       m.startswith(module_name + ".")]:
            sys.modules.pop(loaded, None)
        raise ExerciseError(f"{where} does not load: {type(exc).__name__}: {exc}") from exc
    return _validated(name, folder, module, checks)


def _validated(name: str, folder: Path, module: ModuleType, checks_module: ModuleType) -> Exercise:
    where = folder / "exercise.py"
    for attr, kind in _REQUIRED.items():
        if not isinstance(getattr(module, attr, None), kind):
            raise ExerciseError(f"{where}: {attr} is missing or is not of type {kind.__name__}")
    for fn in _FUNCTIONS:
        if not callable(getattr(module, fn, None)):
            raise ExerciseError(f"{where}: the function {fn}() is missing")
    if not module.PARAMS or not all(isinstance(p, Param) for p in module.PARAMS.values()):
        raise ExerciseError(f"{where}: PARAMS must map each parameter name to a Param")
    if set(module.EXAM) != set(module.PARAMS):
        raise ExerciseError(f"{where}: EXAM must give exactly the PARAMS "
                            f"({', '.join(module.PARAMS)})")
    where = folder / CHECKS_FILE
    checks = sorted((fn for fn in vars(checks_module).values() if callable(fn)
                     and hasattr(fn, "part")
                     and getattr(fn, "__module__", None) == checks_module.__name__),
                    key=lambda fn: fn.__code__.co_firstlineno)
    if not checks:
        raise ExerciseError(f"{where}: no check (a function decorated with @check)")
    parts = tuple(fn.part for fn in checks)
    ids = [p.grade_id for p in parts]
    if len(set(ids)) != len(ids):
        raise ExerciseError(f"{where}: two checks share a grade id ({', '.join(ids)})")
    if not (folder / f"{name}.ipynb").is_file():
        raise ExerciseError(f"{folder}: the source notebook {name}.ipynb is missing")
    return Exercise(name, folder, module, checks_module, parts, tuple(checks))


@cache
def _loaded(folder: Path) -> Exercise:
    return _load(folder)


def names() -> list[str]:
    """The exercise names in exam order (``ORDER``, then name); broken ones are left out here
    and reported by :func:`get` and :func:`problems`."""
    found = []
    for folder in _folders():
        try:
            found.append(_loaded(folder))
        except ExerciseError:
            continue
    return [e.name for e in sorted(found, key=lambda e: (e.module.ORDER, e.name))]


def problems() -> list[str]:
    """One sentence per exercise folder that cannot be used."""
    out = []
    for folder in sorted(_folders()):
        try:
            _loaded(folder)
        except ExerciseError as exc:
            out.append(str(exc))
    return out


def get(name: str) -> Exercise:
    """The exercise called ``name``; a clear error for an unknown or broken one."""
    folder = EXERCISES_DIR / str(name)
    if NAME.match(str(name)) and (folder / "exercise.py").is_file():
        return _loaded(folder)
    raise ValueError(f"unknown assignment {name!r}; the assignments are: {', '.join(names())}")


def all_exercises() -> list[Exercise]:
    """Every usable exercise, in exam order."""
    return [get(n) for n in names()]
