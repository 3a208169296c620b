"""``exam --seed S --out DIR``: a printable exam sheet with all four exercises on new numbers,
and its solution key, as Markdown and HTML.

The HTML is rendered with markdown-it-py and is self-contained (inline CSS, the Puma picture
as a data URI); maths is plain Unicode text, so nothing is loaded from anywhere.
"""

from __future__ import annotations

import base64
import math
from pathlib import Path

import sympy as sp

from .scene import render_configuration
from .variants import make_variant

STUDENT = "exam"
CSS = """body{font-family:Georgia,serif;max-width:46em;margin:2em auto;line-height:1.45}
table{border-collapse:collapse}td,th{border:1px solid #888;padding:.2em .6em}
code,pre{font-family:monospace}img{max-width:100%}
@media print{body{margin:0}h2{page-break-before:auto}}"""


def _pi(x: float) -> str:
    """An angle as a multiple of pi where it is one (quarter turns), else in rad.

    >>> _pi(-3 * math.pi / 4), _pi(0.0), _pi(1.0)
    ('-3π/4', '0', '1.0000 rad')
    """
    k = x / (math.pi / 4)
    if abs(k - round(k)) < 1e-9:
        k = round(k)
        if k == 0:
            return "0"
        frac = sp.Rational(k, 4)
        num = "" if abs(frac.p) == 1 else str(abs(frac.p))
        text = f"{num}π" + (f"/{frac.q}" if frac.q != 1 else "")
        return ("-" if k < 0 else "") + text
    return f"{x:.4f} rad"


def _exact(x: float) -> str:
    return str(sp.nsimplify(x, [sp.sqrt(2)], tolerance=1e-12)).replace("sqrt(2)", "√2")


def _matrix(rows: list[list[float]]) -> str:
    return "\n".join("    [" + ", ".join(f"{_exact(v):>10}" for v in r) + "]" for r in rows)


def sheet_and_key(seed: str) -> tuple[str, str, bytes]:
    """``(exam_md, key_md, puma_png)`` for the course seed ``seed``."""
    t, p, w, c = (make_variant(seed, a, STUDENT) for a in
                  ("transmission", "puma_dh", "workspace_3r", "cartesian_ik"))
    tp, wp, cp = t["params"], w["params"], c["params"]
    q_shown = p["params"]["q_shown"]
    exam = f"""# Robotics I — classroom test (variant {seed})

Convention: classical Denavit-Hartenberg, A_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i).

## Exercise 1 [6 points]: transmission of joint 2 of the Puma 560

The DC motor of joint 2 drives an idler through a bevel gear with reduction ratio
n_bg = {tp['n_bg']:g}; the idler drives the joint-2 axis through a spur gear whose wheels have
radii r_in = {100 * tp['r_in']:.2f} cm and r_out = {100 * tp['r_out']:.2f} cm.

a) The reduction ratio n_r of the complete transmission from motor 2 to link 2.
b) The rotor inertia is J_m = {tp['J_m']:g} kg·m². If the reduction ratio were optimal, what
   would the target inertia J_2 of the load (link 2) be?
c) The maximum rated motor torque is τ_m = {tp['tau_m']:g} N·m. With a) and b), neglecting
   dissipation, gravity and dynamic couplings, the maximum angular acceleration of link 2.

## Exercise 2 [6 points]: DH frames of the Puma 560

The picture shows the Puma 560 with its link frames in the configuration below; A..E are the
(positive) link distances. Verify that the frame assignment satisfies the DH convention and give
the DH table using A..E (with signs), and the joint values of the configuration shown.

![Puma 560 configuration](puma_configuration.png)

## Exercise 3 [6 points]: primary workspace of a planar 3R arm

A planar 3R arm with unlimited joint rotations has link lengths
l = ({', '.join(f'{v:g}' for v in wp['l'])}) m. Determine its primary workspace (inner and outer
radius; is there a hole?) and draw it.

## Exercise 4 [12 points]: inverse kinematics of a 3P-3R robot with spherical wrist

| i | α_i | a_i | d_i | θ_i |
|---|-----|-----|-----|-----|
| 1 | -π/2 | 0 | q1 | 0 |
| 2 | -π/2 | 0 | q2 | -π/2 |
| 3 | 0 | 0 | q3 | 0 |
| 4 | -π/2 | 0 | 0 | q4 |
| 5 | π/2 | 0 | 0 | q5 |
| 6 | 0 | 0 | d_TCP | q6 |

a) Given the desired TCP position and the orientation of frame 6, give a closed-form solution of
   the inverse kinematics. Is it unique?
b) For d_TCP = {cp['d_tcp']:g} m, p_d = ({', '.join(f'{v:g}' for v in cp['p_d'])}) m and

```
R_d =
{_matrix(cp['R_d'])}
```

   give the numerical value of all solutions q = (q1, ..., q6).
"""
    ta, wa = t["answers"], w["answers"]
    dh_rows = "\n".join(
        f"| {i} | {r[0]} | {r[1]} | {r[2]} | {r[3]} = {_pi(q)} |"
        for i, (r, q) in enumerate(zip(p["answers"]["dh"], q_shown, strict=True), start=1)
    )
    sols = "\n".join(
        "    q = (" + ", ".join([f"{s[0]:.4f}", f"{s[1]:.4f}", f"{s[2]:.4f}"]
                             + [_pi(v) for v in s[3:]]) + ")"
        for s in c["answers"]["solutions"]
    )
    key = f"""# Robotics I — solution key (variant {seed})

## Exercise 1
- a) n_r = n_bg · r_out / r_in = {ta['n_r']:.4f}
- b) J_2 = J_m · n_r² = {ta['J_2']:.4f} kg·m²
- c) |θ̈_2|max = τ_m / (2 · J_m · n_r) = {ta['ddtheta_2_max']:.4f} rad/s²

(Answers within 0.5 % are accepted, which covers rounding of intermediate results.)

## Exercise 2
The assignment is feasible (DH-consistent).

| i | α_i | a_i | d_i | θ_i (shown) |
|---|-----|-----|-----|-------------|
{dh_rows}

## Exercise 3
R_out = l1 + l2 + l3 = {wa['R_out']:g} m; R_in = max(0, l_max − (l_med + l_min)) =
{wa['R_in']:.4g} m: {'an annulus (there is a hole)' if wa['hole'] else 'a full disc (no hole)'}.

## Exercise 4
a) p_W = p − d_TCP·a = (q3, q2, q1) (unique); q5 = atan2(±√(r23² + r33²), r13);
q4 = atan2(−r23/s5, r33/s5), q6 = atan2(r12/s5, −r11/s5): two regular solutions; singular
when s5 = 0 (q5 = 0: only q4 + q6 determined; q5 = π: only q4 − q6).

b)
```
{sols}
```
"""
    return exam, key, render_configuration(q_shown, dpi=100)


def to_html(markdown: str, title: str, images: dict[str, bytes]) -> str:
    """Self-contained HTML (images inlined as data URIs)."""
    from markdown_it import MarkdownIt

    body = MarkdownIt("commonmark").enable("table").render(markdown)
    for name, data in images.items():
        body = body.replace(f'src="{name}"',
                            f'src="data:image/png;base64,{base64.b64encode(data).decode()}"')
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title}</title><style>{CSS}</style></head><body>\n{body}</body></html>\n")


def write_exam(seed: str, out: Path | str) -> list[Path]:
    """Write exam.md, exam.html, key.md, key.html (and the picture) into ``out``."""
    if not str(seed).strip():
        raise ValueError("--seed must not be empty")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exam, key, png = sheet_and_key(str(seed))
    files = {
        "exam.md": exam,
        "exam.html": to_html(exam, "Robotics I — exam", {"puma_configuration.png": png}),
        "key.md": key,
        "key.html": to_html(key, "Robotics I — solution key", {}),
    }
    (out / "puma_configuration.png").write_bytes(png)
    paths = [out / "puma_configuration.png"]
    for name, text in files.items():
        (out / name).write_text(text)
        paths.append(out / name)
    return paths
