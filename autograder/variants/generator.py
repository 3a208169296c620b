"""Random, plausible, well-conditioned parameters for each assignment, and their answer keys.

Inputs are rounded to what the notebook and the exam sheet print BEFORE the answers are
computed, so the key is exact for the numbers the student sees. Bad draws (near-singular
wrists, degenerate links, implausible gears) are rejected and redrawn from the same stream.
"""

from __future__ import annotations

import functools
import hashlib
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sp

from solutions import cartesian_ik, dh, transmission, workspace

from ..assignments import get

#: Bump when a generator changes; released variants keep the version they were made with.
GENERATOR_VERSION = 1
#: The fixed public variant of the practice notebooks on the site.
PRACTICE_SEED = "public-practice"
PRACTICE_STUDENT = "practice"
#: Attempts before a generator gives up (a bug, never hit in practice: ~1-3 draws suffice).
MAX_DRAWS = 1000

#: The exam's DH table of the Puma 560 (Table 2), as the strings a student writes.
PUMA_DH_STRINGS = [
    ["-pi/2", "0", "0", "q1"],
    ["0", "A", "D", "q2"],
    ["-pi/2", "E", "0", "q3"],
    ["-pi/2", "0", "B", "q4"],
    ["pi/2", "0", "0", "q5"],
    ["0", "0", "C", "q6"],
]


class BadVariant(ValueError):
    """A draw that must not be given to a student (the message says why)."""


def variant_rng(
    course_seed: str, assignment: str, student: str, version: int
) -> np.random.Generator:
    """A numpy Generator from a stable hash of the four inputs (same on every machine).

    >>> variant_rng("s", "puma_dh", "bob", 1).integers(1000)
    np.int64(...)
    """
    key = f"{course_seed}\x1f{assignment}\x1f{student}\x1f{version}".encode()
    return np.random.default_rng(int.from_bytes(hashlib.sha256(key).digest()[:16], "big"))


# ---------------------------------------------------------------- transmission
def _draw_transmission(rng: np.random.Generator) -> dict[str, Any]:
    r_in = round(float(rng.uniform(0.008, 0.025)), 4)  # printed to 0.1 mm
    params = {
        "n_bg": round(float(rng.uniform(4.0, 16.0)), 2),
        "r_in": r_in,
        "r_out": round(r_in * float(rng.uniform(3.0, 12.0)), 4),
        "J_m": round(float(rng.uniform(0.5, 5.0)), 1) * 1e-4,
        "tau_m": round(float(rng.uniform(0.1, 1.5)), 2),
    }
    params["J_m"] = round(params["J_m"], 6)
    if params["r_out"] / params["r_in"] < 2.5 or params["r_out"] > 0.2:
        raise BadVariant("implausible spur gear")
    n_r = transmission.reduction_ratio(params["n_bg"], params["r_in"], params["r_out"])
    if not 20.0 <= n_r <= 250.0:
        raise BadVariant(f"implausible reduction ratio {n_r:.1f}")
    return params


def _key_transmission(p: dict[str, Any]) -> dict[str, Any]:
    n_r = float(transmission.reduction_ratio(p["n_bg"], p["r_in"], p["r_out"]))
    return {
        "n_r": n_r,
        "J_2": float(transmission.optimal_load_inertia(p["J_m"], n_r)),
        "ddtheta_2_max": float(transmission.max_link_acceleration(p["tau_m"], p["J_m"], n_r)),
    }


# ---------------------------------------------------------------- puma_dh
def _quarter(rng: np.random.Generator, choices: list[int]) -> float:
    return float(int(rng.choice(choices)) * math.pi / 4)


def _draw_puma(rng: np.random.Generator) -> dict[str, Any]:
    q = [
        _quarter(rng, [-3, -2, -1, 0, 1, 2, 3, 4]),
        _quarter(rng, [-2, -1, 0, 1, 2]),
        _quarter(rng, [-3, -2, -1, 0, 1]),
        _quarter(rng, [-3, -2, -1, 0, 1, 2, 3, 4]),
        _quarter(rng, [-3, -2, -1, 1, 2, 3]),  # never 0 or pi: wrist singular, q4/q6 unreadable
        _quarter(rng, [-3, -2, -1, 0, 1, 2, 3, 4]),
    ]
    _check_puma(q)
    return {"q_shown": q}


def _check_puma(q: list[float]) -> None:
    if abs(math.sin(q[4])) < 0.5:
        raise BadVariant("wrist singular or nearly so (|sin q5| < 0.5)")
    table = dh.puma560_exam_table(**dh.PUMA560_DIMENSIONS)
    frames = dh.link_frames(table, q)
    wrist = np.asarray(frames[5], dtype=float)[:3, 3]
    if math.hypot(wrist[0], wrist[1]) < 0.1:
        raise BadVariant("shoulder singularity: wrist centre near the base axis")
    if wrist[2] < -0.3:
        raise BadVariant("arm folded below the base: an implausible picture")


def _key_puma(p: dict[str, Any]) -> dict[str, Any]:
    return {"dh": [row[:] for row in PUMA_DH_STRINGS], "q": [float(x) for x in p["q_shown"]]}


# ---------------------------------------------------------------- workspace_3r
def _draw_workspace(rng: np.random.Generator) -> dict[str, Any]:
    hole = bool(rng.random() < 0.5)  # both cases across any class of more than a few
    for _ in range(MAX_DRAWS):
        lengths = [round(0.05 * int(rng.integers(3, 25)), 2) for _ in range(3)]
        s = sorted(lengths)
        margin = s[2] - s[0] - s[1]  # > 0: hole of radius margin
        if s[0] < 0.15:
            continue  # degenerate: a link too short to draw
        if (hole and margin >= 0.1) or (not hole and margin <= -0.1):
            return {"l": lengths}
    raise BadVariant("no workspace variant found")


def _key_workspace(p: dict[str, Any]) -> dict[str, Any]:
    R_in, R_out = workspace.planar_radii(p["l"])
    return {"R_in": float(R_in), "R_out": float(R_out), "hole": bool(R_in > 0)}


# ---------------------------------------------------------------- cartesian_ik
@functools.lru_cache(maxsize=512)
def exact_rotation(k4: int, k5: int, k6: int) -> sp.Matrix:
    """0R6 of the 3P-3R robot for wrist angles ``k*pi/4`` (exact entries like ``-sqrt(2)/2``).

    >>> exact_rotation(0, 2, 0)[0, 2]
    0
    """
    q = [sp.pi * k / 4 for k in (k4, k5, k6)]
    T = cartesian_ik.forward_kinematics([0, 0, 0, *q], sp.Integer(1))
    return sp.Matrix(T)[:3, :3].applyfunc(sp.nsimplify)


def _draw_cartesian(rng: np.random.Generator) -> dict[str, Any]:
    k4 = int(rng.choice([-3, -2, -1, 0, 1, 2, 3, 4]))
    k5 = int(rng.choice([-3, -2, -1, 1, 2, 3]))
    k6 = int(rng.choice([-3, -2, -1, 0, 1, 2, 3, 4]))
    R = exact_rotation(k4, k5, k6)
    R_d = [[float(v) for v in R.row(i)] for i in range(3)]
    params = {
        "d_tcp": round(float(rng.uniform(0.05, 0.3)), 2),
        "p_d": [round(float(rng.uniform(0.5, 6.0)), 1) for _ in range(3)],
        "R_d": R_d,
    }
    if cartesian_ik.wrist_singularity_measure(np.array(R_d)) < 0.3:
        raise BadVariant("wrist singular or nearly so")
    sols = cartesian_ik.cartesian_3p3r_ik(params["p_d"], R_d, params["d_tcp"])
    if len(sols) != 2 or np.allclose(sols[0].q, sols[1].q, atol=1e-3):
        raise BadVariant("the two solutions coincide")
    if min(sols[0].q[:3]) < 0.1:
        raise BadVariant("a prismatic joint near its zero stop")
    return params


def _key_cartesian(p: dict[str, Any]) -> dict[str, Any]:
    sols = cartesian_ik.cartesian_3p3r_ik(p["p_d"], p["R_d"], p["d_tcp"])
    return {"solutions": [[float(v) for v in s.q] for s in sols]}


_GENERATORS: dict[int, dict[str, tuple[Callable, Callable]]] = {
    1: {
        "transmission": (_draw_transmission, _key_transmission),
        "puma_dh": (_draw_puma, _key_puma),
        "workspace_3r": (_draw_workspace, _key_workspace),
        "cartesian_ik": (_draw_cartesian, _key_cartesian),
    }
}


def answer_key(assignment: str, params: dict[str, Any], version: int = GENERATOR_VERSION) -> dict:
    """The reference answers for ``params`` (from the solvers; JSON-plain).

    >>> answer_key("transmission", transmission.EXAM)["n_r"]
    107.41...
    """
    get(assignment)
    return _GENERATORS[version][assignment][1](params)


def make_variant(
    course_seed: str, assignment: str, student: str, version: int = GENERATOR_VERSION
) -> dict[str, Any]:
    """The variant of ``student`` for ``assignment`` (parameters and answer key).

    >>> make_variant("s", "transmission", "x")["params"]["n_bg"] > 1
    True
    """
    get(assignment)
    if version not in _GENERATORS:
        raise ValueError(f"unknown generator version {version}; known: {sorted(_GENERATORS)}")
    if not str(student).strip():
        raise ValueError("the student id is empty")
    draw, key = _GENERATORS[version][assignment]
    rng = variant_rng(str(course_seed), assignment, str(student), version)
    for _ in range(MAX_DRAWS):
        try:
            params = draw(rng)
        except BadVariant:
            continue
        return {
            "assignment": assignment,
            "student": str(student),
            "generator_version": version,
            "params": params,
            "answers": key(params),
        }
    raise RuntimeError(f"no acceptable {assignment} variant after {MAX_DRAWS} draws")


def exam_variant(assignment: str) -> dict[str, Any]:
    """The exam's own numbers as a variant (what the source notebooks hold)."""
    if assignment == "transmission":
        params: dict[str, Any] = dict(transmission.EXAM)
    elif assignment == "puma_dh":
        params = {"q_shown": [float(x) for x in dh.PUMA560_SHOWN_Q]}
    elif assignment == "workspace_3r":
        params = {"l": [1.0, 0.4, 0.3]}
    else:
        params = {
            "d_tcp": float(cartesian_ik.EXAM_D_TCP),
            "p_d": [float(x) for x in cartesian_ik.EXAM_P_D],
            "R_d": [[float(v) for v in row] for row in cartesian_ik.EXAM_R_D],
        }
    return {
        "assignment": assignment,
        "student": "exam",
        "generator_version": GENERATOR_VERSION,
        "params": params,
        "answers": answer_key(assignment, params),
    }
