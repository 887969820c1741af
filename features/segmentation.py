"""Separating the object from a scene cloud: supporting-plane removal (RANSAC) and clustering.

The input carries no flags: it may be a full view (table + object) or an already segmented object. A plane
found by RANSAC is removed only if it *supports* the object:

1. its normal is within ``max_plane_tilt_deg`` of ``up_world`` (it is horizontal-ish);
2. it holds at least ``min_plane_fraction`` of the points;
3. the points clearly off it (farther than max(``keep_above``, 4 sigma), sigma the robust spread of the
   points near it, i.e. beyond its noise) lie above it (an object's own top face has the rest of the
   object *below* it);
4. at least ``min_beyond_fraction`` of its inliers lie outside the footprint of the remaining points,
   i.e. the plane extends beyond the object (an object's bottom-like face would not).

RANSAC scores hypotheses by MSAC (truncated squared residuals), so a plane slicing diagonally through a
thin object does not beat its face. The object is then the largest 26-connected component of a voxel
occupancy grid of what is left, which also drops isolated noise. Everything is NumPy/SciPy and seeded:
the same cloud gives the same result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from graspprim.features.config import SegmentationConfig
from graspprim.features.errors import SegmentationError


@dataclass(frozen=True)
class SupportPlane:
    """A removed supporting plane ``normal . x = offset`` in the world frame.

    Attributes:
        normal: unit normal, shape (3,), pointing from the plane towards the object.
        offset: plane offset (m).
        n_inliers: points within ``plane_distance`` of it.
        noise_sigma: robust standard deviation of the points near the plane (m), the sensor noise.
        cut_height: points up to this height above the plane were removed with it, max(``keep_above``,
            4 ``noise_sigma``) (m).
    """

    normal: np.ndarray
    offset: float
    n_inliers: int
    noise_sigma: float = 0.0
    cut_height: float = 0.0

    def height_of(self, points_world: np.ndarray) -> np.ndarray:
        """Signed distance of points (N, 3) above the plane (m), shape (N,)."""
        return points_world @ self.normal - self.offset


@dataclass(frozen=True)
class Segmentation:
    """Result of :func:`segment_object`.

    Attributes:
        points_object: the object cluster, shape (M, 3), world frame (m).
        plane: the removed supporting plane, or ``None`` if the cloud had none.
        n_input: number of input points.
    """

    points_object: np.ndarray
    plane: SupportPlane | None
    n_input: int


def _fit_plane_ransac(points: np.ndarray, config: SegmentationConfig) -> tuple[np.ndarray, float] | None:
    """Best plane by vectorised RANSAC (MSAC scoring) on a subsample, refit by least squares on its inliers."""
    rng = np.random.default_rng(config.seed)
    n = points.shape[0]
    sample = points if n <= config.plane_sample else points[rng.choice(n, config.plane_sample, replace=False)]
    triples = sample[rng.integers(0, sample.shape[0], size=(config.plane_iterations, 3))]  # (K, 3, 3)
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    valid = norms > 1e-12
    if not valid.any():
        return None
    normals = normals[valid] / norms[valid, None]
    offsets = np.einsum("ij,ij->i", normals, triples[valid, 0])
    # MSAC score (truncated squared residuals): a plane cutting diagonally through a thin object has more
    # points within the threshold than the object's own face, but spread over it, and loses.
    residual2 = np.square(sample @ normals.T - offsets)
    cost = np.minimum(residual2, config.plane_distance**2).sum(axis=0)
    best = int(np.argmin(cost))
    normal, offset = normals[best], offsets[best]
    inliers = np.abs(points @ normal - offset) < config.plane_distance
    if inliers.sum() < 3:
        return None
    inlier_points = points[inliers]
    centroid = inlier_points.mean(axis=0)
    _, _, vt = np.linalg.svd(inlier_points[:: max(1, inlier_points.shape[0] // 5000)] - centroid, full_matrices=False)
    normal = vt[2]
    return normal, float(normal @ centroid)


def _plane_basis(normal: np.ndarray) -> np.ndarray:
    """Two unit vectors spanning the plane orthogonal to ``normal``, shape (3, 2)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(normal, u)], axis=1)


def find_support_plane(
    points_world: np.ndarray, up_world: np.ndarray, config: SegmentationConfig
) -> SupportPlane | None:
    """Find the plane the object rests on, if the cloud contains one.

    Args:
        points_world: shape (N, 3), metres.
        up_world: unit world up, shape (3,).
        config: segmentation parameters.

    Returns:
        The supporting plane (normal oriented towards the object), or ``None``.
    """
    return _support_plane_and_heights(points_world, up_world, config)[0]


def _support_plane_and_heights(
    points_world: np.ndarray, up_world: np.ndarray, config: SegmentationConfig
) -> tuple[SupportPlane | None, np.ndarray | None]:
    """:func:`find_support_plane` plus the heights of all points above the plane found (or ``None``)."""
    fit = _fit_plane_ransac(points_world, config)
    if fit is None:
        return None, None
    normal, offset = fit
    if normal @ up_world < 0:
        normal, offset = -normal, -offset
    if normal @ up_world < np.cos(np.radians(config.max_plane_tilt_deg)):
        return None, None
    height = points_world @ normal - offset
    inliers = np.abs(height) < config.plane_distance
    n_inliers = int(inliers.sum())
    if n_inliers < config.min_plane_fraction * points_world.shape[0]:
        return None, None
    # Depth noise of the plane: robust spread of the points near it; beyond 4 sigma is "clearly off".
    near = np.abs(height) < 4 * config.keep_above
    sigma = 1.4826 * float(np.median(np.abs(height[near])))
    cut = max(config.keep_above, 4 * sigma)
    clear = np.abs(height) > cut  # clearly off the plane, not its noise
    above = height[clear] > 0
    if above.sum() < 3 or above.mean() < 0.9:  # the rest is not on top of it: an object's own face
        return None, None
    basis = _plane_basis(normal)
    object_2d = points_world[clear][above] @ basis
    plane_2d = points_world[inliers][:: max(1, n_inliers // 5000)] @ basis
    margin = 2 * config.plane_distance
    lo, hi = object_2d.min(axis=0) - margin, object_2d.max(axis=0) + margin
    outside = ((plane_2d < lo) | (plane_2d > hi)).any(axis=1)
    if outside.mean() < config.min_beyond_fraction:  # does not extend beyond the object
        return None, None
    plane = SupportPlane(normal=normal, offset=float(offset), n_inliers=n_inliers, noise_sigma=sigma, cut_height=cut)
    return plane, height


def largest_cluster(points_world: np.ndarray, voxel: float) -> np.ndarray:
    """Boolean mask of the points in the largest 26-connected voxel component.

    Args:
        points_world: shape (N, 3), metres.
        voxel: voxel edge (m).

    Returns:
        Mask, shape (N,).
    """
    index = np.floor((points_world - points_world.min(axis=0)) / voxel).astype(np.int64)
    shape = index.max(axis=0) + 1
    if np.prod(shape) > 64_000_000:
        raise SegmentationError(
            f"cloud spans {tuple(int(s) for s in shape)} voxels of {voxel} m; is it in metres? "
            "crop it or raise cluster_voxel"
        )
    grid = np.zeros(tuple(shape), dtype=bool)
    grid[index[:, 0], index[:, 1], index[:, 2]] = True
    labels, n_labels = ndimage.label(grid, structure=np.ones((3, 3, 3), dtype=bool))
    point_labels = labels[index[:, 0], index[:, 1], index[:, 2]]
    if n_labels <= 1:
        return np.ones(points_world.shape[0], dtype=bool)
    counts = np.bincount(point_labels, minlength=n_labels + 1)
    counts[0] = 0
    return point_labels == int(np.argmax(counts))


def segment_object(
    points_world: np.ndarray, up_world: np.ndarray, config: SegmentationConfig, *, min_points: int
) -> Segmentation:
    """Remove a supporting plane (if any) and keep the object cluster.

    Args:
        points_world: validated cloud, shape (N, 3), metres.
        up_world: unit world up, shape (3,).
        config: segmentation parameters.
        min_points: the object cluster must keep at least this many points.

    Returns:
        The object points and the removed plane.

    Raises:
        SegmentationError: if fewer than ``min_points`` object points remain.
    """
    plane, height = _support_plane_and_heights(points_world, up_world, config)
    remaining = points_world
    if plane is not None:
        remaining = points_world[height > plane.cut_height]
        if remaining.shape[0] < min_points:
            raise SegmentationError(
                f"only {remaining.shape[0]} points lie above the supporting plane (need {min_points}); "
                "is there an object in the view?"
            )
    mask = largest_cluster(remaining, config.cluster_voxel)
    cluster = remaining[mask]
    if cluster.shape[0] < min_points:
        raise SegmentationError(
            f"the largest object cluster has {cluster.shape[0]} points, fewer than {min_points}"
        )
    return Segmentation(points_object=cluster, plane=plane, n_input=points_world.shape[0])
