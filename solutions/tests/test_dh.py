"""Classical DH: symbolic vs numeric, the exam's Puma 560 frames, and the DH-rule checks."""

import math

import numpy as np
import pytest
import sympy

from solutions import dh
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
    checks = dh.check_dh_assignment(frames)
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
    table, q = dh.dh_parameters_from_frames(frames)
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
        recovered, q_rec = dh.dh_parameters_from_frames(frames, joints)
        for i, frame in enumerate(dh.link_frames(recovered, q_rec)):
            np.testing.assert_allclose(frame, frames[i], atol=1e-10)


def test_a_frame_that_breaks_each_rule_is_reported():
    frames = dh.link_frames(puma_numeric(), SHOWN_Q)
    tilted = list(frames)
    # Turn frame 3 about its own z axis: x3 tilts towards y3, which is parallel to z2.
    tilted[3] = frames[3] @ rot_z(0.2)
    checks = dh.check_dh_assignment(tilted)
    assert not checks[2].x_orthogonal_to_prev_z
    assert "x3 is not orthogonal to z2" in checks[2].message
    with pytest.raises(ValueError, match="link 3: x3 is not orthogonal to z2"):
        dh.dh_parameters_from_frames(tilted)

    shifted = list(frames)
    shifted[2] = frames[2].copy()
    shifted[2][:3, 3] += 0.05 * frames[2][:3, 1]  # O2 slides along y2: x2 misses z1
    checks = dh.check_dh_assignment(shifted)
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
        (lambda: dh.check_dh_assignment([np.eye(4)]), "at least two frames"),
        (lambda: dh.check_dh_assignment([np.eye(4), 2 * np.eye(4)]), "frame 1 is not homogeneous"),
        (
            lambda: dh.check_dh_assignment([np.eye(4), np.diag([1, 1, -1, 1])]),
            "the rotation of frame 1 is not a rotation",
        ),
        (lambda: dh.check_dh_assignment([np.eye(3), np.eye(4)]), r"frame 0 must have shape"),
        (lambda: dh.dh_parameters_from_frames([np.eye(4)] * 3, joints="R"), "joints must be 2"),
    ],
)
def test_bad_input_names_the_problem(call, message):
    with pytest.raises(ValueError, match=message):
        call()
