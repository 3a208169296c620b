"""Benchmark the book: cold build, cached rebuild, site size, weight of each page and scene.

Builds into a temporary directory (``jupyter-book build --path-output``), so the real
``_build`` and its execution cache are untouched. Run by ``make bench-book``::

    .venv/bin/python book/_tools/bench.py [--keep]

A page's weight is its HTML plus every local script, stylesheet, icon and image it references
(what a first visit downloads, before MathJax's lazily loaded fonts); a scene's weight is its
``<figure>`` plus its registration ``<script>`` in the page.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import unquote, urlsplit

from bs4 import BeautifulSoup

ROOT = Path(__file__).resolve().parents[2]
JB = Path(sys.executable).parent / "jupyter-book"
SCENE_BUDGET = 60_000  # bytes a scene may add to its page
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", action="store_true", help="keep the temporary build")
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-book-"))
    try:
        cold = build(tmp)
        cached = build(tmp)
        print(f"cold build (execution)  {cold:8.1f} s")
        print(f"cached rebuild          {cached:8.1f} s\n")
        over = report(tmp / "_build" / "html")
    finally:
        if args.keep:
            print(f"\nbuild kept in {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return 1 if over else 0


if __name__ == "__main__":
    raise SystemExit(main())
