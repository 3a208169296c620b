"""Classical DH: symbolic vs numeric, the exam's Puma 560 frames, and the DH-rule checks."""

import math

import numpy as np
import pytest
import sympy

from solutions import dh, dh_frames
from solutions.transforms import rot_x, rot_z, trans_x, trans_z

PUMA = dh.PUMA560_DIMENSIONS
SHOWN_Q = dh.PUMA560_SHOWN_Q


def puma_numeric() -> dh.DHTable:
    return dh.puma560_exam_table(PUMA["A"], PUMA["B"], PUMA["C"], PUMA["D"], PUMA["E"])


def test_dh_transform_is_the_product_of_elementary_transforms():
    rng = np.random.default_rng(0)
    for alpha, a, d, theta in rng.uniform(-3, 3, size=(20, 4)):
        expected = rot_z(theta) @ trans_z(d) @ trans_x(a) @ rot_x(alpha)
        np.testing.assert_allclose(dh.dh_transform(alpha, a, d, theta), expected, atol=1e-12)


def test_symbolic_and_numeric_forward_kinematics_agree():
    q = sympy.symbols("q1:7")
    A, B, C, D, E = sympy.symbols("A B C D E", positive=True)
    symbolic = dh.forward_kinematics(dh.puma560_exam_table(A, B, C, D, E), q)
    evaluate = sympy.lambdify([q, (A, B, C, D, E)], symbolic, "numpy")
    rng = np.random.default_rng(1)
    for _ in range(10):
        qv = rng.uniform(-np.pi, np.pi, 6)
        lengths = rng.uniform(0.01, 1.0, 5)
        numeric = dh.forward_kinematics(dh.puma560_exam_table(*lengths), qv)
        np.testing.assert_allclose(
            np.array(evaluate(qv, lengths), dtype=float), numeric, atol=1e-12
        )


def test_prismatic_joint_moves_d():
    table = dh.DHTable.from_rows([(0.0, 0.0, 0.5, 0.3, "P")])
    T = dh.forward_kinematics(table, [0.25])
    np.testing.assert_allclose(T, dh.dh_transform(0.0, 0.0, 0.75, 0.3))


def test_puma_frames_in_the_shown_configuration_follow_dh():
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    checks = dh_frames.check_dh_assignment(frames)
    assert [c.link for c in checks] == [1, 2, 3, 4, 5, 6]
    assert all(c.ok for c in checks), [c.message for c in checks if not c.ok]


def test_puma_shown_configuration_is_the_drawn_one():
    # Independent geometry of Figure 2: joint 1 vertical (z0 up), the arm stretched out
    # horizontally along y0, the shoulder offset D sideways along -x0, the forearm raised by E,
    # frames 4 and 5 at the wrist centre, frame 6 a distance C further out.
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    A, B, C, D, E = (PUMA[k] for k in "ABCDE")
    origins = [f[:3, 3] for f in frames]
    np.testing.assert_allclose(origins[1], [0, 0, 0], atol=1e-12)  # O1 = O0
    np.testing.assert_allclose(origins[2], [-D, A, 0], atol=1e-12)
    np.testing.assert_allclose(origins[4], [-D, A + B, E], atol=1e-12)
    np.testing.assert_allclose(origins[5], origins[4], atol=1e-12)
    np.testing.assert_allclose(origins[6], [-D, A + B + C, E], atol=1e-12)
    np.testing.assert_allclose(frames[1][:3, 2], [-1, 0, 0], atol=1e-12)  # joint 2 horizontal


def test_recovered_table_equals_the_exam_table():
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    table, q = dh_frames.dh_parameters_from_frames(frames)
    expected = puma_numeric()
    for got, want in zip(table, expected, strict=True):
        assert got.joint == want.joint
        for name in ("alpha", "a", "d", "theta"):
            assert getattr(got, name) == pytest.approx(getattr(want, name), abs=1e-9), name
    np.testing.assert_allclose(q, SHOWN_Q, atol=1e-9)
    np.testing.assert_allclose(dh.forward_kinematics(table, q), frames[-1], atol=1e-12)


def test_recovery_round_trips_random_tables_with_prismatic_joints():
    rng = np.random.default_rng(2)
    for _ in range(20):
        joints = "".join(rng.choice(["R", "P"], size=4))
        rows = [
            (rng.uniform(-3, 3), rng.uniform(0, 1), rng.uniform(-1, 1), rng.uniform(-3, 3), j)
            for j in joints
        ]
        table = dh.DHTable.from_rows(rows)
        q = rng.uniform(-1, 1, size=4)
        frames = dh.link_frames(table, q)
        recovered, q_rec = dh_frames.dh_parameters_from_frames(frames, joints)
        for i, frame in enumerate(dh.link_frames(recovered, q_rec)):
            np.testing.assert_allclose(frame, frames[i], atol=1e-10)


def test_a_frame_that_breaks_each_rule_is_reported():
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    tilted = list(frames)
    # Turn frame 3 about its own z axis: x3 tilts towards y3, which is parallel to z2.
    tilted[3] = frames[3] @ rot_z(0.2)
    checks = dh_frames.check_dh_assignment(tilted)
    assert not checks[2].x_orthogonal_to_prev_z
    assert "x3 is not orthogonal to z2" in checks[2].message
    with pytest.raises(ValueError, match="link 3: x3 is not orthogonal to z2"):
        dh_frames.dh_parameters_from_frames(tilted)

    shifted = list(frames)
    shifted[2] = frames[2].copy()
    shifted[2][:3, 3] += 0.05 * frames[2][:3, 1]  # O2 slides along y2: x2 misses z1
    checks = dh_frames.check_dh_assignment(shifted)
    assert checks[1].x_orthogonal_to_prev_z and not checks[1].x_meets_prev_z
    assert checks[1].distance == pytest.approx(0.05)
    assert "x2 does not meet z1" in checks[1].message


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: dh.forward_kinematics(puma_numeric(), [0.0] * 5),
            "the DH table has 6 rows but q has 5 joint values",
        ),
        (
            lambda: dh.forward_kinematics(puma_numeric(), [0.0] * 5 + [math.nan]),
            "q6 must be a finite number",
        ),
        (lambda: dh.DHRow(0.0, 1.0, 0.0, 0.0, joint="X"), "joint type must be 'R' or 'P'"),
        (lambda: dh.DHRow(0.0, math.inf, 0.0, 0.0), "a must be a finite number"),
        (lambda: dh.DHTable(()), "at least one row"),
        (lambda: dh.DHTable.from_rows([(0, 1, 0)]), "row 1 must be"),
        (lambda: dh_frames.check_dh_assignment([np.eye(4)]), "at least two frames"),
        (lambda: dh_frames.check_dh_assignment([np.eye(4), 2 * np.eye(4)]),
         "frame 1 is not homogeneous"),
        (
            lambda: dh_frames.check_dh_assignment([np.eye(4), np.diag([1, 1, -1, 1])]),
            "the rotation of frame 1 is not a rotation",
        ),
        (lambda: dh_frames.check_dh_assignment([np.eye(3), np.eye(4)]), r"frame 0 must have shape"),
        (lambda: dh_frames.dh_parameters_from_frames([np.eye(4)] * 3, joints="R"),
         "joints must be 2"),
    ],
)
def test_bad_input_names_the_problem(call, message):
    with pytest.raises(ValueError, match=message):
        call()


# ------------------------------------------------------------------ judging a drawing

PLANTABLE = {  # links where each rule can be broken alone on the Puma (alpha_i != 0 for x rules)
    "z_not_joint_axis": [0, 1, 2, 3, 4, 5],
    "x_not_common_normal": [1, 3, 4, 5],
    "origin_off": [1, 3, 4, 5],
}


def test_rule_vocabulary_is_fixed():
    assert dh_frames.DH_RULES == ("z_not_joint_axis", "x_not_common_normal", "origin_off")
    assert set(dh_frames.PLANT_AMOUNTS) == set(dh_frames.DH_RULES)


@pytest.mark.parametrize("rule", dh_frames.DH_RULES)
@pytest.mark.parametrize("seed", [0, 1])
def test_each_planted_rule_is_found_at_its_link(rule, seed):
    from solutions.puma560 import Puma560

    rng = np.random.default_rng(seed)
    robot = Puma560(*rng.uniform(0.05, 1.0, 5))
    turns = rng.uniform(-math.pi, math.pi, 6) if seed else np.zeros(6)
    frames, axes = robot.frames(turns), robot.joint_axes(turns)
    assert dh_frames.judge_drawing(frames, axes).ok
    for link in PLANTABLE[rule]:
        planted = dh_frames.plant_error(frames, rule, link)
        verdict = dh_frames.judge_drawing(planted, axes)  # the model's axes, not the plant's own
        assert verdict.answer == (link, rule), verdict.message
        assert not verdict.ok and verdict.link == link and verdict.rule == rule
        for i, (T, good) in enumerate(zip(planted, frames, strict=True)):
            R = T[:3, :3]
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)   # still a frame
            assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
            np.testing.assert_allclose(T[3], [0, 0, 0, 1])
            moved = np.linalg.norm(T[:3, 3] - good[:3, 3])
            assert moved <= dh_frames.PLANT_AMOUNTS["origin_off"] + 1e-12     # still on the robot
            if i != link:
                np.testing.assert_array_equal(T, good)                 # one frame spoiled


def test_planted_origin_is_off_by_the_amount_and_the_read_back_refuses():
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    planted = dh_frames.plant_error(frames, "origin_off", 3, amount=0.1)
    check = dh_frames.check_dh_assignment(planted)[2]
    assert check.rule == "origin_off" and check.distance == pytest.approx(0.1, abs=1e-12)
    with pytest.raises(ValueError, match="link 3: x3 does not meet z2"):
        dh_frames.dh_parameters_from_frames(planted)


def test_z_rule_needs_the_axes_and_reports_the_angle():
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    axes = [(f[:3, 3], f[:3, 2]) for f in frames[:-1]]
    planted = dh_frames.plant_error(frames, "z_not_joint_axis", 2, amount=0.25)
    assert dh_frames.judge_drawing(planted).answer == (3, "x_not_common_normal")  # axes unknown
    verdict = dh_frames.judge_drawing(planted, axes)
    assert verdict.frames[2].z_angle == pytest.approx(0.25, abs=1e-12)
    assert verdict.message.startswith("frame 2: z2 is not on the axis of joint 3")
    # a z axis drawn the other way round is still on the joint axis: DH allows either sense
    flipped = list(frames)
    flipped[6] = frames[6] @ rot_x(math.pi)
    flipped[5] = frames[5] @ rot_x(math.pi)
    assert dh_frames.judge_drawing(flipped, axes).frames[5].z_on_axis


@pytest.mark.parametrize(
    ("rule", "link"),
    [("origin_off", 2), ("origin_off", 6), ("x_not_common_normal", 2),
     ("x_not_common_normal", 6)],
)
def test_a_plant_the_checker_would_not_see_as_that_rule_is_refused(rule, link):
    # parallel z axes (links 2 and 6): another common normal is as right as the drawn one
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    with pytest.raises(ValueError, match=f"cannot break {rule} alone at link {link}"):
        dh_frames.plant_error(frames, rule, link)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rule": "x_wrong", "link": 1}, "rule must be one of z_not_joint_axis"),
        ({"rule": "z_not_joint_axis", "link": 6}, "frames 0..5, got 6"),
        ({"rule": "origin_off", "link": 0}, "frames 1..6, got 0"),
    ],
)
def test_bad_plant_requests_name_the_problem(kwargs, message):
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    with pytest.raises(ValueError, match=message):
        dh_frames.plant_error(frames, **kwargs)


def test_bad_joint_axes_are_rejected():
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    with pytest.raises(ValueError, match="7 frames need 6 joint axes, got 2"):
        dh_frames.judge_drawing(frames, [((0, 0, 0), (0, 0, 1))] * 2)
    with pytest.raises(ValueError, match="joint axis 1 must be a non-zero"):
        dh_frames.judge_drawing(frames, [((0, 0, 0), (0, 0, 0))] * 6)


def test_same_link_transform_tells_a_theta_offset_from_other_frames():
    A, B, C, D, E = sympy.symbols("A B C D E", positive=True)
    exam = dh.puma560_exam_table(A, B, C, D, E)
    for row in exam:
        shifted = dh.DHRow(row.alpha, row.a, row.d, row.theta + sympy.pi / 2)
        assert dh_frames.same_link_transform(shifted, row)
        turned = dh.DHRow(row.alpha + 2 * sympy.pi, row.a, row.d, 0)
        assert dh_frames.same_link_transform(turned, row)
    # x3 drawn the other way: frame 3 turns by pi about z3, the row is another link transform
    assert not dh_frames.same_link_transform(dh.DHRow(sympy.pi / 2, -E, 0, sympy.pi), exam[2])
    # ...while row 4 only gains the offset -pi (x4 is measured from the flipped x3)
    assert dh_frames.same_link_transform(dh.DHRow(-sympy.pi / 2, 0, B, -sympy.pi), exam[3])
    # the shoulder offset moved from d2 to d3 spoils both rows
    assert not dh_frames.same_link_transform(dh.DHRow(0, A, 0, 0), exam[1])
    assert not dh_frames.same_link_transform(dh.DHRow(-sympy.pi / 2, E, D, 0), exam[2])
    with pytest.raises(ValueError, match="revolute rows"):
        dh_frames.same_link_transform(dh.DHRow(0, 0, 0, 0, "P"), exam[0])
