"""A new recorded scene and its camera."""

from __future__ import annotations

import math
from collections.abc import Sequence

import meshcat
import numpy as np

from solutions.transforms import translation

from ._geometry import _point, _positive
from .recorder import SceneRecorder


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
    >>> import umsgpack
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
    vis["/meshcat"].set_transform(translation(-t))
    vis["/Grid"].set_property("position", (-t).tolist())
    vis["/Cameras/default/rotated/<object>"].set_property("position", [d[0], d[2], -d[1]])


def framing(
    points: Sequence[Sequence[float]],
    direction: Sequence[float],
    margin: float = 0.0,
    fov: float = 40.0,
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A camera ``(position, target)`` that shows all ``points``, looking along ``-direction``.

    The target is the centre of the points' bounding box; the camera backs off until a sphere
    around them (their farthest point plus ``margin``, e.g. the length of the frame axes drawn
    at them) fits the vertical field of view ``fov`` (degrees), the narrow side of a scene.

    Example
    -------
    >>> cam, target = framing([(0, 0, 0), (2, 0, 0)], direction=(0, -1, 0), fov=60.0)
    >>> target, tuple(round(c, 6) for c in cam)
    ((1.0, 0.0, 0.0), (1.0, -2.0, 0.0))
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if not len(pts) or not np.all(np.isfinite(pts)):
        raise ValueError("framing needs at least one finite point")
    u = _point(direction, "direction")
    if np.linalg.norm(u) == 0:
        raise ValueError("the camera direction is zero")
    centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
    radius = float(np.linalg.norm(pts - centre, axis=1).max()) + float(margin)
    distance = max(radius, 1e-3) / math.sin(math.radians(fov) / 2)
    camera = centre + distance * u / np.linalg.norm(u)
    return tuple(float(v) for v in camera), tuple(float(v) for v in centre)
