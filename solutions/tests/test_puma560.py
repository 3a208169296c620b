"""The geometric Puma 560 model against the exam's DH table, and the DH checker on it."""

import math

import numpy as np
import pytest

from solutions import dh, dh_frames
from solutions.puma560 import DIMENSIONS, OUT, SIDE, UP, Puma560

SHOWN_Q = np.array(dh.PUMA560_SHOWN_Q)


def random_robot(rng: np.random.Generator) -> Puma560:
    return Puma560(*rng.uniform(0.01, 1.0, 5))


@pytest.mark.parametrize("seed", range(5))
def test_model_frames_equal_the_exam_table_frames_everywhere(seed):
    # Independent derivations: the model turns physical joint axes from the drawn pose; the exam
    # multiplies DH link transforms from the published table and joint values of Figure 2.
    rng = np.random.default_rng(seed)
    for _ in range(20):
        robot = random_robot(rng) if seed else Puma560()
        turns = rng.uniform(-math.pi, math.pi, 6)
        table = dh.puma560_exam_table(robot.A, robot.B, robot.C, robot.D, robot.E)
        expected = dh.link_frames(table, SHOWN_Q + turns)
        for got, want in zip(robot.frames(turns), expected, strict=True):
            np.testing.assert_allclose(got, want, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_model_frames_follow_dh_on_the_model_axes(seed):
    rng = np.random.default_rng(10 + seed)
    for _ in range(20):
        robot = random_robot(rng)
        turns = rng.uniform(-math.pi, math.pi, 6)
        verdict = dh_frames.judge_drawing(robot.frames(turns), robot.joint_axes(turns))
        assert verdict.ok and verdict.answer is None, verdict.message
        assert [f.z_on_axis for f in verdict.frames] == [True] * 6 + [None]


def test_table_and_joint_values_read_back_from_the_drawn_pose_are_the_exam_ones():
    robot = Puma560()
    table, q = dh_frames.dh_parameters_from_frames(robot.frames())
    exam = dh.puma560_exam_table(**DIMENSIONS)
    for got, want in zip(table, exam, strict=True):
        for name in ("alpha", "a", "d"):
            assert getattr(got, name) == pytest.approx(getattr(want, name), abs=1e-12), name
    np.testing.assert_allclose(q, SHOWN_Q, atol=1e-12)


def test_drawn_pose_is_the_figure():
    A, B, C, D, E = (DIMENSIONS[k] for k in "ABCDE")
    F = Puma560().frames()
    np.testing.assert_allclose(F[2][:3, 3], D * SIDE + A * OUT, atol=1e-15)
    np.testing.assert_allclose(F[3][:3, 3], D * SIDE + A * OUT + E * UP, atol=1e-15)
    np.testing.assert_allclose(F[6][:3, 3], D * SIDE + (A + B + C) * OUT + E * UP, atol=1e-15)
    np.testing.assert_allclose(F[3][:3, 0], UP)                 # x3 from elbow to forearm axis
    for T in F:
        np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-15)
        assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)


def test_a_joint_carries_only_the_links_beyond_it():
    robot = Puma560()
    turns = np.zeros(6)
    turns[2] = 0.7                                               # the elbow
    moved, rest = robot.frames(turns), robot.frames()
    for i in range(3):
        np.testing.assert_allclose(moved[i], rest[i], atol=1e-15)
    elbow_point, elbow_axis = robot.joint_axes()[2]
    for i in range(3, 7):
        assert not np.allclose(moved[i], rest[i])
        # distances to the elbow axis are kept: a rotation about it
        r0 = np.linalg.norm(np.cross(rest[i][:3, 3] - elbow_point, elbow_axis))
        r1 = np.linalg.norm(np.cross(moved[i][:3, 3] - elbow_point, elbow_axis))
        assert r1 == pytest.approx(r0, abs=1e-12)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: Puma560(A=0.0), "dimension A must be a positive length"),
        (lambda: Puma560.from_dimensions({"A": 1, "B": 1}), "missing C, D, E"),
        (lambda: Puma560().frames([0.0] * 5), r"turns must have shape \(6,\)"),
    ],
)
def test_bad_input_names_the_problem(call, message):
    with pytest.raises(ValueError, match=message):
        call()
