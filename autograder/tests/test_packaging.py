"""A wheel of the project carries every file the engine reads besides its modules (the
feedback page's and the server's templates, the server's static files): setuptools ships a
package's other files only when ``[tool.setuptools.package-data]`` names them."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _patterns(repo: Path) -> list[tuple[Path, str]]:
    """``(package folder, glob)`` for each package-data pattern of ``repo``'s pyproject."""
    config = tomllib.loads((repo / "pyproject.toml").read_text())
    data = config["tool"]["setuptools"]["package-data"]
    return [(repo / package.replace(".", "/"), pattern)
            for package, patterns in data.items() for pattern in patterns]


def unshipped(repo: Path) -> set[str]:
    """The engine's files that are not Python modules (tests, caches and READMEs left out)
    and that no package-data pattern names."""
    data = {p for p in (repo / "autograder").rglob("*")
            if p.is_file() and p.suffix not in (".py", ".pyc", ".md")
            and "tests" not in p.relative_to(repo).parts and "__pycache__" not in p.parts}
    shipped = {p for folder, pattern in _patterns(repo) for p in folder.glob(pattern)}
    return {p.relative_to(repo).as_posix() for p in data - shipped}


def test_every_template_and_static_file_is_package_data():
    assert any((REPO / "autograder" / "templates").rglob("*.j2"))
    assert unshipped(REPO) == set()


def test_a_file_no_pattern_names_is_reported(tmp_path):
    repo = tmp_path / "repo"
    (repo / "autograder" / "server" / "static").mkdir(parents=True)
    shutil.copy(REPO / "pyproject.toml", repo)
    (repo / "autograder" / "server" / "static" / "named.css").write_text("")
    (repo / "autograder" / "server" / "fonts").mkdir()
    (repo / "autograder" / "server" / "fonts" / "stray.woff").write_text("")
    assert unshipped(repo) == {"autograder/server/fonts/stray.woff"}
