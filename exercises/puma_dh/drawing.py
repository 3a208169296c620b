"""The drawing a student judges: the Puma 560 in their configuration with the frames 0..6 as
drawn (correct, or with one planted error), as a picture for the notebook and the exam sheet
and as the site's interactive 3D scene beside the released notebook.

Rendered in the grader at release time, so the student's notebook holds no drawing code and no
number that would give the configuration or the verdict away.
"""

from __future__ import annotations

import html as html_lib
import io
from collections.abc import Sequence

import numpy as np

from solutions import dh, scene
from solutions.figures.puma_dh import fitted_view, puma560_scene

#: The interactive 3D scene's file name beside each student's notebook.
SCENE_FILE = "configuration.html"
#: The picture's name, as the notebook's scene cell and the exam sheet refer to it.
PICTURE = "configuration.png"
#: Two views of the picture: (elevation, azimuth) in degrees.
VIEWS = ((22, -58), (8, 28))


def frames_at(q: Sequence[float]) -> list[np.ndarray]:
    """Frames 0..6 of the exam's table at the real Puma dimensions, as 4x4 float arrays.

    >>> np.round(frames_at(dh.PUMA560_SHOWN_Q)[6][:3, 3], 5).tolist()  # the flange, -D, A+B, E
    [-0.15005, 0.91985, 0.0203]
    """
    table = dh.puma560_exam_table(**dh.PUMA560_DIMENSIONS)
    return [np.asarray(T, dtype=float) for T in dh.link_frames(table, list(q))]


def joint_axes(q: Sequence[float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """The robot's joint axes 1..6 at ``q``: the z lines of its correct frames 0..5."""
    return [(T[:3, 3], T[:3, 2]) for T in frames_at(q)[:-1]]


def _dimensions(frames: list[np.ndarray]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Where A..E lie on the robot (segments between points of the correct frames)."""
    d = dh.PUMA560_DIMENSIONS
    o = [T[:3, 3] for T in frames]
    shoulder_end = o[1] + d["D"] * frames[1][:3, 2]   # d2 = D along z1
    return {"D": (o[1], shoulder_end), "A": (shoulder_end, o[2]), "E": (o[2], o[3]),
            "B": (o[3], o[4]), "C": (o[5], o[6])}


def render_configuration(q: Sequence[float], shown: Sequence[np.ndarray] | None = None,
                         dpi: int = 90) -> bytes:
    """PNG bytes: two views of the arm (grey, to scale) with the frames as drawn and A..E.

    Axes are x red, y green, z blue; each frame's axes get their own length so that the labels
    of the crowded wrist frames 4, 5 and 6 do not fall on each other.

    >>> render_configuration(dh.PUMA560_SHOWN_Q)[:4]
    b'\\x89PNG'
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    correct = frames_at(q)
    drawn = [np.asarray(T, dtype=float) for T in (shown if shown is not None else correct)]
    fig = Figure(figsize=(12, 6))
    for k, (elev, azim) in enumerate(VIEWS):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        _draw_view(ax, correct, drawn)
        ax.view_init(elev=elev, azim=azim)
    fig.suptitle("Your drawing: frames 0..6 (x red, y green, z blue) and the distances A..E")
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.93, wspace=0.0)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _draw_view(ax, correct: list[np.ndarray], drawn: list[np.ndarray]) -> None:
    origins = np.array([T[:3, 3] for T in correct])
    ax.plot(*origins.T, color="0.55", lw=7, alpha=0.45, solid_capstyle="round")
    for i, T in enumerate(drawn):
        size = 0.09 + 0.025 * i  # a length per frame: labels of frames 4, 5, 6 stay apart
        for k, colour in enumerate("rgb"):
            end = T[:3, 3] + size * T[:3, k]
            ax.plot(*np.c_[T[:3, 3], end], color=colour, lw=2)
            ax.text(*(end + 0.012 * T[:3, k]), f"{'xyz'[k]}{i}", color=colour, fontsize=8)
    for name, (p0, p1) in _dimensions(correct).items():
        ax.plot(*np.c_[p0, p1], color="#7B1FA2", lw=1.2, ls="--")
        ax.text(*((p0 + p1) / 2 + np.array([0.0, 0.0, 0.035])), name, color="#7B1FA2",
                fontsize=10, fontweight="bold")
    span = np.ptp(origins, axis=0).max() / 2 + 0.15
    centre = origins.mean(axis=0)
    ax.set_box_aspect((1, 1, 1), zoom=1.05)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - span, c + span)
    ax.set_xlabel("x0 [m]")
    ax.set_ylabel("y0 [m]")
    ax.set_zlabel("z0 [m]")


def configuration_html(q: Sequence[float], shown: Sequence[np.ndarray] | None = None) -> str:
    """A standalone HTML page with the site's 3D scene of the Puma 560 at ``q``, the frames as
    drawn (meshcat, no network).

    >>> page = configuration_html(dh.PUMA560_SHOWN_Q)
    >>> page.startswith("<!DOCTYPE html>"), "http://" in page.split("<iframe")[0]
    (True, False)
    """
    drawn = None if shown is None else [np.asarray(T, dtype=float) for T in shown]
    view = fitted_view(drawn if drawn is not None else frames_at(q))  # a random pose, all in view
    vis = puma560_scene(list(q), drawn_frames=drawn, **view)
    caption = ("Your Puma 560 drawing: frames 0..6 (x red, y green, z blue), distances A..E. "
               "Drag to turn, scroll to zoom.")
    fragment = scene.scene_html(vis, height=620, caption=caption, standalone=True)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html_lib.escape(caption)}</title></head><body>{fragment}</body></html>\n")
