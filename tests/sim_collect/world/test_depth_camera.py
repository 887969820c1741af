"""The simulated depth camera (mj_multiRay) and the camera -> grasp selection path end to end."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from graspprim.features.selection import select_grasps
from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.world.depth_camera import DepthCameraConfig, capture_point_cloud, cast_rays

HALF = np.array([0.03, 0.02, 0.025])  # box half extents (m): 60 x 40 x 50 mm
SCENE = f"""
<mujoco>
  <worldbody>
    <geom name="table" type="plane" size="0.6 0.6 0.01"/>
    <body name="box" pos="0 0 {HALF[2]}">
      <geom name="box" type="box" size="{HALF[0]} {HALF[1]} {HALF[2]}"/>
    </body>
  </worldbody>
</mujoco>
"""
CLEAN = DepthCameraConfig(position=(0.0, -0.35, 0.45), look_at=(0.0, 0.0, 0.02), sigma0=0.0, sigma_k=0.0,
                          dropout_start_deg=90.0, dropout_end_deg=90.0)  # fmt: skip


@pytest.fixture(scope="module")
def scene() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _on_box(points: np.ndarray) -> np.ndarray:
    """Mask of points on (or inside) the box, in its frame."""
    local = points - np.array([0.0, 0.0, HALF[2]])
    return np.all(np.abs(local) <= HALF + 1e-6, axis=1)


def test_points_lie_on_visible_surfaces(scene) -> None:
    """Noise-free returns lie on the table (z = 0) or on the box's top and front faces, nowhere else."""
    points = capture_point_cloud(*scene, CLEAN)
    assert points.ndim == 2 and points.shape[1] == 3 and points.shape[0] > 0.9 * CLEAN.width * CLEAN.height
    on_box = _on_box(points)
    np.testing.assert_allclose(points[~on_box, 2], 0.0, atol=1e-9)
    local = points[on_box] - np.array([0.0, 0.0, HALF[2]])
    on_top = np.abs(local[:, 2] - HALF[2]) < 1e-6
    on_front = np.abs(local[:, 1] + HALF[1]) < 1e-6
    assert on_top.sum() > 50 and on_front.sum() > 50
    assert np.all(on_top | on_front)  # the back, the sides (seen edge-on or from behind) and bottom are hidden


def test_hidden_faces_unseen(scene) -> None:
    """No return from the back face (y = +20 mm) nor from the table behind the box (its shadow)."""
    points = capture_point_cloud(*scene, CLEAN)
    local = points - np.array([0.0, 0.0, HALF[2]])
    assert not np.any(_on_box(points) & (np.abs(local[:, 1] - HALF[1]) < 1e-6))
    table = points[np.abs(points[:, 2]) < 1e-9]
    # The ray through the top back edge meets the table 0.05 * 0.37 / 0.40 m behind the box: that is shadow.
    in_shadow = (np.abs(table[:, 0]) < HALF[0] - 0.002) & (table[:, 1] > HALF[1]) & (table[:, 1] < HALF[1] + 0.03)
    assert not np.any(in_shadow)


def test_noise_grows_with_range(scene) -> None:
    """Table returns seen straight down from 0.6 m are noisier than from 0.4 m, as sigma0 + k z^2."""
    stds = []
    for height in (0.4, 0.6):
        config = DepthCameraConfig(position=(0.2, 0.0, height), look_at=(0.2, 0.0, 0.0), up_hint=(0.0, 1.0, 0.0),
                                   width=64, height=48, fov_y_deg=30.0, sigma_k=0.01)  # fmt: skip
        points = capture_point_cloud(*scene, config)
        table = points[np.abs(points[:, 0] - 0.2) < 0.05]
        stds.append(float(np.std(table[:, 2])))
        expected = config.sigma0 + config.sigma_k * height**2
        assert stds[-1] == pytest.approx(expected, rel=0.2)
    assert stds[1] > 1.5 * stds[0]


def test_grazing_returns_go_missing(scene) -> None:
    """Returns beyond the dropout end angle are missing; below the start angle none are dropped."""
    config = dataclasses.replace(CLEAN, position=(0.0, -0.9, 0.12), look_at=(0.0, 0.0, 0.0),
                                 dropout_start_deg=60.0, dropout_end_deg=75.0)  # fmt: skip
    hits = cast_rays(*scene, config)
    cos_incidence = np.abs(np.einsum("ij,ij->i", hits.normals_world, hits.directions_world))
    incidence = np.degrees(np.arccos(np.clip(cos_incidence, 0, 1)))
    hit = np.isfinite(hits.ranges)
    assert np.any(hit & (incidence > 75.0)) and np.any(hit & (incidence < 60.0))
    points = capture_point_cloud(*scene, config)
    assert points.shape[0] < hit.sum()
    n_low = int((hit & (incidence < 60.0) & (hits.ranges * (hits.directions_world @ config.R_camera_to_world()[:, 2])
                                             >= config.min_range)).sum())  # fmt: skip
    n_kept_max = n_low + int((hit & (incidence >= 60.0) & (incidence < 75.0)).sum())
    assert n_low <= points.shape[0] <= n_kept_max


def test_seeded_identical_and_rng_changes(scene) -> None:
    """Same seed -> identical cloud; another rng -> different noise."""
    config = DepthCameraConfig(position=(0.0, -0.35, 0.45), seed=5)
    a = capture_point_cloud(*scene, config)
    b = capture_point_cloud(*scene, config)
    np.testing.assert_array_equal(a, b)
    c = capture_point_cloud(*scene, config, np.random.default_rng(6))
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_rays_miss_nothing_when_looking_away(scene) -> None:
    """Rays that hit nothing are dropped (camera looking up)."""
    config = DepthCameraConfig(position=(0.0, 0.0, 0.5), look_at=(0.0, 0.0, 1.0), up_hint=(0.0, 1.0, 0.0))
    assert capture_point_cloud(*scene, config).shape == (0, 3)


def test_body_exclusion(scene) -> None:
    """Excluding the box's body leaves only table returns."""
    model, data = scene
    config = dataclasses.replace(CLEAN, bodyexclude=model.body("box").id)
    points = capture_point_cloud(model, data, config)
    np.testing.assert_allclose(points[:, 2], 0.0, atol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 0}, "width, height"),
        ({"fov_y_deg": 200.0}, "fov_y_deg"),
        ({"sigma0": -1.0}, "noise"),
        ({"dropout_start_deg": 80.0, "dropout_end_deg": 70.0}, "dropout"),
        ({"look_at": (0.0, -0.45, 0.55)}, "look_at"),
        ({"look_at": (0.0, -0.45, 0.0), "up_hint": (0.0, 0.0, 1.0)}, "parallel"),
        ({"geomgroup": (1, 1)}, "geomgroup"),
    ],
)
def test_config_validation(kwargs: dict, match: str) -> None:
    """Bad camera settings raise ConfigError naming the field."""
    with pytest.raises(ConfigError, match=match):
        DepthCameraConfig(**kwargs)


def test_camera_to_grasp_selection_end_to_end(scene) -> None:
    """Kinect-like view of table + box -> select_grasps: widths within 3 mm, thickness within 6 mm, wrapping."""
    config = DepthCameraConfig(position=(0.05, -0.35, 0.45), look_at=(0.0, 0.0, 0.02), width=320, height=240)
    points = capture_point_cloud(*scene, config)
    result = select_grasps(points)
    assert result.segmentation.plane is not None
    widths = result.profiles.widths_candidates.max(axis=1)
    np.testing.assert_allclose(widths, [0.06, 0.04], atol=0.003)
    assert result.frame.extents[2] == pytest.approx(0.05, abs=0.006)
    best = result.best
    assert best.primitive == "wrapping"
    np.testing.assert_allclose(best.position[:2], [0.0, 0.0], atol=0.003)
    np.testing.assert_allclose(best.approach, [0.0, 0.0, -1.0], atol=0.01)


@pytest.mark.parametrize(("distance", "tolerance"), [(0.8, 0.007), (1.2, 0.011)])
def test_camera_range_degrades_gracefully(scene, distance: float, tolerance: float) -> None:
    """Farther away (sigma 1.7 mm at 0.8 m, 3.2 mm at 1.2 m): widths within 7 / 11 mm, still wrapping."""
    direction = np.array([0.1, -0.6, 0.8]) / np.linalg.norm([0.1, -0.6, 0.8])
    config = DepthCameraConfig(position=tuple(direction * distance), look_at=(0.0, 0.0, 0.02), width=320,
                               height=240, seed=3)  # fmt: skip
    result = select_grasps(capture_point_cloud(*scene, config))
    assert result.segmentation.plane is not None
    np.testing.assert_allclose(result.profiles.widths_candidates.max(axis=1), [0.06, 0.04], atol=tolerance)
    assert result.best.primitive == "wrapping"
