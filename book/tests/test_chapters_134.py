"""Chapters 1, 3 and 4 as built: what a referee reads on the page (issue 12).

Reads the HTML of the built site (``_build/html``, from ``make book``): a missing build is a
failure, as for every ``site`` test.
The formulas themselves are checked at solver level (``solutions/tests``); these tests check
that the pages say what those tests check.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from bs4 import BeautifulSoup

from solutions import transmission as tr
from solutions import workspace as ws
from solutions.figures import workspace_3r as fw

from .conftest import maths_as_tex

CHAPTERS = {1: "01_transmission", 3: "03_workspace_3r", 4: "04_cartesian_ik"}


def page(site: Path, number: int) -> BeautifulSoup:
    path = site / "book" / "chapters" / f"{CHAPTERS[number]}.html"
    assert path.is_file(), f"{path} is not built: run make book"
    # The maths as their TeX, as the chapters write them (the page holds MathML).
    return maths_as_tex(BeautifulSoup(path.read_text(encoding="utf-8"), "html.parser"))


def text(soup: BeautifulSoup) -> str:
    return " ".join((soup.find("main") or soup).get_text(" ").split())


def section(soup: BeautifulSoup, title: str):
    for s in soup.find_all("section"):
        h = s.find(re.compile("^h[1-6]$"))
        if h is not None and h.get_text(" ", strip=True).rstrip("#").strip() == title:
            return s
    raise AssertionError(f"no section titled {title!r}")


@pytest.mark.parametrize("number", sorted(CHAPTERS))
def test_every_question_has_a_collapsed_worked_answer(number, site):
    quiz = section(page(site, number), "Check your understanding")
    questions = quiz.find("ol").find_all("li", recursive=False)
    assert len(questions) >= 3
    for q in questions:
        answers = q.select("details.sd-dropdown")
        assert len(answers) == 1, q.get_text(" ", strip=True)[:80]
        assert not answers[0].has_attr("open")                       # collapsed by default
        assert len(answers[0].get_text(" ", strip=True)) > 150       # an answer, not a hint


@pytest.mark.parametrize(("number", "words"), [
    (1, ["multiply", "1/n_r", "factor 2"]),
    (3, ["l_{max} - (l_{med} + l_{min})", "0 when"]),
    (4, ["atan instead of atan2", "s_5", "(q_3, q_2, q_1)"]),
])
def test_common_mistakes_box(number, words, site):
    box = page(site, number).select_one("div.admonition.warning")
    assert box is not None and "Common mistakes" in box.get_text()
    body = " ".join(box.get_text(" ").split()).replace("\\", "")
    for w in words:
        assert w.replace("\\", "") in body, w


def test_chapter_1_bevel_sizes_give_the_printed_ratio(site):
    t = text(page(site, 1))
    m = re.search(r"pitch radii of ([\d.]+) mm for the pinion and ([\d.]+) mm for the wheel, "
                  r"chosen so that their ratio is ([\d.]+)", t)
    assert m, "the bevel sizes sentence is missing"
    pinion, wheel, ratio = map(float, m.groups())
    assert wheel / pinion == pytest.approx(ratio, abs=0.005)        # the printed numbers agree
    assert ratio == pytest.approx(tr.EXAM["n_bg"])
    assert "keeps it" not in t


def test_chapter_3_primary_and_dexterous_wording_and_the_case_b_note(site):
    soup = page(site, 3)
    statement = " ".join(section(soup, "The exercise").get_text(" ").split())
    assert "any orientation" not in statement and "at least one orientation" in statement
    t = text(soup)
    published = ws.EXAM_PUBLISHED_CASE_B
    assert f"< {published['l_med + l_min']:g} =" in t                 # the sheet's 0.8 quoted
    l_min, l_med, _ = sorted(fw.EXAM_CASES["b"])
    assert re.search(rf"l_{{med}} \+ l_{{min}}\\\) = {l_med + l_min:g} m", t)
    (lo, hi), = ws.planar_dexterous_intervals(fw.EXAM_CASES["a"])
    assert f"{lo:.2g} m \\(\\le r \\le\\) {hi:.2g} m" in t


def test_chapter_4_symbolic_table_and_both_singular_formulas(site):
    soup = page(site, 4)
    t = text(soup)
    # The displayed maths, as their TeX (see maths_as_tex).
    table = next(m for m in re.findall(r"\\\[(.*?)\\\]", t) if "array" in m)
    rows = [r.split("&") for r in table.split(r"\\") if "&" in r][1:]
    assert [c.strip() for c in rows[0][3:5]] == ["q_{1}", "0"]             # d_1 = q_1
    assert [c.strip() for c in rows[3][3:5]] == ["0", "q_{4}"]             # theta_4 = q_4
    for formula in (r"q_4 + q_6 = \operatorname{atan2}(-r_{21}, r_{31})",
                    r"q_4 - q_6 = \operatorname{atan2}(r_{21}, -r_{31})"):
        assert formula in t, formula
    assert "{}^0R_6 = R_d" in t
    assert "ZYZ arguments == direct arguments: True" in t
