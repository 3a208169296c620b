"""Exercise 2: the Puma 560 drawn to scale with its DH frames, and tables of the DH check.

The robot is drawn as a chain of meshcat nodes that mirrors the DH product
``A_i = [Rz(q_i) or Tz(q_i)] . dh_transform(alpha_i, a_i, d_i, theta_i)``: under the node of link
``i-1`` sits a *joint node* ``{i}`` carrying only the joint motion, and under it the *link node*
``f`` carrying the constant part of ``A_i`` (paths ``p/1/f/2/f/...``, short because every
object's path is sent twice). Everything fixed to link ``i`` (its body, its frame, the axis of
joint ``i+1`` and the distances it carries) is drawn in frame-``i`` coordinates under that link
node. Moving a joint is then one pure rotation of one node, which a
meshcat animation interpolates exactly, and every frame moves with its link.

Lengths in metres, angles in rad. Colours: x red, y green, z blue; joint axes thin grey;
distances A..E purple.

Example
-------
>>> from solutions.scene import scene_bytes
>>> vis = puma560_scene()
>>> scene_bytes(vis) < 60_000
True
>>> chain_path(3)
'p/1/f/2/f/3/f'
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence

import meshcat
import meshcat.geometry as g
import numpy as np

from solutions import dh, scene
from solutions.transforms import rot_z, trans_z

__all__ = [
    "PEDESTAL_HEIGHT",
    "chain_path",
    "joint_path",
    "joint_motion",
    "place_chain",
    "puma560_scene",
    "puma560_joint_sweep",
    "dh_check_html",
    "dh_table_html",
    "angle_text",
    "draw_compact_frame",
    "draw_rod",
]

#: Shoulder height above the floor (m), for drawing only: the exam's frame 0 is at the shoulder.
PEDESTAL_HEIGHT = 0.672
#: Colour of the dimension lines A..E.
DIMENSION_COLOR = 0x7B1FA2
_LINK_COLORS = (0x7F8C8D, 0xC9A227, 0x5B8DB8, 0xD9822B, 0x6AA84F, 0x9B59B6, 0x4D4D4D)
_LINK_OPACITY = 0.55  # see-through, so the frames inside the housings stay visible
_ROOT = "p"


# ---------------------------------------------------------------------------- chain of nodes


def joint_path(i: int, root: str = _ROOT) -> str:
    """The meshcat path of the joint node of joint ``i`` (1-based) under ``root``.

    >>> joint_path(1), joint_path(2, root="r")
    ('p/1', 'r/1/f/2')
    """
    if not isinstance(i, int) or i < 1:
        raise ValueError(f"joint index must be an integer >= 1, got {i!r}")
    return f"{chain_path(i - 1, root)}/{i}"


def chain_path(i: int, root: str = _ROOT) -> str:
    """The meshcat path of link ``i``'s node (frame ``i``); link 0 is ``root`` itself.

    >>> chain_path(0), chain_path(2)
    ('p', 'p/1/f/2/f')
    """
    if not isinstance(i, int) or i < 0:
        raise ValueError(f"link index must be an integer >= 0, got {i!r}")
    return root + "".join(f"/{k}/f" for k in range(1, i + 1))


def joint_motion(row: dh.DHRow, q: float) -> np.ndarray:
    """The part of ``A_i`` that the joint moves: ``Rz(q)`` (revolute) or ``Tz(q)`` (prismatic).

    ``Rz(theta + q) Tz(d) = Rz(q) Rz(theta) Tz(d)`` and ``Tz(d + q) = Tz(q) Tz(d)``, and both
    commute with the other z-motion, so ``joint_motion(row, q) @ row.transform(0) ==
    row.transform(q)``.

    >>> row = dh.DHRow(0.0, 0.5, 0.1, 0.0)
    >>> bool(np.allclose(joint_motion(row, 0.3) @ row.transform(0.0), row.transform(0.3)))
    True
    """
    q = float(q)
    return rot_z(q) if row.joint == "R" else trans_z(q)


def place_chain(
    vis: meshcat.Visualizer, table: dh.DHTable, q: Sequence[float], root: str = _ROOT
) -> None:
    """Set the transforms of the joint and link nodes of ``table`` at joint values ``q``.

    After this, ``chain_path(i)`` is at the pose ``link_frames(table, q)[i]`` relative to
    ``root``.

    >>> import umsgpack
    >>> vis = scene.new_scene()
    >>> table = dh.DHTable.from_rows([(0, 1.0, 0, 0), (0, 1.0, 0, 0)])
    >>> place_chain(vis, table, [0.0, np.pi / 2], root="arm")
    >>> sorted(c["path"] for c in map(umsgpack.unpackb, vis.window.commands())
    ...        if c["path"].startswith("/meshcat/arm"))
    ['/meshcat/arm/1', '/meshcat/arm/1/f', '/meshcat/arm/1/f/2', '/meshcat/arm/1/f/2/f']
    """
    values = [float(v) for v in q]
    if len(values) != len(table):
        raise ValueError(f"the DH table has {len(table)} rows but q has {len(values)} values")
    for i, (row, value) in enumerate(zip(table, values, strict=True), start=1):
        vis[joint_path(i, root)].set_transform(joint_motion(row, value))
        vis[chain_path(i, root)].set_transform(row.transform(0.0))


# ---------------------------------------------------------------------------- primitives


def _material(color: int, opacity: float) -> g.MeshLambertMaterial:
    return g.MeshLambertMaterial(color=color, opacity=opacity)


def draw_rod(vis_path, p0, p1, radius: float, color: int, opacity: float = 1.0,
             radius_top: float | None = None, segments: int = 20) -> None:
    """A cylinder from ``p0`` to ``p1``, tapered to ``radius_top`` and see-through if asked.

    :func:`solutions.scene.draw_link` without the opacity and taper this module needs.

    >>> vis = scene.new_scene()
    >>> draw_rod(vis["r"], (0, 0, 0), (0, 0, 1), 0.1, 0xFF0000, opacity=0.5, radius_top=0.0)
    >>> draw_rod(vis["r"], (0, 0, 0), (0, 0, 0), 0.1, 0xFF0000)
    Traceback (most recent call last):
    ...
    ValueError: draw_rod needs two distinct points
    """
    a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    d = b - a
    length = float(np.linalg.norm(d))
    if length == 0:
        raise ValueError("draw_rod needs two distinct points")
    y = d / length
    helper = np.array([1.0, 0, 0]) if abs(y[0]) < 0.9 else np.array([0, 0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, np.cross(x, y)])
    T[:3, 3] = (a + b) / 2
    top = radius if radius_top is None else radius_top
    cyl = g.Cylinder(length, radius=radius, radiusTop=top, radiusBottom=radius)
    cyl.radialSegments = segments
    vis_path.set_object(cyl, _material(color, opacity))
    vis_path.set_transform(T)


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def draw_compact_frame(vis_path, length: float, index: str | None = None,
                       label_height: float | None = None) -> None:
    """A frame in ``vis_path``'s own coordinates: three tapered arrows, x red, y green, z blue.

    One tapered cylinder per axis (thick at the origin, pointed at the tip) instead of shaft
    and cone: half the objects of :func:`solutions.scene.draw_frame`, and direction still
    reads. With ``index`` the tips of x and z are labelled ``x<index>`` and ``z<index>``, which
    keeps frames that share an origin (0 and 1, 4 and 5 on the Puma) apart.

    >>> vis = scene.new_scene()
    >>> draw_compact_frame(vis["F"], 0.2, index="0")
    >>> sorted(vis.window.tree["meshcat"]["F"])
    ['lx', 'lz', 'x', 'y', 'z']
    """
    r = max(0.06 * length, 0.004)
    for name, axis, color in (("x", (1, 0, 0), scene.RED), ("y", (0, 1, 0), scene.GREEN),
                              ("z", (0, 0, 1), scene.BLUE)):
        draw_rod(vis_path[name], (0, 0, 0), np.multiply(axis, length), r, color, radius_top=0.0,
             segments=10)
    if index is not None:
        h = max(0.16 * length, 0.028) if label_height is None else label_height
        scene.draw_label(vis_path["lx"], f"x{index}", (length + 0.6 * h, 0, 0), height=h)
        scene.draw_label(vis_path["lz"], f"z{index}", (0, 0, length + 0.6 * h), height=h)


def _dimension(vis_path, p0, p1, offset, text: str, scale: float) -> None:
    """A dimension line between ``p0`` and ``p1`` shifted by ``offset``, with extension lines."""
    a, b, o = (np.asarray(v, dtype=float) for v in (p0, p1, offset))
    r = 0.006 * scale
    draw_rod(vis_path["line"], a + o, b + o, r, DIMENSION_COLOR, segments=8)
    if np.linalg.norm(o) > 0:
        draw_rod(vis_path["ext0"], a, a + 1.15 * o, r / 2, DIMENSION_COLOR, segments=6)
        draw_rod(vis_path["ext1"], b, b + 1.15 * o, r / 2, DIMENSION_COLOR, segments=6)
    away = o / np.linalg.norm(o) if np.linalg.norm(o) > 0 else np.zeros(3)
    scene.draw_label(vis_path["label"], text, (a + b) / 2 + o + 0.09 * scale * away,
                     height=0.11 * scale)


# ---------------------------------------------------------------------------- the Puma 560


def _dimensions(dimensions: Mapping[str, float] | None) -> dict[str, float]:
    dims = dict(dh.PUMA560_DIMENSIONS if dimensions is None else dimensions)
    missing = sorted(set("ABCDE") - set(dims))
    if missing:
        raise ValueError(f"dimensions must give A, B, C, D and E; missing {', '.join(missing)}")
    for key in "ABCDE":
        value = dims[key]
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"dimension {key} must be a positive length in metres, got {value!r}")
    return {k: float(dims[k]) for k in "ABCDE"}


def _draw_bodies(vis: meshcat.Visualizer, dims: Mapping[str, float], pedestal: float) -> None:
    """The links as cylinders and boxes, each in its own frame's coordinates (Puma proportions).

    Frame-``i`` facts used (classical DH): ``z_{i-1}`` has direction ``(0, sin a_i, cos a_i)``
    and ``O_{i-1}`` is at ``(-a_i, -d_i sin alpha_i, -d_i cos alpha_i)``.
    """
    A, B, C, D, _E = (dims[k] for k in "ABCDE")
    s = max(A, B)  # size reference: radii and thicknesses follow the arm's length
    op = _LINK_OPACITY
    c = _LINK_COLORS
    # Link 0, in frame 0 (z0 up, origin at the shoulder): pedestal and base plate.
    base = vis[chain_path(0)]["b"]
    draw_rod(base["pedestal"], (0, 0, -pedestal), (0, 0, -0.45 * s), 0.2 * s, c[0], op)
    scene.draw_box(base["plate"], (0.75 * s, 0.75 * s, 0.04 * s),
                   _translation((0, 0, -pedestal + 0.02 * s)), color=c[0], opacity=op)
    # Link 1, in frame 1 (alpha1 = -pi/2: z0 = -y1, so "down" is +y1): trunk, shoulder housing.
    l1 = vis[chain_path(1)]["b"]
    draw_rod(l1["trunk"], (0, 0.45 * s, 0), (0, 0.12 * s, 0), 0.18 * s, c[1], op)
    draw_rod(l1["shoulder"], (0, 0, -0.2 * s), (0, 0, D - 0.15 * s), 0.15 * s, c[1], op)
    # Link 2, in frame 2 (origin on the elbow axis; O1 at (-A, 0, -D)): the upper arm.
    l2 = vis[chain_path(2)]["b"]
    scene.draw_box(l2["arm"], (A, 0.2 * s, 0.1 * s), _translation((-A / 2, 0, -0.1 * s)),
                   color=c[2], opacity=op)
    draw_rod(l2["hub1"], (-A, 0, -0.15 * s), (-A, 0, -0.05 * s), 0.13 * s, c[2], op)
    draw_rod(l2["hub2"], (0, 0, -0.15 * s), (0, 0, -0.05 * s), 0.1 * s, c[2], op)
    # Link 3, in frame 3 (alpha3 = -pi/2: the elbow axis z2 = -y3 through (-E, 0, 0)).
    l3 = vis[chain_path(3)]["b"]
    e = dims["E"]
    draw_rod(l3["elbow"], (-e, 0.05 * s, 0), (-e, -0.06 * s, 0), 0.09 * s, c[3], op)
    draw_rod(l3["forearm"], (0, 0, -0.12 * s), (0, 0, B - 0.09 * s), 0.07 * s, c[3], op,
         radius_top=0.05 * s)
    # Link 4, in frame 4 (at the wrist centre; alpha4 = -pi/2: z3 = -y4): wrist housing.
    l4 = vis[chain_path(4)]["b"]
    draw_rod(l4["roll"], (0, 0.09 * s, 0), (0, 0.04 * s, 0), 0.05 * s, c[4], op)
    draw_rod(l4["fork"], (0, 0, -0.055 * s), (0, 0, 0.055 * s), 0.04 * s, c[4], op)
    # Link 5, in frame 5 (alpha5 = pi/2: z4 = y5): the wrist ball and the flange stub on z5.
    l5 = vis[chain_path(5)]["b"]
    draw_rod(l5["stub"], (0, 0, 0), (0, 0, 0.45 * C), 0.03 * s, c[5], op)
    # Link 6, in frame 6 (midway between the jaws; O5 at (0, 0, -C)): flange, palm, two jaws.
    l6 = vis[chain_path(6)]["b"]
    draw_rod(l6["flange"], (0, 0, -0.55 * C), (0, 0, -0.45 * C), 0.045 * s, c[6], op)
    scene.draw_box(l6["palm"], (0.03 * s, 0.14 * s, 0.1 * C), _translation((0, 0, -0.4 * C)),
                   color=c[6], opacity=op)
    for side, y in (("jaw+", 0.055 * s), ("jaw-", -0.055 * s)):
        scene.draw_box(l6[side], (0.03 * s, 0.015 * s, 0.75 * C),
                       _translation((0, y, 0.0)), color=c[6], opacity=op)


def _draw_dimensions(vis: meshcat.Visualizer, dims: Mapping[str, float]) -> None:
    """A..E as dimension lines in the frames of the links that carry them (see the exam)."""
    A, B, C, D, E = (dims[k] for k in "ABCDE")
    s = max(A, B)
    # D = d2: along z1 from O1 to the foot of the common normal x2 (link 1; "up" is -y1).
    _dimension(vis[chain_path(1)]["d/D"], (0, 0, 0), (0, 0, D), (-0.2 * s, -0.3 * s, 0), "D", s)
    # A = a2: along x2 from that foot to O2 (link 2), drawn beside the upper arm.
    _dimension(vis[chain_path(2)]["d/A"], (-A, 0, 0), (0, 0, 0), (0, -0.32 * s, 0), "A", s)
    # E = a3: along x3 from the elbow axis to O3 (link 3), drawn behind the elbow.
    _dimension(vis[chain_path(3)]["d/E"], (-E, 0, 0), (0, 0, 0), (0, 0, -0.3 * s), "E", s)
    # B = d4: along z3 from O3 to the wrist centre O4 (link 3), beside the forearm.
    _dimension(vis[chain_path(3)]["d/B"], (0, 0, 0), (0, 0, B), (0.22 * s, 0, 0), "B", s)
    # C = d6: along z5 from the wrist centre O5 to O6 between the jaws (link 5).
    _dimension(vis[chain_path(5)]["d/C"], (0, 0, 0), (0, 0, C), (-0.2 * s, 0, 0), "C", s)


def puma560_scene(
    q: Sequence[float] = dh.PUMA560_SHOWN_Q,
    dimensions: Mapping[str, float] | None = None,
    frames: bool = True,
    labels: bool = True,
    axes: bool = True,
    pedestal: float = PEDESTAL_HEIGHT,
    camera: Sequence[float] | None = None,
    target: Sequence[float] | None = None,
) -> meshcat.Visualizer:
    """The Puma 560 to scale in configuration ``q``, with its DH frames 0..6 and distances A..E.

    The chain is the exam's DH table (:func:`solutions.dh.puma560_exam_table`), so frame ``i``
    of the drawing is ``link_frames(table, q)[i]`` lifted by ``pedestal`` (frame 0 sits at the
    shoulder, the ground grid is the floor).

    Parameters
    ----------
    q
        Six joint values (rad); default the configuration of the exam's Figure 2.
    dimensions
        ``{"A", "B", "C", "D", "E"}`` in metres; default
        :data:`solutions.dh.PUMA560_DIMENSIONS` (the real robot).
    frames, labels, axes
        Draw the frames 0..6 (x red, y green, z blue, numbered), the dimension lines A..E, and
        the joint axes (thin grey lines along ``z_{i-1}``).
    pedestal
        Height of frame 0 above the floor (m), for drawing only.
    camera, target
        Camera position and orbit centre (world, m); by default a view of the whole arm.

    Returns
    -------
    meshcat.Visualizer
        A serverless scene (:func:`solutions.scene.show` displays it). Link ``i`` is the node
        :func:`chain_path` ``(i)``; joint ``i``'s motion is the node :func:`joint_path` ``(i)``.

    Example
    -------
    >>> import umsgpack
    >>> vis = puma560_scene(frames=False, labels=False)
    >>> wrist = [umsgpack.unpackb(b) for b in vis.window.commands()]
    >>> any(c["path"].endswith("/6/f/b/jaw+") for c in wrist)
    True
    >>> puma560_scene(q=(0, 0, 0))
    Traceback (most recent call last):
    ...
    ValueError: q must hold 6 joint values for the Puma 560, got 3
    """
    values = [float(v) for v in q]
    if len(values) != 6 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"q must hold 6 joint values for the Puma 560, got {len(values)}")
    dims = _dimensions(dimensions)
    if not (isinstance(pedestal, int | float) and math.isfinite(pedestal) and pedestal > 0):
        raise ValueError(f"pedestal must be a positive height in metres, got {pedestal!r}")
    table = dh.puma560_exam_table(*(dims[k] for k in "ABCDE"))
    s = max(dims["A"], dims["B"])
    if camera is None or target is None:
        target = (0.0, 1.05 * s, pedestal - 0.1 * s)
        camera = (2.6 * s, -0.9 * s, pedestal + 1.3 * s)
    vis = scene.new_scene(camera=camera, target=target)
    vis[chain_path(0)].set_transform(_translation((0, 0, pedestal)))
    place_chain(vis, table, values)
    _draw_bodies(vis, dims, pedestal)
    if axes:
        for i in range(6):  # joint i+1 turns about z_i, fixed in link i
            scene.draw_axis_line(vis[chain_path(i)]["a"], (0, 0, 0), (0, 0, 1),
                                 length=(0.9, 0.6, 0.45, 0.5, 0.3, 0.3)[i] * s)
    if frames:
        lengths = (0.5, 0.36, 0.36, 0.27, 0.34, 0.24, 0.2)  # unequal: 0/1 and 4/5 coincide
        for i, length in enumerate(lengths):
            draw_compact_frame(vis[chain_path(i)]["F"], length * s, index=str(i))
    if labels:
        _draw_dimensions(vis, dims)
    return vis


def puma560_joint_sweep(
    q: Sequence[float] = dh.PUMA560_SHOWN_Q,
    dimensions: Mapping[str, float] | None = None,
    amplitude: float | Sequence[float] = math.pi / 4,
    seconds_per_joint: float = 2.5,
    **scene_options,
) -> meshcat.Visualizer:
    """:func:`puma560_scene` plus a looping animation that moves one joint at a time.

    Joint ``i`` swings ``q_i -> q_i + amplitude -> q_i - amplitude -> q_i`` while the others
    rest at ``q``; joints 1..6 take turns. Each keyframe is a pure rotation of one joint node,
    less than 180 deg from the previous one, so the viewer's quaternion interpolation is exact
    and frames and distances ride along with their links. Every track spans the whole loop
    (each meshcat clip loops on its own duration).

    Parameters
    ----------
    amplitude
        Swing of each joint (rad), one number or six; each in (0, pi/2].
    seconds_per_joint
        Duration of one joint's swing.

    Example
    -------
    >>> import umsgpack
    >>> vis = puma560_joint_sweep(frames=False, labels=False)
    >>> anim = umsgpack.unpackb(vis.window.commands()[-1])["animations"]
    >>> sorted(a["path"].rsplit("/", 1)[-1] for a in anim)
    ['1', '2', '3', '4', '5', '6']
    >>> {a["clip"]["tracks"][0]["keys"][-1]["time"] for a in anim}   # one common loop
    {24}
    """
    amps = np.broadcast_to(np.asarray(amplitude, dtype=float), (6,))
    if not np.all((amps > 0) & (amps <= math.pi / 2)):
        raise ValueError(f"amplitude must be in (0, pi/2] rad, got {amplitude!r}")
    if not (isinstance(seconds_per_joint, int | float) and seconds_per_joint > 0):
        raise ValueError(f"seconds_per_joint must be positive, got {seconds_per_joint!r}")
    vis = puma560_scene(q, dimensions, **scene_options)
    table = dh.puma560_exam_table(*(_dimensions(dimensions)[k] for k in "ABCDE"))
    values = [float(v) for v in q]
    # Four keyframes per swing (rest, +amp, -amp, rest), two amplitudes apart at most.
    steps = (0.0, 1.0, 0.0, -1.0)
    per_joint = len(steps)
    total = 6 * per_joint
    timeline: list[dict[str, np.ndarray]] = [{} for _ in range(total + 1)]
    for i, row in enumerate(table):
        path = joint_path(i + 1)
        rest = joint_motion(row, values[i])
        timeline[0][path] = rest
        timeline[total][path] = rest
        for k, step in enumerate(steps):
            timeline[i * per_joint + k][path] = joint_motion(row, values[i] + step * amps[i])
        timeline[(i + 1) * per_joint][path] = rest
    scene.animate(vis, timeline, fps=per_joint / seconds_per_joint)
    return vis


# ---------------------------------------------------------------------------- tables


def angle_text(x: float, unit: str = "π") -> str:
    """An angle as a readable multiple of pi when it is one (to 1e-9), else 4 decimals.

    >>> angle_text(-np.pi / 2), angle_text(np.pi), angle_text(0.0), angle_text(3 * np.pi / 4)
    ('−π/2', 'π', '0', '3π/4')
    >>> angle_text(0.1234567)
    '0.1235'
    """
    for den in (1, 2, 3, 4, 6, 8, 12):
        num = round(x * den / math.pi)
        if abs(x - num * math.pi / den) < 1e-9:
            if num == 0:
                return "0"
            sign = "−" if num < 0 else ""
            k = abs(num)
            head = unit if k == 1 else f"{k}{unit}"
            return sign + (head if den == 1 else f"{head}/{den}")
    return f"{x:.4f}".replace("-", "−")


def _html_table(header: Sequence[str], rows: Sequence[Sequence[str]], caption: str) -> str:
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return (f'<table class="table dh-table"><caption>{html.escape(caption)}</caption>'
            f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


def dh_check_html(checks: Sequence[dh.LinkCheck]) -> str:
    """The two DH rules for every link (from :func:`solutions.dh.check_dh_assignment`) as HTML.

    >>> table = dh.puma560_exam_table(**dh.PUMA560_DIMENSIONS)
    >>> checks = dh.check_dh_assignment(dh.link_frames(table, dh.PUMA560_SHOWN_Q))
    >>> out = dh_check_html(checks)
    >>> out.count("<tr>"), out.count("✔")
    (7, 12)
    """
    rows = []
    for c in checks:
        i = c.link
        distance = "parallel" if not math.isfinite(c.distance) else f"{c.distance:.1e} m"
        rows.append([
            str(i),
            f"{'✔' if c.x_orthogonal_to_prev_z else '✘'} (|x{i}·z{i - 1}| = "
            f"{c.orthogonality_error:.1e})",
            f"{'✔' if c.x_meets_prev_z else '✘'} (distance {distance})",
            html.escape(c.message),
        ])
    header = ["link i", "x<sub>i</sub> ⟂ z<sub>i−1</sub>", "x<sub>i</sub> meets z<sub>i−1</sub>",
              "verdict"]
    return _html_table(header, rows, "DH rules, link by link")


def dh_table_html(
    table: dh.DHTable,
    q: Sequence[float],
    names: Mapping[str, float] | None = None,
    caption: str = "DH table",
) -> str:
    """A DH table with its joint values as HTML, naming lengths that equal a given distance.

    ``names`` maps a letter to a length (e.g. ``PUMA560_DIMENSIONS``): an entry equal to one of
    them (to 1e-9 m) is shown as ``A = 0.4318``, with a sign when it is the negative.

    >>> table = dh.puma560_exam_table(**dh.PUMA560_DIMENSIONS)
    >>> out = dh_table_html(table, dh.PUMA560_SHOWN_Q, dh.PUMA560_DIMENSIONS)
    >>> "A = 0.4318" in out, "−π/2" in out, out.count("<tr>")
    (True, True, 7)
    """
    values = [float(v) for v in q]
    if len(values) != len(table):
        raise ValueError(f"the DH table has {len(table)} rows but q has {len(values)} values")

    def length(x: float) -> str:
        x = float(x)
        for key, value in (names or {}).items():
            if abs(abs(x) - value) < 1e-9 and x != 0:
                return f"{'−' if x < 0 else ''}{key} = {x:.4f}".replace("= -", "= −")
        return "0" if abs(x) < 1e-12 else f"{x:.4f}".replace("-", "−")

    rows = []
    for i, (row, value) in enumerate(zip(table, values, strict=True), start=1):
        theta = angle_text(float(row.theta) + value) if row.joint == "R" else angle_text(row.theta)
        d = length(float(row.d) + value) if row.joint == "P" else length(row.d)
        rows.append([str(i), angle_text(float(row.alpha)), length(row.a), d, theta, row.joint])
    header = ["i", "α<sub>i</sub> (rad)", "a<sub>i</sub> (m)", "d<sub>i</sub> (m)",
              "θ<sub>i</sub> (rad)", "joint"]
    return _html_table(header, rows, caption)
