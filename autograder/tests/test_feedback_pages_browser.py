"""The real feedback pages, opened from file:// in headless chromium: what a student sees.

One course is released, submitted (ann: the honest answers, bob: the samples' WRONG ones),
graded in the sandbox and given its feedback pages once for the module; each test then reads
the page's own DOM. The measures are checked on pages made to fail (a corrupted or blank
image, a blank scene, the drawing stripped, an honest student's page), so a pass means
something.
"""

from __future__ import annotations

import ast
import base64
import contextlib
import io
import re
import time
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import pytest

from autograder import feedback, grading
from autograder.course import Course
from autograder.protocol import Variant
from autograder.results import Status

from .conftest import submit
from .fixtures.samples import WRONG, honest, wrong
from .test_feedback_drawings import MAX_PAGE, _drawn

pytestmark = [pytest.mark.browser, pytest.mark.sandbox, pytest.mark.slow]

ASSIGNMENTS = ["transmission", "puma_dh", "workspace_3r", "cartesian_ik"]
STUDENTS = {"ann": honest, "bob": wrong}
VIEWPORT = {"width": 1000, "height": 800}
#: A drawing is drawn when more than this fraction of its pixels stands out from its row
#: (the scene threshold of test_feedback_drawings; a plot draws far more than that).
DRAWN = 0.002
#: The feedback drawing's PNG in a page (nbconvert writes the img's alt before its src).
_PNG = re.compile(r'(<figure class="feedback-drawing"><img [^>]*?src="data:image/png;base64,)'
                  r'([^"]+)')


# ---------------------------------------------------------------- the course, once
@pytest.fixture(scope="module")
def pages(tmp_path_factory) -> SimpleNamespace:
    """Every assignment released to ann and bob, submitted, graded (sandbox) and fed back."""
    start = time.perf_counter()
    course = Course(tmp_path_factory.mktemp("feedback-pages") / "course")
    records, paths = {}, {}
    for a in ASSIGNMENTS:
        course.release(a, list(STUDENTS))
        for student, answers in STUDENTS.items():
            submit(course, a, student, answers(a, course.stored_variant(a, student)))
        graded = grading.grade(course, a, jobs=2, sandbox=True)
        assert {r.status for r in graded} == {Status.GRADED}, [(r.message, r.cells)
                                                                for r in graded]
        records[a] = {r.student: r for r in graded}
        written = feedback.generate(course, a)
        paths[a] = {p.parent.parent.name: p for p in written}
        assert set(paths[a]) == set(STUDENTS)
    sizes = {f"{a}/{s}": p.stat().st_size for a in ASSIGNMENTS for s, p in paths[a].items()}
    print(f"\nfeedback pages built in {time.perf_counter() - start:.1f} s; "
          f"sizes (bytes): {sizes}")
    assert max(sizes.values()) < MAX_PAGE
    return SimpleNamespace(course=course, records=records, paths=paths, sizes=sizes)


# ---------------------------------------------------------------- measures
@contextlib.contextmanager
def opened(chromium, path: Path, seen: SimpleNamespace | None = None) -> Iterator:
    """``path`` open from file://; on leaving, no error happened (uncaught, or on the console)
    and nothing was asked of the network (every http(s) request is aborted before it leaves).
    Given ``seen``, they are left in ``seen.errors`` and ``seen.remote`` instead of checked."""
    check = seen is None
    seen = seen or SimpleNamespace(errors=[], remote=[])
    page = chromium.new_page(viewport=VIEWPORT)
    page.on("pageerror", lambda e: seen.errors.append(str(e)))
    page.on("console", lambda m: m.type == "error" and seen.errors.append(m.text))
    page.on("request", lambda r: r.url.startswith(("http:", "https:"))
            and seen.remote.append(r.url))
    page.route(re.compile(r"^https?://"), lambda route: route.abort())
    try:
        page.goto(Path(path).as_uri(), wait_until="load")
        yield page
    finally:
        page.close()
    if check:
        assert (seen.errors, seen.remote) == ([], []), f"{path.name}: errors {seen.errors}, " \
            f"remote requests {seen.remote}"


def images(page, selector: str) -> list[dict]:
    """Each image ``selector`` finds: loaded (decoded, naturalWidth > 0), its box on screen
    once scrolled to, visible (CSS), and ``drawn`` (the share of its screenshot that is not
    background, see :func:`_drawn`)."""
    found = []
    for i in range(page.locator(selector).count()):
        img = page.locator(selector).nth(i)
        img.scroll_into_view_if_needed()
        state = img.evaluate("""e => {
            const r = e.getBoundingClientRect();
            return {loaded: e.complete && e.naturalWidth > 0, naturalWidth: e.naturalWidth,
                    left: r.left, right: r.right, top: r.top, bottom: r.bottom,
                    width: r.width, height: r.height, visible: e.checkVisibility(),
                    alt: e.alt};
        }""")
        state["drawn"] = _drawn(img.screenshot()) if state["width"] and state["height"] else 0.0
        found.append(state)
    return found


def shown(state: dict) -> bool:
    """Loaded, visible, with a non-empty box inside the viewport's width, and not blank."""
    return (state["loaded"] and state["visible"] and state["width"] > 0
            and state["height"] > 0 and state["left"] >= 0 and state["right"] <= VIEWPORT["width"]
            and state["drawn"] > DRAWN)


def scene_drawn(page, timeout_ms: int = 15_000) -> float:
    """How much of the feedback scene's meshcat canvas is drawn (0 when blank), waiting up to
    ``timeout_ms`` for the viewer to draw."""
    pane = page.frame_locator("figure.meshcat-scene iframe").first.locator(".meshcat-pane canvas")
    pane.wait_for(timeout=timeout_ms)
    pane.scroll_into_view_if_needed()
    deadline = time.monotonic() + timeout_ms / 1000
    while True:
        drawn = _drawn(pane.screenshot())
        if drawn > DRAWN or time.monotonic() > deadline:
            return drawn
        page.wait_for_timeout(250)


def visible_text(page, selector: str = "body") -> str:
    """What a reader sees of ``selector`` (innerText: no hidden elements, no attributes)."""
    return " ".join(page.locator(selector).first.inner_text().split())


# ---------------------------------------------------------------- what bob did wrong
def wrong_dh_row(variant: Variant) -> int:
    """The DH row (1..6) bob's WRONG table breaks, read off the samples themselves."""
    cell = WRONG["puma_dh"][0]

    def table(source: str) -> list:
        return ast.literal_eval(source.split("=", 1)[1].strip())

    right, bad = table(honest("puma_dh", variant)[cell]), table(wrong("puma_dh", variant)[cell])
    rows = [i for i, (r, b) in enumerate(zip(right, bad, strict=True), start=1) if r != b]
    assert len(rows) == 1, rows
    return rows[0]


def ik_miss_mm(variant: Variant) -> float:
    """How far bob's solution 1 misses (mm): the sample puts the wrist centre at the TCP."""
    return 1000 * variant.params["d_tcp"]


# ---------------------------------------------------------------- the pages
def test_puma_dh_page_draws_the_scene_and_names_the_wrong_row(pages, chromium):
    a = "puma_dh"
    row = wrong_dh_row(pages.course.stored_variant(a, "bob"))
    (part,) = [p for p in pages.records[a]["bob"].parts if p.points < p.max_points]
    assert part.grade_id == WRONG[a][2] and re.findall(r"row (\d) is wrong", part.message) == [
        str(row)], part.message
    with opened(chromium, pages.paths[a]["bob"]) as page:
        assert page.locator("figure.meshcat-scene iframe").count() == 1
        drawn = scene_drawn(page)
        figure = page.locator("figure.meshcat-scene")
        assert figure.is_visible() and figure.bounding_box()["width"] > 0
        said = visible_text(page, "figure.meshcat-scene")
        page_text = visible_text(page)
    assert drawn > DRAWN, f"bob's {a} scene looks blank ({drawn})"
    assert f"first at frame {row}: row {row} of your table" in said, said
    assert f"row {row} of your table" in page_text
    with opened(chromium, pages.paths[a]["ann"]) as page:  # the honest page names no row
        said = visible_text(page, "figure.meshcat-scene")
        assert scene_drawn(page) > DRAWN
    assert "gives exactly the reference frames 0..6" in said and "of your table" not in said


def test_cartesian_ik_page_shows_the_solution_posed(pages, chromium):
    a = "cartesian_ik"
    d = ik_miss_mm(pages.course.stored_variant(a, "bob"))
    with opened(chromium, pages.paths[a]["bob"]) as page:
        (drawing,) = images(page, "#cell-id\\=test-solutions .feedback-drawing img")
        said = visible_text(page, ".feedback-drawing")
    assert shown(drawing), drawing
    assert drawing["alt"].startswith("Your solutions for your pose")
    assert f"solution 1: the TCP is {d:.1f} mm from the target" in said, said
    assert d > 1.0
    with opened(chromium, pages.paths[a]["ann"]) as page:
        said = visible_text(page, ".feedback-drawing")
    assert "solution 1: the TCP is 0.0 mm from the target" in said, said


@pytest.mark.parametrize("a, plots", [("transmission", 1), ("workspace_3r", 2)])
def test_plot_pages_show_their_plots(pages, chromium, a, plots):
    """The feedback drawing, and on workspace_3r the student's own figure too."""
    with opened(chromium, pages.paths[a]["bob"]) as page:
        drawings = images(page, ".feedback-drawing img")
        everything = images(page, "img")
    assert len(drawings) == 1 and len(everything) == plots
    bad = [(s["alt"][:40], s) for s in everything if not shown(s)]
    assert bad == [], bad
    if a == "workspace_3r":  # the figure bob drew is the one his page shows
        (figure,) = pages.records[a]["bob"].figures.values()
        assert figure in pages.paths[a]["bob"].read_text(encoding="utf-8")


# ---------------------------------------------------------------- the measures can fail
def _variant_page(pages, tmp_path: Path, a: str, name: str, change) -> Path:
    html = pages.paths[a]["bob"].read_text(encoding="utf-8")
    changed = change(html)
    assert changed != html
    path = tmp_path / f"{name}.html"
    path.write_text(changed, encoding="utf-8")
    return path


def _white_png(b64: str) -> str:
    from PIL import Image

    size = Image.open(io.BytesIO(base64.b64decode(b64))).size
    buf = io.BytesIO()
    Image.new("RGB", size, "white").save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _attr(html: str) -> str:
    """``html`` as an attribute's value (for an iframe's srcdoc)."""
    return html.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


def test_offline_and_error_measures_see_a_remote_fetch_and_a_script_error(pages, chromium,
                                                                           tmp_path):
    leak = ('<script src="https://cdn.example.invalid/x.js"></script>'
            '<script>throw new Error("boom in the page")</script>')
    path = _variant_page(pages, tmp_path, "transmission", "leaky",
                         lambda h: h.replace("</body>", leak + "</body>", 1))
    seen = SimpleNamespace(errors=[], remote=[])
    with opened(chromium, path, seen):
        pass
    assert seen.remote == ["https://cdn.example.invalid/x.js"]
    assert any("boom in the page" in e for e in seen.errors), seen.errors


@pytest.mark.parametrize("a", ["transmission", "cartesian_ik"])
def test_image_measure_sees_a_broken_or_blank_drawing(pages, chromium, tmp_path, a):
    corrupt = _variant_page(pages, tmp_path, a, "corrupt",
                            lambda h: _PNG.sub(lambda m: m[1] + "iVBORw0KGgoAAAAnot+a+png", h))
    blank = _variant_page(pages, tmp_path, a, "blank",
                          lambda h: _PNG.sub(lambda m: m[1] + _white_png(m[2]), h))
    with opened(chromium, corrupt) as page:
        (broken,) = images(page, ".feedback-drawing img")
    with opened(chromium, blank) as page:
        (white,) = images(page, ".feedback-drawing img")
    assert not broken["loaded"] and broken["naturalWidth"] == 0 and not shown(broken)
    assert white["loaded"] and white["visible"] and white["width"] > 0
    assert white["drawn"] <= DRAWN and not shown(white), white


def test_scene_and_text_measures_see_a_blank_or_missing_scene(pages, chromium, tmp_path):
    a = "puma_dh"
    row = wrong_dh_row(pages.course.stored_variant(a, "bob"))
    canvas = ('<div class="meshcat-pane"><canvas width="800" height="400"></canvas></div>')
    blank = _variant_page(pages, tmp_path, a, "blank-scene",
                          lambda h: re.sub(r'srcdoc="[^"]*"', f'srcdoc="{_attr(canvas)}"', h))
    stripped = _variant_page(pages, tmp_path, a, "no-scene",
                             lambda h: re.sub(r'<figure class="meshcat-scene.*?</figure>',
                                              "", h, flags=re.S))
    with opened(chromium, blank) as page:
        drawn = scene_drawn(page, timeout_ms=1_500)
    assert drawn <= DRAWN, drawn
    with opened(chromium, stripped) as page:
        assert page.locator("figure.meshcat-scene").count() == 0
        text = visible_text(page)
    assert f"row {row} of your table" not in text
    assert f"row {row} is wrong" in text  # the grader's sentence stays: only the drawing went


@pytest.mark.parametrize("a", ASSIGNMENTS)
def test_a_page_fits_the_window_without_sideways_scrolling(pages, chromium, a):
    """At 1000 px, nothing widens the page (pictures shrink, long code scrolls in its box)."""
    with opened(chromium, pages.paths[a]["bob"]) as page:
        width = page.evaluate("document.documentElement.scrollWidth")
        inner = page.evaluate("window.innerWidth")
    assert width <= inner, f"{a}: the page is {width} px wide in a {inner} px window"


@pytest.mark.parametrize("a", ASSIGNMENTS)
def test_every_picture_on_a_page_says_what_it_shows(pages, chromium, a):
    """Alt text on every image, none of them nbconvert's stand-in."""
    with opened(chromium, pages.paths[a]["bob"]) as page:
        alts = page.evaluate("[...document.images].map(i => i.getAttribute('alt') || '')")
    assert alts, f"{a}: no picture on the page"
    assert all(alt.strip() and "No description has been provided" not in alt
               for alt in alts), f"{a}: {alts}"
