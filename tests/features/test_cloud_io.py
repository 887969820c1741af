"""Cloud loading and validation: clean errors naming the problem, PLY/PCD/NPY round trips."""

from __future__ import annotations

import numpy as np
import pytest

from graspprim.errors import GraspPrimError
from graspprim.features.cloud_io import check_points, load_cloud, save_cloud
from graspprim.features.errors import CloudError, FeaturesError
from graspprim.features.selection import select_grasps


@pytest.fixture
def cloud() -> np.ndarray:
    return np.random.default_rng(2345).uniform(-0.05, 0.05, size=(200, 3))


def test_errors_derive_from_package_root() -> None:
    """CloudError is a FeaturesError is a GraspPrimError."""
    assert issubclass(CloudError, FeaturesError)
    assert issubclass(FeaturesError, GraspPrimError)


@pytest.mark.parametrize(
    ("points", "match"),
    [
        (np.zeros((0, 3)), "empty"),
        ([], "empty"),
        (np.zeros((100, 2)), r"shape \(N, 3\), got \(100, 2\)"),
        (np.zeros((10, 10, 3)), r"shape \(N, 3\)"),
        (np.zeros(30), r"shape \(N, 3\)"),
        (np.zeros((49, 3)), "49 points, fewer than the minimum of 50"),
        ([["a", "b", "c"]] * 60, "numeric"),
    ],
)
def test_check_points_rejects(points, match: str) -> None:
    """Wrong shape, empty, too few points and non-numeric input raise CloudError with a clear message."""
    with pytest.raises(CloudError, match=match):
        check_points(points)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_check_points_rejects_non_finite(cloud: np.ndarray, bad: float) -> None:
    """NaN/inf rows are reported with their count and first row."""
    cloud[7, 1] = bad
    with pytest.raises(CloudError, match="1 row.*NaN or infinite.*row 7"):
        check_points(cloud)


def test_select_grasps_validates_its_input() -> None:
    """The pipeline entry point applies the same checks."""
    with pytest.raises(CloudError, match="empty"):
        select_grasps(np.empty((0, 3)))
    with pytest.raises(CloudError, match="fewer than"):
        select_grasps(np.zeros((10, 3)))


def test_check_points_returns_float64_contiguous(cloud: np.ndarray) -> None:
    """A valid (N, 3) array comes back as C-contiguous float64."""
    out = check_points(cloud.astype(np.float32)[:, :].T.copy().T)
    assert out.dtype == np.float64 and out.flags.c_contiguous and out.shape == (200, 3)


@pytest.mark.parametrize("suffix", [".ply", ".pcd", ".npy"])
def test_round_trip(tmp_path, cloud: np.ndarray, suffix: str) -> None:
    """PLY and PCD (open3d) and NPY files round-trip the points."""
    path = save_cloud(tmp_path / f"c{suffix}", cloud)
    np.testing.assert_allclose(load_cloud(path), cloud, atol=1e-6)


def test_load_errors(tmp_path) -> None:
    """Missing files, unknown types and empty files are CloudErrors."""
    with pytest.raises(CloudError, match="not found"):
        load_cloud(tmp_path / "missing.ply")
    (tmp_path / "c.txt").write_text("1 2 3\n")
    with pytest.raises(CloudError, match="unknown point cloud type '.txt'"):
        load_cloud(tmp_path / "c.txt")
    (tmp_path / "empty.ply").write_text("")
    with pytest.raises(CloudError, match="no points"):
        load_cloud(tmp_path / "empty.ply")
