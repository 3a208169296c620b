"""The checks: tolerances, DH tables by meaning, solution sets modulo 2*pi, exact part losses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autograder import checks, notebooks, registry
from autograder.checks.expressions import BadExpression, evaluate
from autograder.protocol import Variant
from autograder.stress import run_in_process
from autograder.variants import exam_variant, make_variant

from .fixtures.samples import WRONG, WRONG_LOSS, fill, honest, wrong_source


def _grade(variant, exported, errors=None, *, rng):
    """The parts' results; ``rng`` (the test's own, from TEST_SEED) draws the plan's probes."""
    plan = checks.plan(variant, rng)
    return {r.grade_id: r for r in checks.grade(variant, exported, errors or {}, plan.private)}


@pytest.mark.parametrize("values", [(107.38, 2.3061, 6.9845), (107.4153, 2.3076, 6.9823)])
def test_transmission_accepts_the_exams_rounding(values, rng):
    got = _grade(exam_variant("transmission"), dict(zip(
        ["n_r", "J_2", "ddtheta_2_max"], values, strict=True)), rng=rng)
    assert [r.points for r in got.values()] == [2.0, 2.0, 2.0]


def test_transmission_wrong_and_follow_through(rng):
    got = _grade(exam_variant("transmission"), {"n_r": 98.7, "J_2": 2e-4 * 98.7**2,
                                                "ddtheta_2_max": 0.3 / (2 * 2e-4 * 98.7)},
                 rng=rng)
    assert got["test_n_r"].points == 0 and "expected 107.42" in got["test_n_r"].message
    assert got["test_J_2"].points == 2 and "follow-through" in got["test_J_2"].message
    assert got["test_ddtheta_2_max"].points == 2
    got = _grade(exam_variant("transmission"), {"n_r": 107.4, "J_2": "2.3"},
                 {"ddtheta_2_max": "NameError: name 'ddtheta_2_max' is not defined"}, rng=rng)
    assert got["test_J_2"].points == 0 and "should be a number" in got["test_J_2"].message
    assert "NameError" in got["test_ddtheta_2_max"].message


REFERENCE_DH = [["-pi/2", "0", "0", "q1"], ["0", "A", "D", "q2"], ["-pi/2", "E", "0", "q3"],
                ["-pi/2", "0", "B", "q4"], ["pi/2", "0", "0", "q5"], ["0", "0", "C", "q6"]]


def test_dh_by_meaning_not_by_string(rng):
    v = exam_variant("puma_dh")
    same = [["3*pi/2", "0", "0.0", "q1 + 0"], ["0", "A", "D", "q2 + 2*pi"],
            ["-pi/2", "E", "0", "q3"], ["-pi/2", "0", "B", "q4 - 2*pi"],
            ["pi/2", "0", "0", "q5"], ["2*pi", "0", "C", "q6"]]
    got = _grade(v, {"dh": same, "q": v.params["q_shown"]}, rng=rng)
    assert got["test_dh"].points == 3.0 and got["test_q"].points == 1.5
    wrong = [row[:] for row in REFERENCE_DH]
    wrong[2][1], wrong[3][2] = "-E", "A"  # two wrong rows: 1.0 point lost, exactly
    got = _grade(v, {"dh": wrong, "q": v.params["q_shown"]}, rng=rng)
    assert got["test_dh"].points == 2.0
    assert "row 3" in got["test_dh"].message and "row 4" in got["test_dh"].message


def test_dh_offsets_move_q_and_bad_entries_are_safe(rng):
    v = exam_variant("puma_dh")
    shifted = [row[:] for row in REFERENCE_DH]
    shifted[1][3] = "q2 - pi/2"  # the same frames, if q2 is pi/2 larger
    q = list(v.params["q_shown"])
    q[1] += math.pi / 2
    got = _grade(v, {"dh": shifted, "q": q}, rng=rng)
    assert got["test_dh"].points == 3.0 and got["test_q"].points == 1.5
    got = _grade(v, {"dh": REFERENCE_DH, "q": q}, rng=rng)
    assert got["test_q"].points == 1.25 and "q2" in got["test_q"].message
    evil = [row[:] for row in REFERENCE_DH]
    evil[0][0] = "__import__('os').system('true')"
    assert _grade(v, {"dh": evil, "q": q}, rng=rng)["test_dh"].points == 2.5
    with pytest.raises(BadExpression):
        evaluate("9**9**9", {"pi": math.pi})


def test_ik_sets_modulo_two_pi_any_order(rng):
    same_set = registry.get("cartesian_ik").checks_module.same_set

    a = [[1, 2, 3, math.pi, 3 * math.pi / 4, math.pi / 4], [1, 2, 3, 0, -3 * math.pi / 4, 0.5]]
    b = [[1, 2, 3, 0, 5 * math.pi / 4, 0.5 + 2 * math.pi], [1, 2, 3, -math.pi, 3 * math.pi / 4,
                                                           math.pi / 4]]
    assert same_set(b, a, 1e-9)
    assert not same_set(b[:1], a, 1e-9) and not same_set(b + b[:1], a, 1e-9)
    v = exam_variant("cartesian_ik")
    sols = v.answers["solutions"]
    typed = [[round(x, 4) for x in s] for s in reversed(sols)]
    got = _grade(v, {"solutions": typed}, rng=rng)
    assert got["test_solutions"].points == 4.0
    got = _grade(v, {"solutions": typed + [[0, 0, 0, 0, 0, 0]]}, rng=rng)
    assert got["test_solutions"].points == 3.0


@pytest.mark.parametrize("assignment", registry.names())
def test_a_wrong_answer_loses_exactly_its_parts_points(assignment, rng):
    """Honest answers earn full marks; one wrong answer loses exactly that part, on 5 variants."""
    source = notebooks.read(registry.get(assignment).source)
    cell, _, part = WRONG[assignment]
    for i in range(5):
        v = make_variant("wrong-test", assignment, f"s{i}")
        template = notebooks.personalize(source, v, extras=False)
        right = honest(assignment, v)
        wrong = {**right, cell: wrong_source(assignment, v)}
        for answers, lost in ((right, 0.0), (wrong, WRONG_LOSS[assignment])):
            nb = notebooks.rebuild(template, notebooks.answer_sources(fill(template, answers),
                                                                      template))
            plan = checks.plan(v, rng)
            exported, errors, cell_errors = run_in_process(notebooks.for_execution(nb),
                                                           plan.exports)
            assert not cell_errors
            results = checks.grade(v, exported, errors, plan.private)
            for r in results:
                expected = r.max_points - (lost if r.grade_id == part else 0.0)
                assert r.points == expected, (v.params, r)


def _puma_variants(planted: bool, count: int = 3) -> list[Variant]:
    found = []
    for i in range(200):
        v = make_variant("verdict-test", "puma_dh", f"s{i}")
        if (not v.answers["dh_ok"]) is planted:
            found.append(v)
        if len(found) == count:
            return found
    raise AssertionError("the draw gives too few drawings of this kind")


@pytest.mark.parametrize("planted", [False, True], ids=["correct drawing", "planted error"])
def test_an_honest_verdict_earns_its_points_on_both_kinds_of_drawing(planted, rng):
    for v in _puma_variants(planted):
        error = v.answers["dh_error"]
        honest_verdict = {"dh_ok": not planted, "dh_error": error}
        assert _grade(v, honest_verdict, rng=rng)["test_verdict"].points == 1.5
        assert _grade(v, {"dh_ok": planted, "dh_error": None}, rng=rng)[
            "test_verdict"].points == 0.0
        if planted:  # the right verdict with a wrong frame or a wrong rule earns nothing
            other_rule = next(r for r in ("z_not_joint_axis", "x_not_common_normal",
                                          "origin_off") if r != error[1])
            for named in ([error[0] + 1, error[1]], [error[0], other_rule]):
                got = _grade(v, {"dh_ok": False, "dh_error": named}, rng=rng)["test_verdict"]
                assert got.points == 0.0 and repr(error[1]) in got.message


def test_a_planted_drawing_is_a_plausible_puma_drawing():
    """Only the named rule is broken: every frame orthonormal and on the robot (within the
    planted amount of the correct frame), and only one frame differs from the correct one."""
    from solutions import dh_frames

    module = registry.get("puma_dh").module
    for v in _puma_variants(True, count=8):
        shown = [np.asarray(T) for T in v.params["frames_shown"]]
        q = v.params["q_shown"]
        # the drawing's own correct frames (its choices), of which one was spoiled
        correct = module.choices.drawn_frames(q, module.choices.choices_of(shown, q))
        moved = [i for i, (a, b) in enumerate(zip(shown, correct, strict=True))
                 if not np.allclose(a, b, atol=1e-8)]
        assert moved == [v.answers["dh_error"][0]]
        for T in shown:
            assert np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-8)
            assert np.isclose(np.linalg.det(T[:3, :3]), 1.0)
        i = moved[0]
        assert np.linalg.norm(shown[i][:3, 3] - correct[i][:3, 3]) <= max(
            dh_frames.PLANT_AMOUNTS["origin_off"], 1e-9) + 1e-9
        axes = module.drawing.joint_axes(v.params["q_shown"])
        assert dh_frames.judge_drawing(correct, axes).ok


# Exercise checks the issue found unguarded (issue 19). They would live in the exercise
# folders (exercises/<name>/tests/), but pytest's testpaths do not reach there: like the
# exercise tests above, they are here.
def _workspace_variant(lengths: list[float]) -> Variant:
    module = registry.get("workspace_3r").module
    return Variant("workspace_3r", "edge-test", module.VERSION, {"l": lengths},
                   module.key({"l": lengths}))


@pytest.mark.parametrize("lengths", [[1.0, 0.4, 0.3], [0.5, 0.4, 0.3]], ids=["hole", "disc"])
def test_reachable_earns_a_share_per_boundary_ring(lengths, rng):
    """``reachable`` is judged ring by ring: all right near the outer boundary and wrong near
    the inner one (on every point, or on one) earns the outer ring's half, never all or
    nothing."""
    v = _workspace_variant(lengths)
    private = checks.plan(v, rng).private
    expected, n = private["expected"], private["n_outer"]
    outer, inner = expected[:n], expected[n:]
    assert set(outer) == {True, False}  # both sides of the outer ring

    def points(got: list[bool]) -> float:
        results = checks.grade(v, {**v.answers, "reachable": got}, {}, private)
        return next(r for r in results if r.grade_id == "test_reachable").points

    def one_wrong(ring: list[bool]) -> list[bool]:
        i = int(rng.integers(len(ring)))
        return ring[:i] + [not ring[i]] + ring[i + 1:]

    assert points(outer + inner) == 2.0
    assert points(outer + [not e for e in inner]) == 1.0
    if v.answers["hole"]:  # "r <= R_out": the hole forgotten, right up to the outer circle
        assert points(outer + [True] * len(inner)) == 1.0
    assert points(outer + one_wrong(inner)) == 1.0
    assert points(one_wrong(outer) + inner) == 1.0
    assert points(one_wrong(outer) + one_wrong(inner)) == 0.0
    assert points([not e for e in expected]) == 0.0


def _honest_ik():
    """The HONEST sample's ``ik``, run here (it needs only numpy and math)."""
    scope = {"np": np}
    exec(honest("cartesian_ik")["answer_ik"], scope)  # noqa: S102 - our own sample answer
    return scope["ik"]


def test_an_empty_solution_list_at_a_singular_pose_earns_nothing(rng):
    v = exam_variant("cartesian_ik")
    private = checks.plan(v, rng).private
    ik = _honest_ik()
    right = [[[float(x) for x in s] for s in ik(c["p"], c["R"], c["d_tcp"])]
             for c in private["singular"]]
    assert len(right) == 2 and all(right)

    def points(got: list) -> float:
        results = checks.grade(v, {**v.answers, "ik_singular": got}, {}, private)
        return next(r for r in results if r.grade_id == "test_ik_singular").points

    assert points(right) == 3.0
    assert points([right[0], []]) == 1.5  # "no solution" at q5 = pi: that pose is wrong
    assert points([[], right[1]]) == 1.5
    assert points([[], []]) == 0.0


@pytest.mark.parametrize("theta", ["2*q2", "-q2", "0", "q2*q2", "q2 + q2/2"])
def test_a_dh_theta_that_is_not_q_plus_a_constant_is_wrong(theta, rng):
    """Any theta entry gives the reference transform *at the angle it produces*; only its
    being q_i plus a constant makes it the same joint (``q2 - pi/2`` is, ``2*q2`` is not)."""
    v = exam_variant("puma_dh")
    private = checks.plan(v, rng).private
    check_row = registry.get("puma_dh").checks_module.check_row
    assert check_row(2, ["0", "A", "D", "q2 - pi/2"], REFERENCE_DH[1], private) is None
    assert check_row(2, ["0", "A", "D", theta], REFERENCE_DH[1], private) == \
        "theta must be q2 plus a constant"
    table = [row[:] for row in REFERENCE_DH]
    table[1][3] = theta
    got = _grade(v, {"dh": table, "q": v.params["q_shown"]}, rng=rng)["test_dh"]
    # -q2 is named as a joint turning the wrong way, q2*q2 and 2*q2 as not q2 plus a constant
    assert got.points == 2.5 and "row 2 is wrong: theta" in got.message
    assert "q2 plus a constant" in got.message and "q2 plus a constant" in got.hint


def test_a_failing_check_is_told_in_the_hint_with_its_numbers_hidden():
    """A check that raises costs its part only; the hint says so, without the error's numbers
    (a failing check's error may carry a value of the key)."""
    from autograder.checks.run import run_checks
    from autograder.protocol import Answers, Verdict, check

    @check("test_x", points=1.0, title="x")
    def broken(answers):
        raise ValueError(f"expected {answers.key['x']!r}")

    @check("test_y", points=1.0, title="y")
    def fine(answers):
        return Verdict(1.0, "y: right.")

    v = Variant("a", "s", 1, {}, {"x": 3.25})
    x, y = run_checks([broken, fine], Answers(v, {}, {}, {}))
    assert "expected 3.25" in x.message and "3.25" not in x.hint
    assert x.hint == "x: the grader's check failed (ValueError: expected #); tell your instructor."
    assert y.points == 1.0 and not y.hint
