"""The common grasp result every planner returns.

Frames: ``world`` is the object's reference frame (its centre at the origin unless the planner says
otherwise); ``T_hand_to_world`` maps hand-frame points to world points (4x4, metres).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt

from graspprim.planners.errors import PlannerError


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


@dataclasses.dataclass
class Grasp:
    """A planned grasp.

    Attributes:
        planner: registry name of the planner that produced it.
        contacts_world: shape (k, 3), contact points in the world frame (m).
        normals_world: shape (k, 3), inward unit surface normals at the contacts (direction of a pushing
            finger force).
        T_hand_to_world: shape (4, 4), hand pose (homogeneous transform, m).
        quality: grasp quality indices (``q1``, ``q2``, ``q3``, ``w``, ``force_closure``, ...).
        extra: planner-specific results (JSON-serialisable values or numpy arrays).
    """

    planner: str
    contacts_world: np.ndarray
    normals_world: np.ndarray
    T_hand_to_world: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(4))
    quality: dict[str, Any] = dataclasses.field(default_factory=dict)
    extra: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        self.contacts_world = check_points(self.contacts_world, "contacts_world")
        self.normals_world = check_points(self.normals_world, "normals_world")
        if self.normals_world.shape != self.contacts_world.shape:
            raise PlannerError(
                f"normals_world has shape {self.normals_world.shape}, expected {self.contacts_world.shape}"
            )
        norms = np.linalg.norm(self.normals_world, axis=1)
        if len(norms) and np.any(norms < 1e-12):
            raise PlannerError("normals_world contains a zero vector")
        if len(norms):
            self.normals_world = self.normals_world / norms[:, None]
        self.T_hand_to_world = np.asarray(self.T_hand_to_world, dtype=np.float64)
        if self.T_hand_to_world.shape != (4, 4):
            raise PlannerError(f"T_hand_to_world must have shape (4, 4), got {self.T_hand_to_world.shape}")

    def to_json_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict (arrays become nested lists, NaN/inf become null)."""
        return {
            "planner": self.planner,
            "contacts_world": _jsonable(self.contacts_world),
            "normals_world": _jsonable(self.normals_world),
            "T_hand_to_world": _jsonable(self.T_hand_to_world),
            "quality": _jsonable(self.quality),
            "extra": _jsonable(self.extra),
        }


def check_points(points: npt.ArrayLike, name: str = "points") -> np.ndarray:
    """Return ``points`` as a float64 array of shape (k, 3), or raise naming ``name``.

    Raises:
        PlannerError: wrong shape or non-finite entries.
    """
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise PlannerError(f"{name} must have shape (k, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise PlannerError(f"{name} contains non-finite values")
    return arr


def T_hand_from_axes(origin: npt.ArrayLike, x_axis: npt.ArrayLike, z_axis: npt.ArrayLike) -> np.ndarray:
    """Build ``T_hand_to_world`` (4, 4) from an origin and two (not necessarily orthogonal) axes.

    Args:
        origin: shape (3,), hand origin in world (m).
        x_axis: shape (3,), approximate hand x axis in world.
        z_axis: shape (3,), hand z axis (approach / palm normal) in world.
    """
    z = np.asarray(z_axis, float)
    z = z / np.linalg.norm(z)
    x = np.asarray(x_axis, float) - np.dot(x_axis, z) * z
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.cross(z, [0.0, 1.0, 0.0])
    x = x / np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, np.asarray(origin, float)
    return T
