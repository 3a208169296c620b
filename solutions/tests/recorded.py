"""Readers of a recorded scene's commands, shared by the scene and figure tests."""

import numpy as np
import umsgpack


def commands(vis) -> list[dict]:
    """The recorded meshcat commands of a scene, decoded from msgpack."""
    return [umsgpack.unpackb(b) for b in vis.window.commands()]


def transforms(vis) -> dict[str, np.ndarray]:
    """Last set_transform matrix of every path (meshcat sends column-major)."""
    out = {}
    for c in commands(vis):
        if c["type"] == "set_transform":
            out[c["path"]] = np.array(c["matrix"], dtype=float).reshape(4, 4).T
    return out


def composed(mats: dict[str, np.ndarray], path: str) -> np.ndarray:
    """The pose of ``path`` (below ``/meshcat``): the product of its ancestors' transforms."""
    T = np.eye(4)
    parts = path.split("/")
    for k in range(1, len(parts) + 1):
        T = T @ mats.get("/meshcat/" + "/".join(parts[:k]), np.eye(4))
    return T
