"""A pytest plugin (``-p autograder.tests.machine`` in pyproject): the selected tests get what
they need from this machine, or the run stops before any test with one line saying what to
install. A missing sandbox never turns a sandboxed test into an unsandboxed one.

Tests marked ``sandbox`` need a working bubblewrap; tests marked ``browser`` need Debian's
chromium. ``make test-fast`` deselects both, and the header then says what is missing.
"""

from __future__ import annotations

import hashlib
import os
import re
import secrets
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

#: One seed for the session's random inputs (the ``rng`` fixture's generators and every course
#: seed a test makes): ``TEST_SEED=N`` replays a run with the same tests selected; a failed
#: test says which N.
TEST_SEED = int(os.environ.get("TEST_SEED") or secrets.randbits(32))
#: Kept in the environment: the instructor self-check reads it in-process and in kernels.
os.environ["TEST_SEED"] = str(TEST_SEED)
_RUN_FOLDER = re.compile(r"/pytest-\d+/")


def replayable_course_seed(root: Path) -> str:
    """A course seed from ``TEST_SEED`` and the course's folder below pytest's numbered run
    folder (``template0/c`` is the same folder in every run of the same tests)."""
    text = Path(root).resolve().as_posix()
    tail = _RUN_FOLDER.split(text, maxsplit=1)[-1]
    return hashlib.sha256(f"{TEST_SEED}\x1f{tail}".encode()).hexdigest()[:32]


#: What a course tool uses (kept for the test that it is random).
random_course_seed = None


def pytest_configure(config) -> None:
    global random_course_seed
    import autograder.course

    random_course_seed = autograder.course.new_course_seed
    autograder.course.new_course_seed = replayable_course_seed


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.failed:
        report.sections.append(("random inputs", f"replay with TEST_SEED={TEST_SEED} (course "
                                "seeds, the rng fixture's draws and the self-check's probes)"))

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",  # we run as root in CI
    "--enable-unsafe-swiftshader",  # WebGL on the CPU; --use-gl=swiftshader renders blank
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]



def _sandbox() -> tuple[bool, str]:
    from autograder.execution import sandbox_status

    return sandbox_status()


def pytest_report_header(config) -> str:
    works, why = _sandbox()
    browser = shutil.which("chromium")
    return (f"sandbox: {'bubblewrap works' if works else 'NOT AVAILABLE (' + why + ')'}; "
            f"browser: {browser or 'NOT AVAILABLE (no chromium)'}")


@pytest.hookimpl(trylast=True)  # after -m has deselected what the run does not want
def pytest_collection_modifyitems(session, config, items) -> None:
    wanted = {m for item in items for m in ("sandbox", "browser") if item.get_closest_marker(m)}
    missing = []
    if "sandbox" in wanted:
        works, why = _sandbox()
        if not works:
            missing.append(f"a working bubblewrap sandbox ({why})")
    if "browser" in wanted and shutil.which("chromium") is None:
        missing.append("Debian's chromium")
    if missing:
        pytest.exit(f"the selected tests need {' and '.join(missing)}: run `make "
                    "system-packages` as root (apt-get install -y chromium bubblewrap), or "
                    "`make test-fast` to test without them", returncode=1)


@pytest.fixture(scope="session")
def playwright_driver() -> Iterator:
    """The session's one playwright driver: its sync API runs once per process, so every
    browser of the session is launched from it."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        yield p


def _launch(driver):
    """Debian's chromium (never a downloaded browser), with the flags that render WebGL."""
    executable = shutil.which("chromium")
    if executable is None:
        pytest.fail("Debian chromium is not installed (apt-get install chromium)")
    return driver.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)


@pytest.fixture(scope="session")
def browser(playwright_driver) -> Iterator:
    """The site tests' chromium, for the whole session."""
    b = _launch(playwright_driver)
    yield b
    b.close()


@pytest.fixture(scope="module")
def chromium(playwright_driver) -> Iterator:
    """A chromium of the test module's own, closed after it: the feedback pages' heavy 3D
    scenes never share a browser process with the site tests (a shared one once failed a
    later full-page screenshot of the site)."""
    b = _launch(playwright_driver)
    yield b
    b.close()
