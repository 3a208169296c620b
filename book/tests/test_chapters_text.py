"""The chapters' sentences as the second referee found them (issue 21, item 3), fixed and pinned.

Each test reads the built page (``_build/html``) or the source, asserts that the wrong
sentence is gone and that the new statement is there, and recomputes every number the new
statement prints from the solver package, not from the text.
"""

from __future__ import annotations

import inspect
import math
import re
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

import numpy as np
import pytest
from bs4 import BeautifulSoup

from solutions import cartesian_ik as ck
from solutions import dh, dh_frames, puma560
from solutions import transmission as tr
from solutions.puma560 import Puma560
from solutions.transforms import rot_x, rot_z, trans_x, trans_z

from .conftest import maths_as_tex

CHAPTERS = {1: "01_transmission", 2: "02_puma_dh", 3: "03_workspace_3r", 4: "04_cartesian_ik"}
DIMS = dh.PUMA560_DIMENSIONS
#: Joint 2 of the Puma 560 in Corke's Robotics Toolbox for Python,
#: roboticstoolbox/models/DH/Puma560.py: gear ratio and Coulomb friction at the motor.
CORKE_G2, CORKE_TC2 = 107.815, (0.126, -0.071)


def soup_of(site: Path, name: str) -> BeautifulSoup:
    path = site / "book" / (f"chapters/{name}.html" if name in CHAPTERS.values() else name)
    assert path.is_file(), f"{path} is not built: run the book build"
    # The maths as their TeX, as the chapters write them (the page holds MathML).
    return maths_as_tex(BeautifulSoup(path.read_text(encoding="utf-8"), "html.parser"))


def text(site: Path, number: int | None = None) -> str:
    """The visible text of chapter ``number`` (or of the introduction), whitespace folded."""
    soup = soup_of(site, "intro.html" if number is None else CHAPTERS[number])
    # Sphinx turns straight apostrophes into typographic ones; fold them back.
    return " ".join((soup.find("main") or soup).get_text(" ").split()).replace("\u2019", "'")


def number_after(pattern: str, t: str) -> float:
    m = re.search(pattern, t)
    assert m, f"no match for {pattern!r}"
    return float(m.group(1))


# --------------------------------------------------------------------------- chapter 2
def test_ch2_links_2_and_6_say_which_plant_is_an_error_there(site):
    t = text(site, 2)
    assert "a turned \\(x_i\\) or a slid \\(O_i\\) is no error" not in t
    # The turned x2 misses z1 by A sin(turn): recomputed on the geometric model.
    robot = Puma560.from_dimensions(DIMS)
    frames, axes = robot.frames(), robot.joint_axes()
    turn = dh_frames.PLANT_AMOUNTS["x_not_common_normal"]
    turned = list(frames)
    turned[2] = frames[2] @ rot_z(turn)
    verdict = dh_frames.judge_drawing(turned, axes)
    assert verdict.answer == (2, "origin_off")
    miss = verdict.frames[2].link.distance
    assert miss == pytest.approx(DIMS["A"] * math.sin(turn))
    m = re.search(r"misses \\\(z_1\\\) by \\\(A \\sin\\\) (\d+) ?° = ([\d.]+) m", t)
    assert m, "the A sin 20° sentence is missing"
    printed_deg, printed = int(m.group(1)), float(m.group(2))
    assert printed_deg == round(math.degrees(turn)) and printed == round(miss, 3)
    assert "reports it as origin_off at frame 2" in t
    assert "neither a turned \\(x_6\\) nor a slid \\(O_6\\) is an error" in t
    # ... and both really pass on link 6, and a slid O2 passes on link 2.
    for k, move in ((6, rot_z(turn)), (6, trans_z(0.05)), (2, trans_z(0.05))):
        spoiled = list(frames)
        spoiled[k] = frames[k] @ move
        assert dh_frames.judge_drawing(spoiled, axes).ok


def test_ch2_rule_2_says_it_cannot_fail_between_parallel_axes(site):
    t = text(site, 2)
    assert "so that, being orthogonal to \\(z_i\\) too, it points along their common normal" \
        not in t
    assert "the rule cannot be broken there, and a turned \\(x_i\\) shows up under rule 3" in t


def test_ch2_and_plant_error_name_the_first_frame_that_breaks_a_rule(site):
    t = text(site, 2)
    doc = inspect.getdoc(dh_frames.plant_error)
    for where in (t, doc, dh_frames.__doc__):
        assert "exactly one rule" not in " ".join(where.split())
    assert "the first frame that breaks a rule" in t
    assert "first frame that breaks a rule" in " ".join(doc.split())
    assert "frame ``link + 1`` too" in " ".join(doc.split())      # and the why
    # The chapter's count, recomputed: the same 40 random poses, every joint.
    robot = Puma560.from_dimensions(DIMS)
    total = also_next = 0
    for q in np.random.default_rng(21).uniform(-math.pi, math.pi, size=(40, 6)):
        F, axes = robot.frames(q), robot.joint_axes(q)
        for k in range(6):
            verdict = dh_frames.judge_drawing(dh_frames.plant_error(F, "z_not_joint_axis", k),
                                              axes)
            assert verdict.answer == (k, "z_not_joint_axis")
            total += 1
            also_next += not verdict.frames[k + 1].ok
    m = re.search(r"of (\d+) z axes turned off their joint axes on random poses of the "
                  r"model, (\d+) also broke a rule at frame", t)
    assert m and (int(m.group(1)), int(m.group(2))) == (total, also_next)
    assert also_next > total / 2                                 # "usually"


def test_ch2_rule_1_is_no_condition_of_the_four_parameter_form(site):
    t = text(site, 2)
    assert "It can only describe the pose of frame" not in t
    assert "Rule 1 is of another kind: the four-parameter form does not need it" in t
    # True: z1 off joint 2's axis breaks rule 1 only, and the table still reads back.
    two_r = dh.DHTable.from_rows([(0.3, 1.0, 0, 0), (0, 1.0, 0, 0)])   # z1 tilted by 0.3
    frames = dh.link_frames(two_r, [0.2, -0.4])
    axes = [(frames[0][:3, 3], (0, 0, 1)), (frames[1][:3, 3], (0, 0, 1))]
    assert dh_frames.judge_drawing(frames, axes).answer == (1, "z_not_joint_axis")
    assert all(c.ok for c in dh_frames.check_dh_assignment(frames))
    table, _ = dh_frames.dh_parameters_from_frames(frames)
    assert table[0].alpha == pytest.approx(0.3)


def test_ch2_states_the_signed_a_convention_and_compares_craig(site):
    t = text(site, 2)
    assert "keeps it a DH frame (the checker passes it)" not in t
    assert "keeps it a DH frame in this book's convention, where \\(a_i\\) is signed" in t
    assert "with its sign" in t and "Siciliano" in t and "a_i \\ge 0" in t
    # The flipped x3 passes the checker and reads back with a negative a3 = -E.
    robot = Puma560.from_dimensions(DIMS)
    frames = robot.frames()
    flipped = list(frames)
    flipped[3] = frames[3] @ rot_z(math.pi)
    assert dh_frames.judge_drawing(flipped, robot.joint_axes()).ok
    table, _ = dh_frames.dh_parameters_from_frames(flipped)
    assert table[2].a == pytest.approx(-DIMS["E"])
    intro = text(site)
    assert "carries a sign" in intro and "Craig" in intro and "Siciliano" in intro


def test_ch2_says_the_geometric_model_is_a_reconstruction(site):
    t = text(site, 2)
    assert "each frame is placed where the figure puts it" not in t
    assert "this model is a reconstruction of it, not a copy" in t
    assert "is a\nreconstruction of it" in puma560.__doc__


def _modified_end(q: np.ndarray) -> np.ndarray:
    """0T6 through the modified (Craig) rows built from the exam's classical table."""
    table = dh.puma560_exam_table(**DIMS)
    T, prev = np.eye(4), (0.0, 0.0)
    for row, qi in zip(table, q, strict=True):
        T = T @ rot_x(prev[0]) @ trans_x(prev[1]) @ rot_z(row.theta + qi) @ trans_z(row.d)
        prev = (row.alpha, row.a)
    return T @ trans_x(prev[1]) @ rot_x(prev[0])


def test_ch2_classical_and_modified_side_by_side(site):
    t = text(site, 2)
    assert "Classical and modified DH, side by side" in t and "§3.7" in t
    printed = number_after(r"largest \|0T6 modified - 0T6 classical\| = ([\d.e+-]+)", t)
    assert printed < 1e-12
    table = dh.puma560_exam_table(**DIMS)
    for q in np.random.default_rng(3).uniform(-math.pi, math.pi, size=(20, 6)):
        assert np.allclose(_modified_end(q), dh.forward_kinematics(table, q), atol=1e-12)
    # The modified table of the page: row 2 carries the twist of classical row 1, d2 = D.
    soup = soup_of(site, CHAPTERS[2])
    table = next(t for t in soup.select("table") if "modified (Craig)" in t.get_text())
    rows = [[td.get_text(strip=True) for td in tr.find_all("td")]
            for tr in table.select("tbody tr")]
    assert rows[1][5:] == ["−π/2", "0", "D", "q2"], rows[1]
    assert rows[3][5:] == ["−π/2", "E", "B", "q4"], rows[3]


def test_ch2_product_of_exponentials_and_why_no_frame_rules(site):
    t = text(site, 2)
    assert "The product of exponentials" in t and "Lynch and Park" in t
    assert number_after(r"largest \|PoE - DH\| = ([\d.e+-]+)", t) < 1e-12
    assert "needs no link frames at all" in t
    # The model's frames are a product of exponentials equal to the DH chain.
    robot = Puma560.from_dimensions(DIMS)
    table = dh.puma560_exam_table(**DIMS)
    for turns in np.random.default_rng(5).uniform(-math.pi, math.pi, size=(10, 6)):
        q = np.array(dh.PUMA560_SHOWN_Q) + turns
        assert np.allclose(robot.frames(turns)[6], dh.forward_kinematics(table, q), atol=1e-12)


# --------------------------------------------------------------------------- chapter 4
def test_ch4_names_the_determinant_with_its_sign(site):
    t = text(site, 4)
    assert "is the determinant of the wrist's Jacobian" not in t
    assert "the determinant is \\(-s_5\\)" in t
    assert "z_5] = - \\sin{\\left(q_{5} \\right)}" in t                 # the executed check
    for q in np.random.default_rng(9).uniform(-math.pi, math.pi, size=(10, 6)):
        assert ck.wrist_jacobian_det(q) == pytest.approx(-math.sin(q[4]), abs=1e-12)


@pytest.mark.parametrize("number", sorted(CHAPTERS))
def test_check_your_understanding_asks_each_question_once(number, site):
    soup = soup_of(site, CHAPTERS[number])
    quiz = next(s for s in soup.find_all("section")
                if (h := s.find(re.compile("^h[1-6]$")))
                and h.get_text(" ", strip=True).rstrip("#").strip() == "Check your understanding")
    whole = " ".join(quiz.get_text(" ").split())
    questions = quiz.find("ol").find_all("li", recursive=False)
    for q in questions:
        for d in q.select("details"):
            d.extract()
        opening = " ".join(q.get_text(" ").split())[:40]
        assert whole.count(opening) == 1, f"asked twice: {opening!r}"


def test_ch4_pieper_and_z0_is_the_drawings_choice(site):
    t = text(site, 4)
    assert "Pieper's condition" in t and "1968" in t
    assert "(\\(z_0\\) is vertical)" not in t
    assert "Which way is up is the drawing's choice, not the table's" in t


# --------------------------------------------------------------------------- chapter 1
def test_ch1_rounding_twice_without_the_unseen_transcription(site):
    t = text(site, 1)
    assert "transcription" not in t
    exact = tr.max_link_acceleration(tr.EXAM["tau_m"], tr.EXAM["J_m"],
                                     tr.reduction_ratio(tr.EXAM["n_bg"], tr.EXAM["r_in"],
                                                        tr.EXAM["r_out"]))
    twice = Decimal(f"{exact:.5f}").quantize(Decimal("0.0001"), rounding=ROUND_HALF_UP)
    assert float(twice) != round(exact, 4)                            # the trap is real
    sentence = (f"The exact value is {exact:.6f} rad/s², which is {exact:.4f} at four "
                f"decimals. Rounded first to five decimals, {exact:.5f} , and then, half up, "
                f"to four, it becomes {float(twice):.4f} : one unit off")
    assert sentence in t


def test_ch1_ideal_gears_against_friction_and_the_real_ratio(site):
    t = text(site, 1)
    assert "Ideal gears and the real Puma" in t
    assert "roboticstoolbox/models/DH/Puma560.py" in t
    n_r = tr.reduction_ratio(tr.EXAM["n_bg"], tr.EXAM["r_in"], tr.EXAM["r_out"])
    assert f"a gear ratio of {CORKE_G2:.3f} , {100 * (CORKE_G2 / n_r - 1):.2f} % above" in t
    tc = max(abs(v) for v in CORKE_TC2)
    ideal = tr.max_link_acceleration(tr.EXAM["tau_m"], tr.EXAM["J_m"], n_r)
    real = tr.max_link_acceleration(tr.EXAM["tau_m"] - tc, tr.EXAM["J_m"], n_r)
    assert f"drops from {ideal:.2f} to {real:.2f} rad/s²" in t


# --------------------------------------------------------------------------- introduction
def test_intro_does_not_promise_that_copying_always_fails(site):
    t = text(site)
    assert "Copying a neighbour's numbers gives a wrong answer" not in t
    assert "a neighbour's values answer a neighbour's questions, not yours" in t
