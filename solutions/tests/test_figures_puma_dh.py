"""Tests for the Puma 560 scene builders and DH tables of chapter 2."""

import math

import numpy as np
import pytest

from solutions import dh
from solutions.figures import puma_dh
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
        np.testing.assert_allclose(composed(mats, puma_dh.chain_path(i)), lift @ F, atol=2e-3)


def test_every_frame_axis_and_distance_is_drawn():
    paths = {c["path"] for c in commands(puma_dh.puma560_scene())}
    for i in range(7):
        for axis in "xyz":
            assert f"/meshcat/{puma_dh.chain_path(i)}/F/{axis}" in paths
    for letter, link in zip("DAEBC", (1, 2, 3, 3, 5), strict=True):
        assert f"/meshcat/{puma_dh.chain_path(link)}/d/{letter}/label" in paths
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
    assert set(clips) == {f"/meshcat/{puma_dh.joint_path(i)}" for i in range(1, 7)}
    ends = set()
    for i in range(1, 7):
        quat = next(t for t in clips[f"/meshcat/{puma_dh.joint_path(i)}"]["tracks"]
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


def test_dh_check_table_marks_a_broken_rule():
    frames = dh.link_frames(dh.puma560_exam_table(**DIMS), dh.PUMA560_SHOWN_Q)
    frames[4] = frames[4].copy()
    # O4 slides along z4, off the common normal: x4 misses z3 by 5 cm, and O5 stays on z4.
    frames[4][:3, 3] += frames[4][:3, 2] * 0.05
    checks = dh.check_dh_assignment(frames)
    out = puma_dh.dh_check_html(checks)
    assert [c.ok for c in checks] == [True, True, True, False, True, True]
    assert out.count("✘") == 1 and "x4 does not meet z3" in out


def test_dh_table_names_signed_lengths_and_angles():
    table = dh.DHTable.from_rows([(-math.pi / 2, -DIMS["E"], DIMS["D"], 0.0)])
    out = puma_dh.dh_table_html(table, [3 * math.pi / 4], DIMS)
    assert "−E = −0.0203" in out and "D = 0.1500" in out and "3π/4" in out
    with pytest.raises(ValueError, match="1 rows but q has 2"):
        puma_dh.dh_table_html(table, [0.0, 0.0])
