"""Serverless meshcat scenes for the static site and for notebooks.

meshcat 0.3.2 normally starts a ZMQ server and asks it for the scene; a dead server makes that
call hang. Here a :class:`SceneRecorder` stands in for the server: ``meshcat.Visualizer(window=
SceneRecorder())`` records every command into meshcat's own ``SceneTree`` exactly as
``meshcat/servers/zmqserver.py`` (``handle_zmq``) does, and exports the tree as the msgpack blobs
the browser viewer accepts (``viewer.handle_command_bytearray``).

:func:`scene_html` turns a scene into a small HTML fragment for the site: a ``<div>`` plus an
inline ``<script>`` that registers base64-encoded commands with the site-wide loader
``book/_static/meshcat-scenes.js`` (no fetch, so ``file://`` works). ``standalone=True`` instead
inlines the 853 KB viewer bundle into an iframe, for notebooks opened in Jupyter.

Drawing helpers (:func:`draw_frame`, :func:`draw_link`, ...) take a visualizer already indexed at
the path they draw into, e.g. ``vis["robot/link1"]``, so a drawing can later be moved as a whole
with ``set_transform`` or by :func:`animate`.

Example
-------
>>> import numpy as np
>>> vis = new_scene()
>>> draw_frame(vis["frames/0"], np.eye(4), 0.3, label="0")
>>> draw_link(vis["links/1"], (0, 0, 0), (0, 0, 0.5), radius=0.03)
>>> html = scene_html(vis, caption="Base frame")
>>> html.count("<script>"), "atob" in html, "fetch(" in html
(1, False, False)
>>> scene_bytes(vis) < 60_000
True
"""

from __future__ import annotations

import base64
import hashlib
import html as html_lib
import itertools
import json
import math
import os
import re
import uuid
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import meshcat
import meshcat.geometry as g
import numpy as np
import umsgpack
from meshcat.animation import Animation
from meshcat.servers.tree import SceneTree, find_node, walk

__all__ = [
    "SceneRecorder",
    "new_scene",
    "set_camera",
    "scene_bytes",
    "scene_html",
    "show",
    "draw_frame",
    "draw_axis_line",
    "draw_link",
    "draw_box",
    "draw_label",
    "animate",
    "VIEWER_JS",
    "BOOK_ENV",
]

#: The viewer bundle shipped with meshcat (three.js r132, msgpack, dat.gui).
VIEWER_JS = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
#: Set to ``"site"`` by the book's Sphinx extension: :func:`show` then emits site fragments.
BOOK_ENV = "ROBOTICS1_SCENES"

RED, GREEN, BLUE = 0xD62728, 0x2CA02C, 0x1F77B4
_COMMANDS = ("set_transform", "set_object", "delete", "set_property", "set_animation")
_UUID = re.compile(r"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$")
_DECIMALS = 4  # 0.1 mm / 1e-4 rad: far below what a 420 px canvas can show
_counter = itertools.count(1)


class SceneRecorder:
    """A meshcat "window" that records commands instead of sending them to a server.

    The tree update mirrors ``ZMQWebSocketBridge.handle_zmq`` in meshcat 0.3.2, so repeated
    ``set_object`` on a path replaces the object (and drops its properties), ``delete`` prunes a
    subtree, and only the final state of the scene is exported. Numbers are rounded to 4
    decimals, integral floats become ints, floats are packed in single precision and meshcat's
    36-character UUIDs are renamed to short scene-unique ids: this keeps scenes small.

    Example
    -------
    >>> rec = SceneRecorder()
    >>> vis = meshcat.Visualizer(window=rec)
    >>> vis["box"].set_object(g.Box([1, 1, 1]))
    >>> vis["box"].set_object(g.Box([0.5, 0.5, 0.5]))  # replaces, as on the server
    >>> vis["box"].set_transform(np.eye(4))
    >>> blobs = rec.commands()
    >>> len(blobs), [umsgpack.unpackb(b)["type"] for b in blobs]
    (2, ['set_object', 'set_transform'])
    >>> umsgpack.unpackb(blobs[0])["object"]["geometries"][0]["width"]
    0.5
    >>> vis["box"].delete()
    >>> rec.commands()
    []
    """

    def __init__(self) -> None:
        self.tree = SceneTree()
        self._ids: dict[str, str] = {}

    def send(self, command) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...) in the tree."""
        data = self._compact(command.lower())
        cmd = data["type"]
        if cmd == "set_object":
            _slim(data["object"])
        if cmd not in _COMMANDS:
            raise ValueError(f"SceneRecorder cannot record a {cmd!r} command without a server")
        path = [p for p in data["path"].split("/") if p]
        blob = umsgpack.packb(data, force_float_precision="single")
        if cmd == "set_transform":
            find_node(self.tree, path).transform = blob
        elif cmd == "set_object":
            find_node(self.tree, path).object = blob
            find_node(self.tree, path).properties = []
        elif cmd == "set_property":
            # The server appends; keeping only the last value of each property replays to the
            # same final state with fewer bytes.
            node = find_node(self.tree, path)
            node.properties = [p for p in node.properties
                               if umsgpack.unpackb(p)["property"] != data["property"]]
            node.properties.append(blob)
        elif cmd == "set_animation":
            find_node(self.tree, path).animation = blob
        elif path:  # delete
            parent = find_node(self.tree, path[:-1])
            parent.pop(path[-1], None)
        else:
            self.tree = SceneTree()

    def commands(self) -> list[bytes]:
        """The scene as msgpack blobs, in the order the server replays them to a browser.

        One difference: animations (stored on the root by ``set_animation``) come last, so
        the nodes they drive already hold their objects when the viewer binds the tracks.
        """
        blobs: list[bytes] = []
        animations: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                blobs.append(node.object)
            blobs.extend(node.properties)
            if node.transform is not None:
                blobs.append(node.transform)
            if node.animation is not None:
                animations.append(node.animation)
        return blobs + animations

    def _compact(self, obj):
        if isinstance(obj, dict):
            return {k: self._compact(v) for k, v in obj.items()}
        if isinstance(obj, list | tuple):
            return [self._compact(v) for v in obj]
        if isinstance(obj, np.ndarray):
            return [self._compact(v) for v in obj.tolist()]
        if isinstance(obj, bool | np.bool_):
            return bool(obj)
        if isinstance(obj, int | np.integer):
            return int(obj)
        if isinstance(obj, float | np.floating):
            x = float(obj)
            if not math.isfinite(x):
                return x
            x = round(x, _DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0
            return int(x) if x.is_integer() and abs(x) < 2**31 else x
        if isinstance(obj, str) and _UUID.match(obj):
            return self._ids.setdefault(obj, format(len(self._ids), "x"))
        return obj

    def __repr__(self) -> str:
        return f"<SceneRecorder: {len(self.commands())} commands>"


# Fields meshcat always writes whose values are three.js's own defaults (r132).
_MATERIAL_DEFAULTS = {"transparent": False, "opacity": 1, "linewidth": 1, "wireframe": False,
                      "wireframeLinewidth": 1, "vertexColors": 0}
_IDENTITY = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]


def _slim(obj: dict) -> None:
    """Drop fields equal to three.js defaults from a lowered object (about a third of its size)."""
    for mat in obj.get("materials", []):
        for key, default in _MATERIAL_DEFAULTS.items():
            if key in mat and mat[key] == default and type(mat[key]) is type(default):
                del mat[key]
    if obj.get("object", {}).get("matrix") == _IDENTITY:
        del obj["object"]["matrix"]


def _recorder(vis: meshcat.Visualizer) -> SceneRecorder:
    if not isinstance(getattr(vis, "window", None), SceneRecorder):
        raise TypeError("expected a meshcat.Visualizer made by new_scene() (SceneRecorder window)")
    return vis.window


def _matrix(T, name: str = "T") -> np.ndarray:
    M = np.asarray(T, dtype=float)
    if M.shape != (4, 4) or not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be a finite 4x4 homogeneous transform, got shape {M.shape}")
    return M


def _point(p, name: str) -> np.ndarray:
    v = np.asarray(p, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a finite 3-vector, got {p!r}")
    return v


def _positive(x: float, name: str) -> float:
    if not (isinstance(x, int | float | np.floating) and math.isfinite(x) and x > 0):
        raise ValueError(f"{name} must be a positive finite number, got {x!r}")
    return float(x)


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _y_to(direction: np.ndarray) -> np.ndarray:
    """A rotation taking +y (three.js cylinders' axis) onto the unit vector ``direction``."""
    y = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0, 0]) if abs(y[0]) < 0.9 else np.array([0, 0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


# ---------------------------------------------------------------------------- scene set-up


def new_scene(
    camera: Sequence[float] = (1.6, -2.0, 1.3),
    target: Sequence[float] = (0.0, 0.0, 0.4),
    grid: float | None = 4.0,
    fov: float = 40.0,
) -> meshcat.Visualizer:
    """A serverless meshcat visualizer with a light background and a sensible camera.

    Parameters
    ----------
    camera, target
        Camera position and the point it orbits around, in world coordinates (m).
    grid
        Edge of the square ground grid in metres (40 x 40 squares: 10 cm by default), or
        ``None`` for no grid. Keep the whole grid in front of the camera: software-rendered
        WebGL (headless Chromium's SwiftShader) drops grid lines that reach behind it.
    fov
        Vertical field of view in degrees (meshcat's 75 makes a 1 m robot look distant).

    Example
    -------
    >>> vis = new_scene(camera=(3, 0, 1), target=(0, 0, 0))
    >>> isinstance(vis.window, SceneRecorder), len(vis.window.commands())
    (True, 8)
    >>> new_scene(grid=-1)
    Traceback (most recent call last):
    ...
    ValueError: grid must be a positive finite number, got -1
    """
    vis = meshcat.Visualizer(window=SceneRecorder())
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [0.85, 0.87, 0.9])
    vis["/Axes"].set_property("visible", False)  # our frames carry their own axes
    if grid is None:
        vis["/Grid"].set_property("visible", False)
    else:
        k = _positive(grid, "grid") / 20  # meshcat's GridHelper is 20 m wide
        vis["/Grid"].set_property("scale", [k, k, k])
    if not 1 <= fov <= 120:
        raise ValueError(f"fov must be between 1 and 120 degrees, got {fov!r}")
    vis["/Cameras/default/rotated/<object>"].set_property("fov", float(fov))
    set_camera(vis, camera, target)
    return vis


def set_camera(vis: meshcat.Visualizer, position: Sequence[float], target: Sequence[float]) -> None:
    """Place the camera at ``position`` looking at (and orbiting around) ``target``.

    meshcat 0.3.2's orbit controls always aim at the viewer's world origin: three.js
    ``OrbitControls.target`` stays (0, 0, 0) and no meshcat command sets it, so moving
    ``/Cameras/default`` only moves the eye, never the point it looks at. The scene is moved
    instead, by ``-target``: the ``/meshcat`` root (everything drawn under ``vis``) through its
    transform and the ground grid through its ``position`` property (which keeps the grid's
    own rotation and the scale :func:`new_scene` gave it). The camera then sits at
    ``position - target`` from the origin, in meshcat's camera frame (rotated by +90 deg about
    x, where world (x, y, z) reads (x, z, -y)). The same commands work in the site, in the
    standalone viewer and on a meshcat server.

    So the ``/meshcat`` root's transform belongs to the camera: draw and animate below it
    (``vis["robot"]``...), never ``vis.set_transform`` the root itself. Calling
    :func:`set_camera` again replaces the previous view.

    Example
    -------
    >>> vis = new_scene()
    >>> set_camera(vis, (1, -1, 1.5), (0, 0, 0.5))
    >>> cmds = list(map(umsgpack.unpackb, vis.window.commands()))
    >>> [c["value"] for c in cmds if c.get("property") == "position"]  # grid, camera
    [[0, 0, -0.5], [1, 1, 1]]
    >>> [c["matrix"][12:15] for c in cmds if c["path"] == "/meshcat"]  # the root's shift
    [[0, 0, -0.5]]
    """
    p, t = _point(position, "position"), _point(target, "target")
    d = p - t
    if np.linalg.norm(d) == 0:
        raise ValueError("camera position and target coincide")
    vis["/meshcat"].set_transform(_translation(-t))
    vis["/Grid"].set_property("position", (-t).tolist())
    vis["/Cameras/default/rotated/<object>"].set_property("position", [d[0], d[2], -d[1]])


# ---------------------------------------------------------------------------- export


def _payload(vis: meshcat.Visualizer) -> list[str]:
    return [base64.b64encode(b).decode("ascii") for b in _recorder(vis).commands()]


def scene_bytes(vis: meshcat.Visualizer) -> int:
    """Bytes a scene adds to its page: the length of its :func:`scene_html` fragment.

    Example
    -------
    >>> vis = new_scene()
    >>> before = scene_bytes(vis)
    >>> draw_box(vis["box"], (0.2, 0.2, 0.2))
    >>> 300 < scene_bytes(vis) - before < 900
    True
    """
    return len(scene_html(vis).encode("utf-8"))


# Standalone mode: one viewer filling its iframe, so meshcat's own window-sized layout is right.
_BOOTSTRAP = (
    "var s=window.meshcatScenes[0],p=document.getElementById(s.id);p.textContent='';"
    "var v=new MeshCat.Viewer(p);"
    "s.commands.forEach(function(c){var b=atob(c),a=new Uint8Array(b.length);"
    "for(var i=0;i<b.length;i++)a[i]=b.charCodeAt(i);v.handle_command_bytearray(a);});"
    "v.set_3d_pane_size();"  # applies a camera fov set by the commands
)


def scene_html(
    vis: meshcat.Visualizer,
    height: int = 420,
    caption: str | None = None,
    standalone: bool = False,
) -> str:
    """An HTML fragment showing the recorded scene.

    Site mode (default): a ``<figure>`` holding the viewer's ``<div>`` and an inline
    ``<script>`` pushing ``{id, commands}`` (base64 msgpack strings) onto
    ``window.meshcatScenes``; the site's ``_static/meshcat-scenes.js`` decodes them with
    ``atob`` and feeds a ``MeshCat.Viewer``. Standalone mode: an ``<iframe srcdoc>`` that inlines
    the viewer bundle and the loader, for notebooks opened outside the site (~1.1 MB).

    Parameters
    ----------
    vis
        A visualizer made by :func:`new_scene`.
    height
        Height of the viewer in CSS pixels (its width follows the page).
    caption
        Optional plain-text caption under the scene (HTML-escaped).
    standalone
        Inline the viewer so the fragment works without the site's ``_static``.

    Example
    -------
    >>> vis = new_scene()
    >>> frag = scene_html(vis, height=300, caption="x < y")
    >>> "height:300px" in frag, "x &lt; y" in frag, "window.meshcatScenes" in frag
    (True, True, True)
    >>> "<iframe" in scene_html(vis, standalone=True)
    True
    >>> scene_html(vis, height=0)
    Traceback (most recent call last):
    ...
    ValueError: height must be a positive number of pixels, got 0
    """
    if not isinstance(height, int) or height <= 0:
        raise ValueError(f"height must be a positive number of pixels, got {height!r}")
    commands = _payload(vis)
    digest = hashlib.sha1("".join(commands).encode("ascii")).hexdigest()[:10]
    scene_id = f"meshcat-{digest}-{next(_counter)}"
    register = (
        "<script>(window.meshcatScenes=window.meshcatScenes||[]).push("
        + json.dumps({"id": scene_id, "commands": commands}, separators=(",", ":"))
        + ");</script>"
    )
    pane = (
        f'<div class="meshcat-frame" style="position:relative;width:100%;height:{height}px">'
        f'<div class="meshcat-pane" id="{scene_id}" style="width:100%;height:100%">'
        "3D scene (needs JavaScript and the site's meshcat viewer)</div></div>"
    )
    cap = f"<figcaption>{html_lib.escape(caption)}</figcaption>" if caption else ""
    if not standalone:
        return f'<figure class="meshcat-scene">{pane}{cap}</figure>{register}'
    doc = (
        "<!DOCTYPE html><html><head><meta charset=utf-8>"
        "<style>html,body{margin:0;height:100%;overflow:hidden}</style></head><body>"
        + pane.replace(f"height:{height}px", "height:100%")
        + register
        + "<script>" + VIEWER_JS.read_text(encoding="utf-8") + "</script>"
        + "<script>" + _BOOTSTRAP + "</script></body></html>"
    )
    srcdoc = doc.replace("&", "&amp;").replace('"', "&quot;")
    return (
        f'<figure class="meshcat-scene meshcat-standalone"><iframe srcdoc="{srcdoc}" '
        f'style="width:100%;height:{height}px;border:none"></iframe>{cap}</figure>'
    )


def show(
    vis: meshcat.Visualizer,
    height: int = 420,
    caption: str | None = None,
    standalone: bool | None = None,
):
    """Display a scene in a notebook cell (the last expression of the cell).

    ``standalone=None`` picks site mode when the book build runs the notebook (its Sphinx
    extension sets ``ROBOTICS1_SCENES=site`` for the kernels) and standalone mode otherwise,
    so the same chapter works on the site and in a student's Jupyter.

    Example
    -------
    >>> vis = new_scene()
    >>> out = show(vis, standalone=False)
    >>> type(out).__name__, out.data.startswith('<figure class="meshcat-scene">')
    ('HTML', True)
    """
    from IPython.display import HTML

    if standalone is None:
        standalone = os.environ.get(BOOK_ENV) != "site"
    return HTML(scene_html(vis, height=height, caption=caption, standalone=standalone))


# ---------------------------------------------------------------------------- drawing helpers


def _material(color: int, opacity: float = 1.0) -> g.MeshLambertMaterial:
    if not isinstance(color, int) or not 0 <= color <= 0xFFFFFF:
        raise ValueError(f"color must be an int 0xRRGGBB, got {color!r}")
    if not 0 < opacity <= 1:
        raise ValueError(f"opacity must be in (0, 1], got {opacity!r}")
    return g.MeshLambertMaterial(color=color, opacity=opacity)


def _cylinder(height: float, radius: float, top: float | None = None, segments: int = 16):
    cyl = g.Cylinder(height, radius=radius, radiusTop=top if top is not None else radius,
                     radiusBottom=radius)
    cyl.radialSegments = segments  # meshcat's 50 is wasted on millimetre-thin shafts
    return cyl


def draw_link(
    vis_path: meshcat.Visualizer,
    p0: Sequence[float],
    p1: Sequence[float],
    radius: float = 0.02,
    color: int = 0x8C8C8C,
) -> None:
    """A cylinder of ``radius`` from point ``p0`` to point ``p1`` (a link, a rod).

    The points are in the coordinates of ``vis_path``'s parent: the cylinder's pose becomes
    ``vis_path``'s transform, so to move a link, animate its parent node.

    Example
    -------
    >>> vis = new_scene()
    >>> draw_link(vis["arm/l1"], (0, 0, 0), (1, 0, 0), radius=0.05, color=0xFF8800)
    >>> draw_link(vis["arm/l2"], (1, 0, 0), (1, 0, 0))
    Traceback (most recent call last):
    ...
    ValueError: draw_link needs two distinct points, got p0 = p1 = [1. 0. 0.]
    """
    a, b = _point(p0, "p0"), _point(p1, "p1")
    d = b - a
    length = float(np.linalg.norm(d))
    if length == 0:
        raise ValueError(f"draw_link needs two distinct points, got p0 = p1 = {a}")
    T = np.eye(4)
    T[:3, :3] = _y_to(d)
    T[:3, 3] = (a + b) / 2
    vis_path.set_object(_cylinder(length, _positive(radius, "radius")), _material(color))
    vis_path.set_transform(T)


def draw_axis_line(
    vis_path: meshcat.Visualizer,
    point: Sequence[float],
    direction: Sequence[float],
    length: float = 1.0,
    radius: float = 0.004,
    color: int = 0x555555,
) -> None:
    """A joint axis: a thin cylinder of ``length`` centred on ``point`` along ``direction``.

    Example
    -------
    >>> vis = new_scene()
    >>> draw_axis_line(vis["axes/z1"], (0, 0, 0.5), (0, 0, 1), length=1.2)
    >>> draw_axis_line(vis["axes/bad"], (0, 0, 0), (0, 0, 0))
    Traceback (most recent call last):
    ...
    ValueError: direction must be a non-zero 3-vector
    """
    p, d = _point(point, "point"), _point(direction, "direction")
    if np.linalg.norm(d) == 0:
        raise ValueError("direction must be a non-zero 3-vector")
    half = _positive(length, "length") / 2 * d / np.linalg.norm(d)
    draw_link(vis_path, p - half, p + half, radius=radius, color=color)


def draw_box(
    vis_path: meshcat.Visualizer,
    size: Sequence[float],
    T=None,
    color: int = 0xB0B0B0,
    opacity: float = 1.0,
) -> None:
    """A box of edge lengths ``size`` (x, y, z), centred at the origin of pose ``T``.

    Example
    -------
    >>> vis = new_scene()
    >>> draw_box(vis["base"], (0.4, 0.4, 0.1), color=0x333333, opacity=0.5)
    >>> draw_box(vis["bad"], (0.4, -1, 0.1))
    Traceback (most recent call last):
    ...
    ValueError: size must be three positive lengths, got (0.4, -1, 0.1)
    """
    s = np.asarray(size, dtype=float).reshape(-1)
    if s.shape != (3,) or not np.all(s > 0) or not np.all(np.isfinite(s)):
        raise ValueError(f"size must be three positive lengths, got {size!r}")
    vis_path.set_object(g.Box(s.tolist()), _material(color, opacity))
    vis_path.set_transform(np.eye(4) if T is None else _matrix(T))


class _TextTexture(g.Texture):
    """meshcat.js's special ``_text`` texture: text drawn on a 256 x 256 canvas."""

    def __init__(self, text: str, font_size: int = 64, font_face: str = "sans-serif"):
        super().__init__()
        self.text, self.font_size, self.font_face = text, font_size, font_face

    def lower(self, object_data):
        return {"uuid": self.uuid, "type": "_text", "text": self.text,
                "font_size": self.font_size, "font_face": self.font_face}


class _Sprite(g.Object):
    """A camera-facing three.js ``Sprite`` carrying a texture (a label)."""

    def __init__(self, texture: g.Texture, scale: float):
        g.SceneElement.__init__(self)
        self.texture, self.scale = texture, scale

    def lower(self):
        data = {"metadata": {"version": 4.5, "type": "Object"}, "geometries": [],
                "materials": [], "textures": []}
        mat = {"uuid": str(uuid.uuid1()), "type": "SpriteMaterial", "transparent": True,
               "depthTest": False, "map": self.texture.lower_in_object(data)}
        data["materials"].append(mat)
        s = self.scale
        data["object"] = {"uuid": self.uuid, "type": "Sprite", "material": mat["uuid"],
                          "renderOrder": 1,
                          "matrix": [s, 0, 0, 0, 0, s, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}
        return data


def draw_label(
    vis_path: meshcat.Visualizer,
    text: str,
    position: Sequence[float],
    height: float = 0.06,
) -> None:
    """A text label (black, camera-facing) whose capital letters are about ``height`` tall.

    Uses meshcat.js's ``_text`` canvas texture on a three.js sprite, which the static viewer
    renders; long text shrinks to fit the 256 px canvas.

    Example
    -------
    >>> vis = new_scene()
    >>> draw_label(vis["labels/O1"], "O1", (0.1, 0, 0.5))
    >>> cmd = umsgpack.unpackb(vis.window.commands()[-2])
    >>> cmd["object"]["object"]["type"], cmd["object"]["textures"][0]["text"]
    ('Sprite', 'O1')
    >>> draw_label(vis["labels/x"], "", (0, 0, 0))
    Traceback (most recent call last):
    ...
    ValueError: label text must be a non-empty string, got ''
    """
    if not isinstance(text, str) or not text:
        raise ValueError(f"label text must be a non-empty string, got {text!r}")
    font = 64
    # The canvas is 256 px wide; the sprite maps it onto `scale` metres, capitals are ~0.7 em.
    scale = _positive(height, "height") / (0.7 * font / 256)
    vis_path.set_object(_Sprite(_TextTexture(text, font), scale))
    vis_path.set_transform(_translation(_point(position, "position")))


def draw_frame(
    vis_path: meshcat.Visualizer,
    T,
    length: float = 0.2,
    label: str | None = None,
) -> None:
    """A coordinate frame at pose ``T``: x red, y green, z blue arrows (cylinder + cone).

    The arrows are children ``x``, ``y``, ``z`` (and ``label``) of ``vis_path``, drawn in the
    frame's own coordinates; ``T`` is the transform of ``vis_path`` itself, so moving the frame
    later is one ``set_transform`` (or an :func:`animate` track).

    Example
    -------
    >>> vis = new_scene()
    >>> T = np.eye(4); T[:3, 3] = (0, 0, 0.5)
    >>> draw_frame(vis["frames/1"], T, 0.25, label="1")
    >>> sorted(vis.window.tree["meshcat"]["frames"]["1"])
    ['label', 'x', 'y', 'z']
    """
    M = _matrix(T)
    L = _positive(length, "length")
    r = max(L * 0.025, 0.002)
    head = 0.25 * L
    for name, axis, color in (("x", (1, 0, 0), RED), ("y", (0, 1, 0), GREEN),
                              ("z", (0, 0, 1), BLUE)):
        d = np.asarray(axis, dtype=float)
        draw_link(vis_path[name]["shaft"], (0, 0, 0), d * (L - head), radius=r, color=color)
        tip = np.eye(4)
        tip[:3, :3] = _y_to(d)
        tip[:3, 3] = d * (L - head / 2)
        vis_path[name]["head"].set_object(_cylinder(head, 2.2 * r, top=0), _material(color))
        vis_path[name]["head"].set_transform(tip)
    if label is not None:
        draw_label(vis_path["label"], label, (0.12 * L, 0.12 * L, 0.12 * L),
                   height=max(0.25 * L, 0.03))
    vis_path.set_transform(M)


def animate(
    vis: meshcat.Visualizer,
    frames_of_transforms: Iterable[Mapping[str, object]],
    fps: float = 30,
    repetitions: int | float = math.inf,
    play: bool = True,
) -> Animation:
    """Play a sequence of poses as a meshcat animation (it plays in the static viewer).

    Parameters
    ----------
    vis
        The visualizer the paths are relative to.
    frames_of_transforms
        One mapping per animation frame, ``{path: 4x4 transform}``; each path is a node drawn
        earlier under ``vis`` (e.g. ``"robot/link2"``).
    fps
        Frames per second.
    repetitions
        How many times to play (``inf``: loop forever).

    Example
    -------
    >>> vis = new_scene()
    >>> draw_box(vis["cube"], (0.1, 0.1, 0.1))
    >>> lift = lambda z: np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, z], [0, 0, 0, 1]])
    >>> poses = [{"cube": lift(z)} for z in (0.0, 0.5, 1.0)]
    >>> anim = animate(vis, poses, fps=2)
    >>> cmd = umsgpack.unpackb(vis.window.commands()[-1])
    >>> cmd["type"], cmd["animations"][0]["path"], len(cmd["animations"][0]["clip"]["tracks"])
    ('set_animation', '/meshcat/cube', 2)
    >>> animate(vis, [], fps=2)
    Traceback (most recent call last):
    ...
    ValueError: animate needs at least one frame
    """
    _recorder(vis)
    frames = list(frames_of_transforms)
    if not frames:
        raise ValueError("animate needs at least one frame")
    anim = Animation(default_framerate=_positive(fps, "fps"))
    for i, frame in enumerate(frames):
        if not isinstance(frame, Mapping):
            raise ValueError(f"frame {i} must be a mapping {{path: 4x4 transform}}")
        with anim.at_frame(vis, i) as f:
            for path, T in frame.items():
                f[path].set_transform(_matrix(T, f"frame {i}, path {path!r}"))
    vis.set_animation(anim, play=play, repetitions=repetitions)
    return anim
