"""Tests for the Puma 560 scene builders of chapter 2."""

import math

import numpy as np
import pytest

from solutions import dh, dh_frames
from solutions.figures import puma_dh
from solutions.figures.dh_chain import chain_path, joint_path
from solutions.scene import scene_bytes
from solutions.tests.recorded import commands, composed, transforms

DIMS = dh.PUMA560_DIMENSIONS


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_link_nodes_sit_at_the_dh_frames(seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-math.pi, math.pi, 6)
    dims = {k: v * rng.uniform(0.5, 2.0) for k, v in DIMS.items()}
    vis = puma_dh.puma560_scene(q, dims, pedestal=0.5)
    mats = transforms(vis)
    frames = dh.link_frames(dh.puma560_exam_table(*(dims[k] for k in "ABCDE")), q)
    lift = np.eye(4)
    lift[2, 3] = 0.5
    for i, F in enumerate(frames):
        # Float32 packing and 4-decimal rounding: 1e-3 is far below what matters on screen.
        np.testing.assert_allclose(composed(mats, chain_path(i, puma_dh.ROOT)), lift @ F, atol=2e-3)


def test_every_frame_axis_and_distance_is_drawn():
    paths = {c["path"] for c in commands(puma_dh.puma560_scene())}
    for i in range(7):
        for axis in "xyz":
            assert f"/meshcat/{chain_path(i, puma_dh.ROOT)}/F/{axis}" in paths
    for letter, link in zip("DAEBC", (1, 2, 3, 3, 5), strict=True):
        assert f"/meshcat/{chain_path(link, puma_dh.ROOT)}/d/{letter}/label" in paths
    bare = {c["path"] for c in commands(puma_dh.puma560_scene(frames=False, labels=False))}
    assert not any("/F/" in p or "/d/" in p for p in bare)


def test_scenes_fit_the_page_budget():
    assert scene_bytes(puma_dh.puma560_scene()) < 60_000
    assert scene_bytes(puma_dh.puma560_joint_sweep()) < 60_000


def test_sweep_moves_one_joint_at_a_time_over_one_common_loop():
    amp = 0.5
    q = dh.PUMA560_SHOWN_Q
    vis = puma_dh.puma560_joint_sweep(q, amplitude=amp, frames=False, labels=False)
    anim = commands(vis)[-1]
    assert anim["type"] == "set_animation"
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert set(clips) == {f"/meshcat/{joint_path(i, puma_dh.ROOT)}" for i in range(1, 7)}
    ends = set()
    for i in range(1, 7):
        quat = next(t for t in clips[f"/meshcat/{joint_path(i, puma_dh.ROOT)}"]["tracks"]
                    if t["name"] == ".quaternion")
        keys = {k["time"]: np.array(k["value"]) for k in quat["keys"]}
        ends.add(max(keys))
        # Quaternion (x, y, z, w) of a rotation about z: the angle is 2 atan2(z, w).
        angle = {t: 2 * math.atan2(v[2], v[3]) for t, v in keys.items()}
        start = 4 * (i - 1)
        assert angle[start + 1] == pytest.approx(q[i - 1] + amp, abs=1e-3) or \
            angle[start + 1] == pytest.approx(q[i - 1] + amp - 2 * math.pi, abs=1e-3)
        for t, a in angle.items():  # at rest outside its own turn
            if not start <= t <= start + 4:
                assert math.cos(a - q[i - 1]) == pytest.approx(1.0, abs=1e-6)
    assert ends == {24}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"q": (0.0,) * 5}, "6 joint values"),
        ({"dimensions": {"A": 1, "B": 1, "C": 1, "D": 1}}, "missing E"),
        ({"dimensions": {**DIMS, "B": -0.1}}, "dimension B must be a positive length"),
        ({"pedestal": 0.0}, "pedestal must be a positive"),
    ],
)
def test_bad_input_names_the_problem(kwargs, message):
    with pytest.raises(ValueError, match=message):
        puma_dh.puma560_scene(**kwargs)


def test_bad_amplitude_is_rejected():
    with pytest.raises(ValueError, match="amplitude"):
        puma_dh.puma560_joint_sweep(amplitude=2.0)


def test_drawn_frames_are_drawn_where_they_are_given():
    from solutions.puma560 import Puma560

    robot = Puma560()
    turns = np.array([0.3, -0.2, 0.5, 1.0, 0.7, -0.4])
    q = np.add(dh.PUMA560_SHOWN_Q, turns)
    planted = dh_frames.plant_error(robot.frames(turns), "origin_off", 3, amount=0.1)
    mats = transforms(puma_dh.puma560_scene(q, drawn_frames=planted, pedestal=0.5))
    lift = np.eye(4)
    lift[2, 3] = 0.5
    for i, T in enumerate(planted):
        frame_node = chain_path(i, puma_dh.ROOT) + "/F"
        np.testing.assert_allclose(composed(mats, frame_node), lift @ T, atol=2e-3)
    # the model's own frames are the link frames: drawn at the link nodes themselves
    same = transforms(puma_dh.puma560_scene(q, drawn_frames=robot.frames(turns)))
    for i in range(7):
        np.testing.assert_allclose(same[f"/meshcat/{chain_path(i, puma_dh.ROOT)}/F"], np.eye(4),
                                   atol=1e-4)
    with pytest.raises(ValueError, match="drawn_frames must be 7"):
        puma_dh.puma560_scene(drawn_frames=planted[:6])
