"""The object frame: an oriented bounding box centred on the object with axes normal to its faces.

Paper 004 (Sec. IV-A) puts a Cartesian frame at the centre of the object's oriented bounding box, axes
perpendicular to its faces. Because the hand approaches top-down and the object rests on the table, the box
used here is *upright*: its third axis is the up direction (the supporting plane's normal when one was
removed, else ``up_world``), and its two horizontal axes come from the minimum-area rectangle of the points
projected on the horizontal plane (rotating calipers on the 2-D convex hull). A free 3-D box
(``method="open3d"``, open3d's minimal OBB) is also available; its axis closest to up is then taken as the
vertical one. On a single partial view the free box tends to tilt, which is why upright is the default.

When a supporting plane is known, the box's bottom is put on it (the object rests there; its lowest few
millimetres were removed with the plane).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from graspprim.features.errors import SegmentationError

_ANGLE_RES = np.radians(0.05)
_MAX_HULL = 400


@dataclass(frozen=True)
class ObjectFrame:
    """Pose and extents of the object's box.

    Attributes:
        R_object_to_world: rotation, shape (3, 3); columns are the object axes in world coordinates,
            column 2 is up (the hand approaches along -column 2).
        center_world: box centre, shape (3,) (m).
        extents: full box extents along the three object axes, shape (3,) (m).
    """

    R_object_to_world: np.ndarray
    center_world: np.ndarray
    extents: np.ndarray

    def points_object_from_world(self, points_world: np.ndarray) -> np.ndarray:
        """Express world points (N, 3) in the object frame, shape (N, 3) (m)."""
        return (points_world - self.center_world) @ self.R_object_to_world

    def points_world_from_object(self, points_object: np.ndarray) -> np.ndarray:
        """Express object-frame points (N, 3) in the world frame, shape (N, 3) (m)."""
        return points_object @ self.R_object_to_world.T + self.center_world

    def to_open3d(self):  # noqa: ANN201 - open3d is imported lazily
        """The box as an ``open3d.geometry.OrientedBoundingBox`` (for viewing or export)."""
        import open3d as o3d

        return o3d.geometry.OrientedBoundingBox(self.center_world, self.R_object_to_world, self.extents)


def _horizontal_basis(up: np.ndarray) -> np.ndarray:
    """Any right-handed pair (a, b) with a x b = up, shape (3, 2)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = helper - (helper @ up) * up
    a /= np.linalg.norm(a)
    return np.stack([a, np.cross(up, a)], axis=1)


def min_area_rectangle(points_2d: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Minimum-area enclosing rectangle of 2-D points by rotating calipers.

    Args:
        points_2d: shape (N, 2).

    Returns:
        ``(angle, center, extents)``: the rectangle's first axis angle (rad), its centre (2,) and its side
        lengths (2,), longer side first.
    """
    try:
        hull = points_2d[ConvexHull(points_2d).vertices]
    except (QhullError, ValueError):  # collinear or too few points: fall back to PCA of the points
        centred = points_2d - points_2d.mean(axis=0)
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        hull = points_2d
        angles = np.array([np.arctan2(vt[0, 1], vt[0, 0])])
    else:
        edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
        angles = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
        if angles.shape[0] > _MAX_HULL:  # a round object's hull has thousands of edges: merge to 0.05 deg
            angles = np.unique(np.round(angles / _ANGLE_RES)) * _ANGLE_RES
    angle = _best_angle(hull, angles)
    cos, sin = np.cos(angle), np.sin(angle)
    along_u = hull[:, 0] * cos + hull[:, 1] * sin
    along_v = -hull[:, 0] * sin + hull[:, 1] * cos
    mid_u = 0.5 * (along_u.max() + along_u.min())
    mid_v = 0.5 * (along_v.max() + along_v.min())
    center = np.array([mid_u * cos - mid_v * sin, mid_u * sin + mid_v * cos])
    extents = np.array([np.ptp(along_u), np.ptp(along_v)])
    if extents[1] > extents[0] + 1e-12:
        angle += np.pi / 2
        extents = extents[::-1].copy()
    return angle, center, extents


def _best_angle(hull: np.ndarray, angles: np.ndarray) -> float:
    """The angle of ``angles`` (K,) whose rectangle around ``hull`` (H, 2) has the least area."""
    if hull.shape[0] > _MAX_HULL:  # score on an even subsample; the caller measures with all vertices
        hull = hull[np.linspace(0, hull.shape[0] - 1, _MAX_HULL).astype(int)]
    cos, sin = np.cos(angles), np.sin(angles)
    # Coordinates of every hull point along each candidate rectangle's axes: (K, H).
    along_u = hull[:, 0][None, :] * cos[:, None] + hull[:, 1][None, :] * sin[:, None]
    along_v = -hull[:, 0][None, :] * sin[:, None] + hull[:, 1][None, :] * cos[:, None]
    span_u = along_u.max(axis=1) - along_u.min(axis=1)
    span_v = along_v.max(axis=1) - along_v.min(axis=1)
    return float(angles[int(np.argmin(span_u * span_v))])


def upright_frame(
    points_world: np.ndarray, up_world: np.ndarray, support_height: float | None = None
) -> ObjectFrame:
    """Upright oriented bounding box of an object cloud.

    Args:
        points_world: object points, shape (N, 3) (m).
        up_world: unit up vector, shape (3,); becomes the object z axis.
        support_height: height (``up . x``) of the plane the object rests on, if known (m).

    Returns:
        The object frame; x is the longer horizontal side, y = up x x.

    Raises:
        SegmentationError: if the points are degenerate (all at one height and one spot).
    """
    up = up_world / np.linalg.norm(up_world)
    basis = _horizontal_basis(up)
    points_2d = points_world @ basis
    heights = points_world @ up
    angle, center_2d, extents_2d = min_area_rectangle(points_2d)
    axis_x = basis @ np.array([np.cos(angle), np.sin(angle)])
    axis_x = axis_x / np.linalg.norm(axis_x)
    axis_y = np.cross(up, axis_x)
    z_low = float(heights.min()) if support_height is None else min(float(support_height), float(heights.min()))
    z_high = float(heights.max())
    if z_high - z_low <= 0 and extents_2d.max() <= 0:
        raise SegmentationError("the object cloud is degenerate: all points coincide")
    center_world = basis @ center_2d + up * 0.5 * (z_low + z_high)
    R = np.stack([axis_x, axis_y, up], axis=1)
    return ObjectFrame(R, center_world, np.array([extents_2d[0], extents_2d[1], z_high - z_low]))


def open3d_frame(
    points_world: np.ndarray, up_world: np.ndarray, support_height: float | None = None
) -> ObjectFrame:
    """Free 3-D minimal oriented bounding box (open3d); its axis nearest to up becomes the object z.

    Args:
        points_world: object points, shape (N, 3) (m).
        up_world: unit up vector, shape (3,).
        support_height: height of the supporting plane, if known (m); extends the box down to it.

    Returns:
        The object frame (right-handed, z the box axis closest to up, pointing up).
    """
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points_world))
    obb = cloud.get_minimal_oriented_bounding_box(robust=True)
    R = np.asarray(obb.R, dtype=float).copy()
    k = int(np.argmax(np.abs(R.T @ up_world)))
    z = R[:, k] * np.sign(R[:, k] @ up_world)
    others = [i for i in range(3) if i != k]
    x = R[:, others[0]]
    R_new = np.stack([x, np.cross(z, x), z], axis=1)
    local = (points_world - np.asarray(obb.center)) @ R_new
    lo, hi = local.min(axis=0), local.max(axis=0)
    if support_height is not None:
        lo[2] = min(lo[2], support_height - float(np.asarray(obb.center) @ z))
    center_world = np.asarray(obb.center) + R_new @ (0.5 * (lo + hi))
    return ObjectFrame(R_new, center_world, hi - lo)


def object_frame(
    points_world: np.ndarray,
    up_world: np.ndarray,
    support_height: float | None = None,
    method: str = "upright",
) -> ObjectFrame:
    """Dispatch to :func:`upright_frame` (``"upright"``) or :func:`open3d_frame` (``"open3d"``)."""
    if method == "upright":
        return upright_frame(points_world, up_world, support_height)
    if method == "open3d":
        return open3d_frame(points_world, up_world, support_height)
    raise SegmentationError(f"unknown object-frame method {method!r}; valid: 'upright', 'open3d'")
