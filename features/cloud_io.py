"""Loading and validating point clouds: N x 3 arrays, PLY/PCD files (open3d), NumPy files.

Every entry point returns a C-contiguous ``float64`` array of shape (N, 3) in metres, or raises
:class:`~graspprim.features.errors.CloudError` with a message naming the problem.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from graspprim.features.config import MIN_POINTS
from graspprim.features.errors import CloudError

OPEN3D_SUFFIXES = (".ply", ".pcd", ".xyz", ".xyzn", ".xyzrgb", ".pts")
NUMPY_SUFFIXES = (".npy", ".npz")


def check_points(points: npt.ArrayLike, *, min_points: int = MIN_POINTS, name: str = "points") -> np.ndarray:
    """Validate a point cloud.

    Args:
        points: array-like, shape (N, 3), metres.
        min_points: the smallest acceptable N.
        name: how the cloud is called in error messages.

    Returns:
        The points as a C-contiguous float64 array, shape (N, 3).

    Raises:
        CloudError: if the array is not numeric, not (N, 3), empty, has NaN/inf, or N < ``min_points``.
    """
    try:
        array = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CloudError(f"{name} must be a numeric array of shape (N, 3), got {type(points).__name__}") from exc
    if array.ndim != 2 or array.shape[1] != 3:
        if array.size == 0:
            raise CloudError(f"{name} is empty: expected shape (N, 3) with N >= {min_points}, got {array.shape}")
        raise CloudError(f"{name} must have shape (N, 3), got {array.shape}")
    if array.shape[0] == 0:
        raise CloudError(f"{name} is empty: expected shape (N, 3) with N >= {min_points}, got {array.shape}")
    finite = np.isfinite(array).all(axis=1)
    if not finite.all():
        bad = int((~finite).sum())
        raise CloudError(
            f"{name} has {bad} row(s) with NaN or infinite coordinates (first at row {int(np.argmin(finite))}); "
            "drop invalid depth returns before selection"
        )
    if array.shape[0] < min_points:
        raise CloudError(f"{name} has {array.shape[0]} points, fewer than the minimum of {min_points}")
    return np.ascontiguousarray(array)


def load_cloud(path: str | Path, *, min_points: int = MIN_POINTS) -> np.ndarray:
    """Read a point cloud file.

    Args:
        path: a PLY/PCD/XYZ file (read with open3d) or a ``.npy`` / ``.npz`` (first array) file.
        min_points: the smallest acceptable number of points.

    Returns:
        Points, shape (N, 3), float64, in the file's units (metres expected).

    Raises:
        CloudError: if the file is missing, of an unknown type, unreadable, or its cloud is invalid.
    """
    path = Path(path)
    if not path.is_file():
        raise CloudError(f"point cloud file not found: {path}")
    suffix = path.suffix.lower()
    if suffix in NUMPY_SUFFIXES:
        try:
            loaded = np.load(path, allow_pickle=False)
            array = loaded[loaded.files[0]] if suffix == ".npz" else loaded
        except (OSError, ValueError, IndexError) as exc:
            raise CloudError(f"cannot read {path}: {exc}") from exc
        return check_points(array, min_points=min_points, name=str(path))
    if suffix not in OPEN3D_SUFFIXES:
        raise CloudError(
            f"unknown point cloud type {suffix!r} for {path}; expected one of "
            f"{', '.join(OPEN3D_SUFFIXES + NUMPY_SUFFIXES)}"
        )
    import open3d as o3d

    cloud = o3d.io.read_point_cloud(str(path))
    array = np.asarray(cloud.points)
    if array.shape[0] == 0:
        raise CloudError(f"{path} holds no points (empty or unreadable {suffix} file)")
    return check_points(array, min_points=min_points, name=str(path))


def save_cloud(path: str | Path, points: npt.ArrayLike) -> Path:
    """Write points to a PLY/PCD file (open3d) or a ``.npy`` file.

    Args:
        path: destination; the suffix picks the format.
        points: array-like, shape (N, 3), metres.

    Returns:
        The path written.

    Raises:
        CloudError: for invalid points, an unknown suffix or a failed write.
    """
    path = Path(path)
    array = check_points(points, min_points=1)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        np.save(path, array)
        return path
    if suffix not in OPEN3D_SUFFIXES:
        raise CloudError(f"cannot write {suffix!r}; use .ply, .pcd or .npy")
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(array))
    if not o3d.io.write_point_cloud(str(path), cloud):
        raise CloudError(f"open3d failed to write {path}")
    return path
