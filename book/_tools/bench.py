"""Benchmark the book: cold build, cached rebuild, site size, weight of each page and scene.

Builds into a temporary directory (``jupyter-book build --path-output``), so the real
``_build`` and its execution cache are untouched. Run by ``make bench-book``::

    .venv/bin/python book/_tools/bench.py [--keep]
    .venv/bin/python book/_tools/bench.py --site _build/html   # weights and timing only

A page's weight is its HTML plus every local script, stylesheet, icon and image it references
(what a first visit downloads, before MathJax's lazily loaded fonts); a scene's weight is its
``<figure>`` plus its registration ``<script>`` in the page.

Time to the first scene: each chapter served over http on 127.0.0.1 and opened in headless
Debian Chromium (playwright), from navigation start to its first scene mounted, sized and
drawn (scrolled to, as a reader would), with a warm cache (one visit first, so the 853 KB
viewer bundle is cached, as when a reader comes from another page). Printed against the
2 s target; a figure, not a test (the machine is shared).
"""

from __future__ import annotations

import argparse
import functools
import http.server
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from urllib.parse import unquote, urlsplit

from bs4 import BeautifulSoup

from autograder.tests.machine import CHROMIUM_ARGS  # the one set of flags the tests use too

ROOT = Path(__file__).resolve().parents[2]
JB = Path(sys.executable).parent / "jupyter-book"
SCENE_BUDGET = 60_000  # bytes a scene may add to its page
FIRST_SCENE_TARGET = 2.0  # seconds from navigation to the first scene of a chapter
FIRST_SCENE_READY = (
    "() => { const p = document.querySelector('.meshcat-pane');"
    " const c = p && p.querySelector('canvas');"
    " return !!(p && p.getAttribute('data-meshcat-ready') === '1' && c && c.width > 0"
    " && p.getBoundingClientRect().height > 0); }"
)
SCENE = re.compile(
    r'<figure class="meshcat-scene">.*?</figure><script>\(window\.meshcatScenes.*?</script>',
    re.DOTALL,
)


def build(out: Path) -> float:
    """One ``jupyter-book build`` of the repository into ``out``; returns seconds."""
    cmd = [str(JB), "build", str(ROOT), "--path-output", str(out),
           "--warningiserror", "--keep-going"]
    t0 = time.perf_counter()
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if run.returncode != 0:
        sys.stderr.write(run.stdout[-4000:] + run.stderr[-4000:])
        raise SystemExit(f"bench: build failed (exit {run.returncode})")
    return elapsed


def page_assets(page: Path, site: Path) -> set[Path]:
    """Local files a page references (scripts, stylesheets, icons, images)."""
    soup = BeautifulSoup(page.read_text(encoding="utf-8"), "html.parser")
    urls = [t.get("src") for t in soup.find_all(["script", "img"])]
    urls += [t.get("href") for t in soup.find_all("link")
             if set(t.get("rel", [])) & {"stylesheet", "icon", "preload"}]
    found = set()
    for url in filter(None, urls):
        if re.match(r"^[a-z]+:", url):
            continue
        path = (page.parent / unquote(urlsplit(url).path)).resolve()
        if path.is_file() and site.resolve() in path.parents:
            found.add(path)
    return found


def kb(n: int) -> str:
    return f"{n / 1000:8.1f} KB"


def report(site: Path) -> int:
    """Print site, page and scene weights; returns the number of scenes over budget."""
    total = sum(f.stat().st_size for f in site.rglob("*") if f.is_file())
    print(f"site total              {kb(total)}  ({sum(1 for _ in site.rglob('*'))} files)")
    for sub in ("_static/mathjax", "_static/meshcat"):
        size = sum(f.stat().st_size for f in (site / sub).rglob("*") if f.is_file())
        print(f"  {sub:<21} {kb(size)}")
    over = 0
    print("\npage                                  html      first visit  scenes")
    for page in sorted(site.rglob("*.html")):
        rel = page.relative_to(site).as_posix()
        if rel.startswith("_static/"):
            continue
        html = page.read_text(encoding="utf-8")
        scenes = [len(m.group(0).encode()) for m in SCENE.finditer(html)]
        weight = page.stat().st_size + sum(a.stat().st_size for a in page_assets(page, site))
        print(f"{rel:<36} {kb(page.stat().st_size)} {kb(weight)}  {len(scenes)}")
        for i, size in enumerate(scenes, 1):
            flag = "" if size <= SCENE_BUDGET else f"  OVER the {SCENE_BUDGET // 1000} KB budget"
            over += size > SCENE_BUDGET
            print(f"    scene {i:<2}                       {kb(size)}{flag}")
    return over


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - the stdlib's signature
        pass


def first_scene_times(site: Path) -> dict[str, float]:
    """Seconds from navigation start to the first scene drawn, per chapter (warm cache)."""
    from playwright.sync_api import sync_playwright

    chapters = [c for c in sorted((site / "book" / "chapters").glob("*.html"))
                if 'class="meshcat-pane"' in c.read_text(encoding="utf-8")]
    chromium = shutil.which("chromium")
    if chromium is None:
        raise SystemExit("bench: Debian chromium is not installed (apt-get install chromium)")
    httpd = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(_QuietHandler, directory=str(site)))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    base = f"http://127.0.0.1:{httpd.server_address[1]}/"
    times: dict[str, float] = {}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 900})
                page.goto(base + chapters[0].relative_to(site).as_posix(), wait_until="load")
                for chapter in chapters:
                    url = base + chapter.relative_to(site).as_posix()
                    t0 = time.monotonic()
                    page.goto(url, wait_until="commit")
                    page.locator(".meshcat-pane").first.scroll_into_view_if_needed(
                        timeout=30_000)
                    page.wait_for_function(FIRST_SCENE_READY, timeout=30_000, polling=20)
                    page.evaluate("() => new Promise(r => requestAnimationFrame(() => r()))")
                    times[chapter.relative_to(site).as_posix()] = time.monotonic() - t0
            finally:
                browser.close()
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=5)
    return times


def report_first_scenes(site: Path) -> int:
    """Print the time to each chapter's first scene; returns how many miss the target."""
    print(f"\nfirst scene (http, warm cache)   target {FIRST_SCENE_TARGET:.1f} s")
    slow = 0
    for page, t in first_scene_times(site).items():
        flag = "" if t < FIRST_SCENE_TARGET else "  OVER the target"
        slow += t >= FIRST_SCENE_TARGET
        print(f"{page:<36} {t:8.2f} s{flag}")
    return slow


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", action="store_true", help="keep the temporary build")
    parser.add_argument("--site", type=Path,
                        help="report on this built site (e.g. _build/html) instead of building")
    args = parser.parse_args()
    if args.site is not None:
        if not (args.site / "index.html").is_file():
            raise SystemExit(f"bench: {args.site} is not a built site")
        over = report(args.site)
        slow = report_first_scenes(args.site)
        return 1 if over or slow else 0
    tmp = Path(tempfile.mkdtemp(prefix="bench-book-"))
    try:
        cold = build(tmp)
        cached = build(tmp)
        print(f"cold build (execution)  {cold:8.1f} s")
        print(f"cached rebuild          {cached:8.1f} s\n")
        over = report(tmp / "_build" / "html")
        slow = report_first_scenes(tmp / "_build" / "html")
    finally:
        if args.keep:
            print(f"\nbuild kept in {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return 1 if over or slow else 0


if __name__ == "__main__":
    raise SystemExit(main())
