"""Fixtures for the site tests: the built site, a local HTTP server, headless Chromium."""

from __future__ import annotations

import functools
import http.server
import os
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from autograder.tests import machine

# The ``browser`` fixture (the site tests' chromium, launched from the session's one playwright
# driver) lives in autograder.tests.machine.

ROOT = Path(__file__).resolve().parents[2]
#: The built site: ``_build/html`` (``make book``), or a build elsewhere named by BOOK_SITE
#: (e.g. ``jupyter-book build . --path-output /tmp/x`` -> ``BOOK_SITE=/tmp/x/_build/html``).
SITE = Path(os.environ.get("BOOK_SITE") or ROOT / "_build" / "html")
SCREENSHOTS = SITE.parent / "screenshots"


def site_pages() -> list[str]:
    """Every HTML page of the built site, relative to it (empty when the site is not built).

    ``_static/*.html`` are the theme's Jinja template fragments, copied verbatim: not pages.
    """
    if not SITE.is_dir():
        return []
    pages = (p.relative_to(SITE).as_posix() for p in SITE.rglob("*.html"))
    return sorted(p for p in pages if not p.startswith("_static/"))


def maths_as_tex(soup):
    """Put each formula of a parsed page back as the TeX it was written in, between MathJax's
    delimiters (``\\(...\\)`` inline, ``\\[...\\]`` displayed), in place; returns ``soup``.

    The site's maths are MathML (book/_ext/mathml.py) whose ``alttext`` is their TeX: the
    chapter tests check what a formula says in the notation the chapters are written in.
    """
    for container in soup.select("span.math, div.math"):
        tex = " ".join(m.get("alttext", "") for m in container.find_all("math"))
        inline = container.name == "span"
        container.replace_with(("\\(" if inline else "\\[") + tex + ("\\)" if inline else "\\]"))
    return soup


@pytest.fixture(scope="session")
def site() -> Path:
    """The built site; a missing build is a failure, not a skip."""
    if not (SITE / "index.html").is_file():
        pytest.fail(f"{SITE} is missing: run `make book` before the browser tests")
    return SITE


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - the stdlib's signature
        pass


@pytest.fixture(scope="session")
def server(site: Path) -> Iterator[str]:
    """Base URL of the site served on 127.0.0.1 (ephemeral port) from a thread."""
    handler = functools.partial(_QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=5)


@pytest.fixture(scope="session")
def screenshots() -> Path:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    return SCREENSHOTS


@pytest.hookimpl(tryfirst=True)  # before -m deselects by marker
def pytest_collection_modifyitems(config, items):
    """Tests that only read the built site (they get :func:`site`, this module's, directly or
    through :func:`server`) are ``site`` tests: they need ``make book``, not a browser.

    Those that drive chromium are ``browser`` tests instead (marked by
    :func:`autograder.tests.machine.pytest_collection_modifyitems`). Both go by the fixture
    definition a test resolves to, never by a name: the server's tests have a ``site`` of
    their own (a course server).
    """
    for item in items:
        if machine.resolves_to(item, "site", __name__) and not any(
                machine.resolves_to(item, name, machine.__name__)
                for name in machine.CHROMIUM_FIXTURES):
            item.add_marker(pytest.mark.site)
