"""Tests for the serverless meshcat scene recorder and its HTML export."""

import base64
import json
import math
import re

import meshcat.geometry as g
import numpy as np
import pytest
import umsgpack

from solutions import scene


def decoded(vis):
    return [umsgpack.unpackb(b) for b in vis.window.commands()]


def by_path(vis, path, kind):
    hits = [c for c in decoded(vis) if c["path"] == path and c["type"] == kind]
    assert len(hits) == 1, f"expected one {kind} on {path}, got {len(hits)}"
    return hits[0]


def matrix(cmd):
    return np.array(cmd["matrix"], dtype=float).reshape(4, 4).T  # meshcat sends column-major


def test_set_object_replaces_and_clears_properties_like_the_server():
    vis = scene.new_scene()
    vis["a"].set_object(g.Box([1, 1, 1]))
    vis["a"].set_property("visible", False)
    vis["a"].set_object(g.Sphere(0.5))
    cmds = [c for c in decoded(vis) if c["path"] == "/meshcat/a"]
    assert [c["type"] for c in cmds] == ["set_object"]
    assert cmds[0]["object"]["geometries"][0]["type"] == "SphereGeometry"


def test_delete_prunes_subtree_and_root_delete_clears_everything():
    vis = scene.new_scene()
    scene.draw_box(vis["robot/base"], (1, 1, 1))
    scene.draw_box(vis["robot/arm"], (1, 1, 1))
    vis["robot/arm"].delete()
    paths = {c["path"] for c in decoded(vis)}
    assert "/meshcat/robot/base" in paths and "/meshcat/robot/arm" not in paths
    vis["/"].delete()
    assert vis.window.commands() == []


def test_last_property_value_wins():
    vis = scene.new_scene(grid=None)
    vis["/Grid"].set_property("visible", True)
    props = [c for c in decoded(vis) if c["path"] == "/Grid" and c["property"] == "visible"]
    assert [c["value"] for c in props] == [True]


def test_unrecordable_command_is_a_clear_error():
    class Capture:
        def lower(self):
            return {"type": "capture_image", "path": ""}

    with pytest.raises(ValueError, match="capture_image"):
        scene.SceneRecorder().send(Capture())


def test_numbers_are_rounded_and_uuids_shortened():
    vis = scene.new_scene()
    T = np.eye(4)
    T[:3, 3] = (0.123456789, -1e-9, 2.0)
    scene.draw_box(vis["b"], (0.3333333, 1, 1), T)
    obj = by_path(vis, "/meshcat/b", "set_object")["object"]
    assert obj["geometries"][0]["width"] == pytest.approx(0.3333, abs=1e-6)
    assert len(obj["object"]["uuid"]) <= 4
    assert obj["object"]["geometry"] == obj["geometries"][0]["uuid"]
    M = matrix(by_path(vis, "/meshcat/b", "set_transform"))
    np.testing.assert_allclose(M[:3, 3], [0.1235, 0, 2.0], atol=1e-6)


@pytest.mark.parametrize(
    "p0, p1", [((0, 0, 0), (0, 0, 1)), ((1, 2, 3), (0, -1, 3.5)), ((0, 0, 0), (0, -2, 0))]
)
def test_draw_link_spans_the_two_points(p0, p1):
    vis = scene.new_scene()
    scene.draw_link(vis["l"], p0, p1, radius=0.01)
    M = matrix(by_path(vis, "/meshcat/l", "set_transform"))
    height = by_path(vis, "/meshcat/l", "set_object")["object"]["geometries"][0]["height"]
    # A three.js cylinder spans y in [-h/2, h/2]: its end caps must land on p0 and p1.
    ends = [M @ np.array([0, s * height / 2, 0, 1]) for s in (-1, 1)]
    np.testing.assert_allclose(ends[0][:3], p0, atol=1e-3)
    np.testing.assert_allclose(ends[1][:3], p1, atol=1e-3)
    np.testing.assert_allclose(M[:3, :3].T @ M[:3, :3], np.eye(3), atol=1e-3)


def test_draw_frame_colours_and_pose():
    vis = scene.new_scene()
    T = np.array([[0, -1, 0, 0.5], [1, 0, 0, 0], [0, 0, 1, 0.2], [0, 0, 0, 1]], dtype=float)
    scene.draw_frame(vis["f"], T, 0.3, label="1")
    colours = {
        axis: by_path(vis, f"/meshcat/f/{axis}/head", "set_object")["object"]["materials"][0][
            "color"
        ]
        for axis in "xyz"
    }
    assert colours == {"x": scene.RED, "y": scene.GREEN, "z": scene.BLUE}
    np.testing.assert_allclose(matrix(by_path(vis, "/meshcat/f", "set_transform")), T)
    label = by_path(vis, "/meshcat/f/label", "set_object")["object"]
    assert label["object"]["type"] == "Sprite" and label["textures"][0]["text"] == "1"


def test_axis_line_is_centred_on_its_point():
    vis = scene.new_scene()
    scene.draw_axis_line(vis["a"], (1, 1, 1), (0, 0, 5), length=2)
    M = matrix(by_path(vis, "/meshcat/a", "set_transform"))
    np.testing.assert_allclose(M[:3, 3], (1, 1, 1))
    np.testing.assert_allclose(M[:3, 1], (0, 0, 1), atol=1e-4)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda v: scene.draw_frame(v["f"], np.eye(3), 0.2), "4x4"),
        (lambda v: scene.draw_frame(v["f"], np.eye(4), -1), "length"),
        (lambda v: scene.draw_link(v["l"], (0, 0), (1, 1, 1)), "p0"),
        (lambda v: scene.draw_box(v["b"], (1, 1, 1), color="red"), "color"),
        (lambda v: scene.draw_box(v["b"], (1, 1, 1), opacity=0), "opacity"),
        (lambda v: scene.animate(v, [{"x": np.eye(4)}], fps=0), "fps"),
        (lambda v: scene.animate(v, [np.eye(4)]), "mapping"),
        (lambda v: scene.set_camera(v, (1, 1, 1), (1, 1, 1)), "coincide"),
    ],
)
def test_bad_input_names_the_problem(call, message):
    with pytest.raises(ValueError, match=message):
        call(scene.new_scene())


def test_helpers_refuse_a_server_visualizer():
    class Fake:
        window = object()

    with pytest.raises(TypeError, match="new_scene"):
        scene.scene_html(Fake())


def test_animation_comes_last_and_covers_every_frame():
    vis = scene.new_scene()
    scene.draw_box(vis["c"], (0.1, 0.1, 0.1))
    poses = []
    for k in range(5):
        T = np.eye(4)
        T[0, 3] = 0.1 * k
        poses.append({"c": T})
    scene.animate(vis, poses, fps=10, repetitions=3)
    cmds = decoded(vis)
    assert cmds[-1]["type"] == "set_animation"
    assert cmds[-1]["options"] == {"play": True, "repetitions": 3}
    (anim,) = cmds[-1]["animations"]
    assert anim["path"] == "/meshcat/c" and anim["clip"]["fps"] == 10
    tracks = {t["name"]: t for t in anim["clip"]["tracks"]}
    xs = [k["value"][0] for k in tracks[".position"]["keys"]]
    assert xs == pytest.approx([0, 0.1, 0.2, 0.3, 0.4], abs=1e-6)


def test_infinite_repetitions_survive_packing():
    vis = scene.new_scene()
    scene.draw_box(vis["c"], (0.1, 0.1, 0.1))
    scene.animate(vis, [{"c": np.eye(4)}, {"c": np.eye(4)}])
    assert math.isinf(decoded(vis)[-1]["options"]["repetitions"])


def registered(fragment):
    m = re.search(r"\.push\((\{.*?\})\);</script>", fragment)
    assert m, "no scene registration in the fragment"
    return json.loads(m.group(1))


def test_site_fragment_carries_exactly_the_recorded_commands():
    vis = scene.new_scene()
    scene.draw_frame(vis["f"], np.eye(4), 0.2)
    frag = scene.scene_html(vis, height=333, caption="<b>frame</b>")
    data = registered(frag)
    assert [base64.b64decode(c) for c in data["commands"]] == vis.window.commands()
    assert f'id="{data["id"]}"' in frag
    assert "height:333px" in frag and "&lt;b&gt;frame&lt;/b&gt;" in frag
    assert "fetch(" not in frag and "main.min.js" not in frag and "http" not in frag


def test_two_fragments_of_one_scene_get_distinct_ids():
    vis = scene.new_scene()
    assert registered(scene.scene_html(vis))["id"] != registered(scene.scene_html(vis))["id"]


def test_standalone_fragment_inlines_the_viewer_once():
    vis = scene.new_scene()
    frag = scene.scene_html(vis, standalone=True)
    bundle = scene.VIEWER_JS.read_text(encoding="utf-8")
    assert frag.startswith('<figure class="meshcat-scene meshcat-standalone"><iframe srcdoc="')
    assert frag.count("<iframe") == 1 and len(frag) > len(bundle)
    # Inside srcdoc every quote is escaped, so the attribute cannot end early.
    srcdoc = frag.split('srcdoc="', 1)[1].split('" style=', 1)[0]
    assert '"' not in srcdoc and "new MeshCat.Viewer" in srcdoc


def test_every_fragment_names_and_describes_its_scene():
    """The viewer is an image to a screen reader: named by its caption, described by the
    scene's text alternative (issue 12); the ids it points at are in the fragment."""
    vis = scene.new_scene()
    scene.draw_box(vis["a"], (0.1, 0.1, 0.1))
    scene.draw_box(vis["b"], (0.1, 0.1, 0.1))
    frag = scene.scene_html(vis, caption="Two boxes")
    pane = re.search(r'<div class="meshcat-pane"[^>]*>', frag).group(0)
    label = re.search(r'aria-labelledby="([^"]+)"', pane).group(1)
    described = re.search(r'aria-describedby="([^"]+)"', pane).group(1)
    assert 'role="img"' in pane
    assert f'<figcaption id="{label}">Two boxes</figcaption>' in frag
    alt = re.search(rf'<p class="meshcat-alt" id="{described}"[^>]*>([^<]+)</p>', frag).group(1)
    assert alt.startswith("Interactive 3D scene of 2 drawn objects.")
    uncaptioned = scene.scene_html(vis)
    assert 'aria-label="3D scene"' in uncaptioned and "aria-labelledby" not in uncaptioned


def test_standalone_fragment_is_titled_by_its_caption():
    vis = scene.new_scene()
    frag = scene.scene_html(vis, caption="A <b> scene", standalone=True)
    assert frag.split("</iframe>")[0].endswith('title="A &lt;b&gt; scene">')
    srcdoc = frag.split('srcdoc="', 1)[1].split('" style=', 1)[0]
    assert "aria-labelledby" not in srcdoc  # its caption is outside the iframe
    assert "aria-label=&quot;A &amp;lt;b&amp;gt; scene&quot;" in srcdoc


def test_show_picks_site_mode_only_inside_the_book_build(monkeypatch):
    vis = scene.new_scene()
    monkeypatch.setenv(scene.BOOK_ENV, "site")
    assert "<iframe" not in scene.show(vis).data
    monkeypatch.delenv(scene.BOOK_ENV)
    assert "<iframe" in scene.show(vis).data


def puma_like_scene():
    vis = scene.new_scene()
    for i in range(7):
        T = np.eye(4)
        T[:3, 3] = (0.1 * i, 0, 0.3 * i)
        scene.draw_frame(vis[f"frames/{i}"], T, 0.2, label=str(i))
    for i in range(6):
        scene.draw_link(vis[f"links/{i}"], (0.1 * i, 0, 0.3 * i), (0.1 * i + 0.1, 0, 0.3 * i + 0.3))
        scene.draw_axis_line(vis[f"axes/{i}"], (0.1 * i, 0, 0.3 * i), (0, 0, 1))
    return vis


def test_a_seven_frame_robot_scene_stays_under_the_page_budget():
    size = scene.scene_bytes(puma_like_scene())
    assert 10_000 < size < 60_000, size


def test_recording_is_deterministic_apart_from_the_fragment_counter():
    a, b = puma_like_scene(), puma_like_scene()
    assert a.window.commands() == b.window.commands()


# ---------------------------------------------------------------------------- camera

CAMERA = "/Cameras/default/rotated/<object>"


def camera_view(vis):
    """(eye, aim) in the coordinates drawn under ``vis``, from the recorded commands.

    The viewer's orbit controls look at the viewer's origin; the ``/meshcat`` root maps drawn
    coordinates into the viewer's, so the aim is the drawn point the root sends to the origin.
    """
    cmds = decoded(vis)
    assert not [c for c in cmds if c["path"] == "/Cameras/default"], (
        "/Cameras/default must stay at the origin: the controls orbit the origin")
    root = matrix(by_path(vis, "/meshcat", "set_transform"))
    x, z, minus_y = [c for c in cmds if c["path"] == CAMERA and c.get("property") == "position"][
        0]["value"]
    inv = np.linalg.inv(root)
    eye = (inv @ np.array([x, -minus_y, z, 1.0]))[:3]
    aim = (inv @ np.array([0, 0, 0, 1.0]))[:3]
    return eye, aim


@pytest.mark.parametrize(
    "position, target",
    [((1.6, -2.0, 1.3), (0.0, 0.0, 0.4)), ((3, 1, 2), (0.7, 0.4, 0.9)), ((0, -1, 0), (0, 0, 0))],
)
def test_camera_looks_at_its_target_once(position, target):
    vis = scene.new_scene(camera=position, target=target)
    eye, aim = camera_view(vis)
    np.testing.assert_allclose(eye, position, atol=1e-4)
    np.testing.assert_allclose(aim, target, atol=1e-4)
    grid = [c for c in decoded(vis) if c["path"] == "/Grid" and c["property"] == "position"]
    np.testing.assert_allclose(grid[0]["value"], -np.asarray(target, float), atol=1e-4)


def test_set_camera_again_replaces_the_view_instead_of_adding_to_it():
    vis = scene.new_scene(camera=(2, 0, 1), target=(0.5, 0.5, 0.5))
    scene.set_camera(vis, (1, -3, 2), (0.2, 0.1, 0.3))
    eye, aim = camera_view(vis)
    np.testing.assert_allclose(eye, (1, -3, 2), atol=1e-4)
    np.testing.assert_allclose(aim, (0.2, 0.1, 0.3), atol=1e-4)


def _red_centroid(png: bytes) -> tuple[float, float]:
    import io

    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
    red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    assert red.sum() > 50, "the red box at the target is not on the canvas at all"
    ys, xs = np.nonzero(red)
    return xs.mean() / img.shape[1], ys.mean() / img.shape[0]


@pytest.mark.browser
def test_box_at_the_target_is_drawn_at_the_canvas_centre_even_after_orbiting(tmp_path):
    """The real viewer, in headless Chromium: what set_camera aims at is what the reader sees.

    A red box at a target far from the origin (a blue one marks the origin) must land at the
    centre of the canvas, and stay there when the reader drags the view round.
    """
    import concurrent.futures
    import shutil

    from playwright.sync_api import sync_playwright

    target = (0.9, 0.6, 0.7)
    vis = scene.new_scene(camera=(2.4, -1.2, 1.6), target=target, grid=2.0)
    T = np.eye(4)
    T[:3, 3] = target
    scene.draw_box(vis["target"], (0.08, 0.08, 0.08), T, color=0xFF0000)
    scene.draw_box(vis["origin"], (0.08, 0.08, 0.08), color=0x0000FF)
    page_file = tmp_path / "scene.html"
    page_file.write_text("<!DOCTYPE html><html><body style='margin:0'>"
                         + scene.scene_html(vis, height=400, standalone=True) + "</body></html>",
                         encoding="utf-8")
    chromium = shutil.which("chromium")
    assert chromium, "Debian chromium is not installed (apt-get install chromium)"

    def look() -> list[tuple[float, float]]:
        args = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader"]
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=args)
            try:
                page = browser.new_page(viewport={"width": 600, "height": 400})
                page.goto(page_file.as_uri(), wait_until="load")
                canvas = page.frame_locator("iframe").locator("canvas")
                canvas.wait_for(timeout=10_000)
                page.wait_for_timeout(500)
                seen = [_red_centroid(canvas.screenshot())]
                box = canvas.bounding_box()
                x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                page.mouse.move(x, y)
                page.mouse.down()
                page.mouse.move(x + 120, y + 40, steps=8)
                page.mouse.up()
                page.wait_for_timeout(500)
                seen.append(_red_centroid(canvas.screenshot()))
                return seen
            finally:
                browser.close()

    # A thread of its own: playwright's sync API refuses to start inside the event loop of a
    # browser another test (book/tests' session fixture) may already hold in this process.
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool:
        centres = pool.submit(look).result(timeout=120)
    for when, (cx, cy) in zip(("initially", "after orbiting"), centres, strict=True):
        assert abs(cx - 0.5) < 0.03 and abs(cy - 0.5) < 0.03, (
            f"{when} the box at the target is drawn at ({cx:.2f}, {cy:.2f}) of the canvas, "
            "not at its centre")


@pytest.mark.parametrize("seed", range(5))
def test_framing_keeps_every_point_and_its_margin_in_the_field_of_view(seed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-2, 2, (12, 3))
    fov, margin = 40.0, 0.3
    camera, target = scene.framing(points, direction=(2.6, -1.95, 1.4), margin=margin, fov=fov)
    camera, target = np.array(camera), np.array(target)
    axis = (target - camera) / np.linalg.norm(target - camera)
    for p in points:
        to_p = p - camera
        off_axis = np.arccos(np.clip(to_p @ axis / np.linalg.norm(to_p), -1, 1))
        # the point plus its margin (a sphere of that radius) stays inside the cone
        assert off_axis + np.arcsin(margin / np.linalg.norm(to_p)) <= np.radians(fov / 2) + 1e-9
    # and the view is not needlessly far: the farthest point touches the cone's edge
    far = max(np.linalg.norm(points - target, axis=1)) + margin
    assert np.isclose(np.linalg.norm(camera - target), far / np.sin(np.radians(fov / 2)))


def test_framing_refuses_nothing_to_frame():
    with pytest.raises(ValueError, match="at least one finite point"):
        scene.framing([], direction=(1, 0, 0))
    with pytest.raises(ValueError, match="direction is zero"):
        scene.framing([(0, 0, 0)], direction=(0, 0, 0))
