"""The selection pipeline on synthetic clouds with known answers (box, cylinder, sphere, pen, ladder, plate)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import graspprim.features as features
from graspprim.features import synthetic as syn
from graspprim.features.config import SegmentationConfig, SelectionConfig
from graspprim.features.errors import SegmentationError, SelectionConfigError
from graspprim.features.selection import JSON_KEYS, select_grasps
from graspprim.sim_collect.hand.config import HandConfig

MM = 1e-3
CAMERA = np.array([0.25, -0.45, 0.6])  # single viewpoint in front of and above the object


def _rng(seed: int = 2345) -> np.random.Generator:
    return np.random.default_rng(seed)


def _max_widths(result) -> np.ndarray:
    """Largest candidate width along each closing axis, shape (2,) (m)."""
    return result.profiles.widths_candidates.max(axis=1)


def _candidates_on_axis(result, axis: int) -> list:
    return [c for c in result.candidates if c.closing_axis == axis]


def test_all_exports_resolve() -> None:
    """Every name in graspprim.features.__all__ can be imported."""
    for name in features.__all__:
        assert getattr(features, name) is not None
    with pytest.raises(AttributeError, match="available"):
        _ = features.not_a_name


# --- known answers without noise -------------------------------------------------------------------------


def test_box_widths_thickness_and_primitive() -> None:
    """A 60 x 40 x 100 mm box: widths 60 and 40 mm at every slice, thickness 100 mm, wrapping, s = 1."""
    points, _ = syn.box_surface((0.06, 0.04, 0.10), 20000, _rng())
    result = select_grasps(points)
    np.testing.assert_allclose(result.profiles.widths_candidates[0], 0.06, atol=2 * MM)
    np.testing.assert_allclose(result.profiles.widths_candidates[1], 0.04, atol=2 * MM)
    assert result.frame.extents[2] == pytest.approx(0.10, abs=2 * MM)
    assert len(result.candidates) == 2 * 10  # 100 mm / (w/2 = 10 mm) slices on each of the two axes
    assert all(c.primitive == "wrapping" for c in result.candidates)
    assert np.all(result.profile_smoothness > 0.95)
    best = result.best
    np.testing.assert_allclose(best.approach, [0, 0, -1], atol=1e-9)
    assert abs(best.position[2] - 0.05) <= 0.0051  # one of the two slices nearest the centre
    scores = [c.score for c in result.candidates]
    assert scores == sorted(scores, reverse=True)


def test_cylinder_widths() -> None:
    """A standing r = 30 mm cylinder: width 60 mm along both axes, smooth."""
    points, _ = syn.cylinder_surface(0.03, 0.10, 20000, _rng())
    result = select_grasps(points)
    np.testing.assert_allclose(result.profiles.widths_candidates, 0.06, atol=2 * MM)
    assert np.all(result.profile_smoothness > 0.9)


def test_sphere_widths_follow_the_circle() -> None:
    """A r = 40 mm sphere: each slice's width is the circle's widest chord inside the w/2 slice."""
    radius = 0.04
    points, _ = syn.sphere_surface(radius, 30000, _rng())
    result = select_grasps(points)
    half_slice = HandConfig().fingertip_thickness / 4
    z = result.profiles.z_candidates
    nearest = np.where(np.abs(z) <= half_slice, 0.0, np.abs(z) - half_slice)
    expected = 2 * np.sqrt(radius**2 - nearest**2)
    for k in (0, 1):
        np.testing.assert_allclose(result.profiles.widths_candidates[k], expected, atol=2 * MM)
    assert result.best.primitive == "wrapping"
    assert result.best.curvature_case == "min-max-min"  # the barrel case, widest in the middle
    assert np.all(result.profile_smoothness > 0)  # round profile: m ~ 18 < t = 25


def test_pen_widths_and_fingertip() -> None:
    """A pen (r = 5 mm, 140 mm long, lying): across it 10 mm wide and 10 mm thick -> fingertip."""
    points, _ = syn.lying_cylinder_surface(0.005, 0.14, 20000, _rng())
    result = select_grasps(points)
    np.testing.assert_allclose(_max_widths(result), [0.14, 0.01], atol=2 * MM)
    assert result.frame.extents[2] == pytest.approx(0.01, abs=2 * MM)
    across = _candidates_on_axis(result, 1)
    assert across and all(c.primitive == "fingertip" for c in across)


def test_ladder_is_stepped_and_rough() -> None:
    """A 3-step ladder (90/60/30 mm): widths per step, s < 0 across the steps, s > 0 along the flat depth."""
    points, _ = syn.ladder_surface((0.09, 0.06, 0.03), 0.04, 0.03, 20000, _rng())
    result = select_grasps(points)
    widths = result.profiles.widths_candidates[0]
    np.testing.assert_allclose(widths, np.repeat([0.03, 0.06, 0.09], 3), atol=2 * MM)
    np.testing.assert_allclose(result.profiles.widths_candidates[1], 0.04, atol=2 * MM)
    assert result.profile_smoothness[0] < 0 < result.profile_smoothness[1]
    assert all(c.smoothness < 0 for c in _candidates_on_axis(result, 0))
    cases = {c.curvature_case for c in _candidates_on_axis(result, 0)}
    assert "min-max" in cases  # narrow at the top, wide below


def test_thin_plate_is_palm() -> None:
    """A 120 x 6 x 50 mm plate standing on edge (a book in a stand): palm across its 6 mm side."""
    points, _ = syn.box_surface((0.12, 0.006, 0.05), 20000, _rng())
    result = select_grasps(points)
    np.testing.assert_allclose(_max_widths(result), [0.12, 0.006], atol=2 * MM)
    assert result.frame.extents[2] == pytest.approx(0.05, abs=1 * MM)
    assert {c.primitive for c in _candidates_on_axis(result, 1)} == {"palm"}
    assert np.all(result.profile_smoothness > 0)


def test_too_wide_candidates_are_dropped() -> None:
    """Widths beyond the open hand (d - clearance) are dropped; a box wider than d both ways has none."""
    d = HandConfig().open_distance
    points, _ = syn.box_surface((d + 0.02, 0.04, 0.05), 20000, _rng())
    result = select_grasps(points)
    assert result.n_dropped == 5 and all(c.closing_axis == 1 for c in result.candidates)
    points, _ = syn.box_surface((d + 0.02, d + 0.01, 0.05), 20000, _rng())
    empty = select_grasps(points)
    assert empty.candidates == [] and empty.best is None and empty.to_json_dict() == {"candidates": []}


def test_single_view_box() -> None:
    """Only the visible side of the box (one camera): widths still within 2 mm (paper's 2x centre distance)."""
    points, normals = syn.box_surface((0.06, 0.04, 0.10), 30000, _rng())
    visible = points[syn.visible_from(points, normals, CAMERA)]
    result = select_grasps(visible)
    np.testing.assert_allclose(result.profiles.widths_candidates[0], 0.06, atol=2 * MM)
    np.testing.assert_allclose(result.profiles.widths_candidates[1], 0.04, atol=2 * MM)


# --- segmentation ------------------------------------------------------------------------------------------


def test_scene_with_table_removes_only_the_table() -> None:
    """Table + single-view box: the table plane is removed, the object is kept, the box sits on the table."""
    points, normals = syn.box_surface((0.06, 0.04, 0.10), 30000, _rng())
    visible = points[syn.visible_from(points, normals, CAMERA)]
    scene = syn.with_table(visible, 60000, _rng(1))
    result = select_grasps(scene)
    assert result.segmentation.plane is not None
    np.testing.assert_allclose(result.segmentation.plane.normal, [0, 0, 1], atol=1e-3)
    assert result.frame.extents[2] == pytest.approx(0.10, abs=2 * MM)
    np.testing.assert_allclose(_max_widths(result), [0.06, 0.04], atol=2 * MM)
    assert result.segmentation.points_object.shape[0] < visible.shape[0] + 1


@pytest.mark.parametrize("shape", ["box", "plate"])
def test_object_faces_are_never_removed(shape: str) -> None:
    """An already segmented object's own flat top face is not taken for a supporting plane."""
    size = (0.06, 0.04, 0.10) if shape == "box" else (0.12, 0.05, 0.006)
    points, normals = syn.box_surface(size, 20000, _rng())
    visible = points[syn.visible_from(points, normals, CAMERA)]
    result = select_grasps(visible)
    assert result.segmentation.plane is None
    assert result.segmentation.points_object.shape[0] == visible.shape[0]
    assert result.frame.extents[2] == pytest.approx(size[2], abs=1 * MM)


def test_thin_plate_on_table() -> None:
    """A 6 mm plate on the table: the table goes, the plate stays, thickness from the table plane."""
    points, normals = syn.box_surface((0.12, 0.05, 0.006), 20000, _rng())
    scene = syn.with_table(points[syn.visible_from(points, normals, CAMERA)], 40000, _rng(1))
    result = select_grasps(scene)
    assert result.segmentation.plane is not None
    assert result.frame.extents[2] == pytest.approx(0.006, abs=1 * MM)
    # Lying flat, its 50 mm short side does not pass between the 40 mm finger roots: wrapping.
    assert _candidates_on_axis(result, 1)[0].primitive == "wrapping"


def test_degenerate_and_plane_only_clouds() -> None:
    """Coincident points raise SegmentationError; a table without an object gives no candidates."""
    with pytest.raises(SegmentationError, match="degenerate"):
        select_grasps(np.ones((60, 3)))
    rng = _rng()
    table = np.column_stack([rng.uniform(-0.2, 0.2, (5000, 2)), np.zeros(5000)])
    result = select_grasps(table)
    assert result.candidates == [] and result.n_dropped > 0


def test_flying_noise_is_clustered_away() -> None:
    """Isolated outliers far from the object are not part of the object cluster."""
    points, _ = syn.box_surface((0.06, 0.04, 0.10), 20000, _rng())
    outliers = _rng(3).uniform([0.2, 0.2, 0.0], [0.3, 0.3, 0.2], size=(30, 3))
    result = select_grasps(np.vstack([points, outliers]))
    np.testing.assert_allclose(_max_widths(result), [0.06, 0.04], atol=2 * MM)


# --- invariance --------------------------------------------------------------------------------------------


def _compare(result_a, result_b, rotation: np.ndarray, translation: np.ndarray) -> None:
    assert len(result_a.candidates) == len(result_b.candidates)
    for a, b in zip(result_a.candidates, result_b.candidates, strict=True):
        for name in ("width", "thickness", "smoothness", "curvature", "relative_position", "score"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), abs=1e-6), name
        assert a.primitive == b.primitive
        np.testing.assert_allclose(rotation @ a.position + translation, b.position, atol=1e-6)
        np.testing.assert_allclose(rotation @ a.approach, b.approach, atol=1e-9)
        assert abs(abs(float((rotation @ a.closing) @ b.closing)) - 1) < 1e-6


@pytest.mark.parametrize("shape", ["box", "ladder"])
def test_invariant_to_table_plane_motions(shape: str) -> None:
    """Yaw + translation of a segmented cloud (the table stays horizontal) moves the grasps with it."""
    rng = _rng()
    if shape == "box":
        points, _ = syn.box_surface((0.06, 0.04, 0.10), 20000, rng)
    else:
        points, _ = syn.ladder_surface((0.09, 0.06, 0.03), 0.04, 0.03, 20000, rng)
    rotation, translation = syn.rotation_z(0.7), np.array([0.3, -0.2, 0.05])
    _compare(select_grasps(points), select_grasps(syn.rigid_transform(points, rotation, translation)),
             rotation, translation)  # fmt: skip


def test_invariant_to_any_rigid_motion_of_a_scene() -> None:
    """A tilted scene (table + box): up comes from the table plane, so everything moves rigidly."""
    points, normals = syn.box_surface((0.06, 0.04, 0.10), 20000, _rng())
    scene = syn.with_table(points[syn.visible_from(points, normals, CAMERA)], 40000, _rng(1))
    rotation = syn.rotation_from_axis_angle(np.array([1.0, 2.0, 0.5]), np.radians(25)) @ syn.rotation_z(1.1)
    translation = np.array([0.5, 0.1, 0.3])
    _compare(select_grasps(scene), select_grasps(syn.rigid_transform(scene, rotation, translation)),
             rotation, translation)  # fmt: skip


def test_deterministic() -> None:
    """The same cloud gives the same result, bit for bit."""
    points, normals = syn.box_surface((0.06, 0.04, 0.10), 20000, _rng())
    scene = syn.with_table(points[syn.visible_from(points, normals, CAMERA)], 40000, _rng(1))
    a, b = select_grasps(scene).to_json_dict(), select_grasps(scene).to_json_dict()
    assert a == b


# --- degradation (numbers in features/README.md) ------------------------------------------------------------


@pytest.mark.parametrize(("sigma", "tolerance"), [(0.001, 8 * MM), (0.002, 16 * MM)])
def test_noise_degrades_gracefully(sigma: float, tolerance: float) -> None:
    """Isotropic Gaussian noise: widths grow by about 6 sigma (2 x the extreme of the noise), primitive kept."""
    rng = _rng(7)
    points, normals = syn.box_surface((0.06, 0.04, 0.10), 30000, rng)
    visible = points[syn.visible_from(points, normals, CAMERA)]
    result = select_grasps(visible + rng.normal(scale=sigma, size=visible.shape))
    errors = _max_widths(result) - np.array([0.06, 0.04])
    assert np.all(errors > -1 * MM) and np.all(errors < tolerance)
    assert result.best.primitive == "wrapping"
    if sigma <= 0.001:
        assert np.all(result.profile_smoothness > 0)  # still smooth at Kinect-like noise


def test_ladder_stays_rough_with_noise() -> None:
    """With 1 mm noise the ladder's stepped profile still has s < 0."""
    rng = _rng(8)
    points, normals = syn.ladder_surface((0.09, 0.06, 0.03), 0.04, 0.03, 30000, rng)
    visible = points[syn.visible_from(points, normals, CAMERA)]
    result = select_grasps(visible + rng.normal(scale=0.001, size=visible.shape))
    assert result.profile_smoothness[0] < 0


def test_half_occluded_box() -> None:
    """Half the box hidden (x < 0 cut): the uncut axis keeps its width, the cut one halves; no failure."""
    points, normals = syn.box_surface((0.06, 0.04, 0.10), 30000, _rng())
    visible = points[syn.visible_from(points, normals, CAMERA)]
    result = select_grasps(visible[visible[:, 0] >= 0])
    widths = {round(float(np.dot(np.abs(result.frame.R_object_to_world[:, k]), [1, 0, 0]))): w
              for k, w in enumerate(_max_widths(result))}  # fmt: skip
    assert widths[0] == pytest.approx(0.04, abs=2 * MM)  # along y: untouched
    assert widths[1] == pytest.approx(0.03, abs=2 * MM)  # along x: only the seen half
    # The single partial view makes the box look 30 mm wide, narrower than the finger roots: palm.
    assert result.best is not None and result.best.primitive == "palm"


# --- output and configuration -------------------------------------------------------------------------------


def test_json_keys_exact_and_si() -> None:
    """to_json_dict: candidates[i] has exactly the documented keys, floats in SI, primitive a name."""
    points, _ = syn.box_surface((0.06, 0.04, 0.10), 5000, _rng())
    out = select_grasps(points).to_json_dict()
    assert list(out) == ["candidates"]
    for candidate in out["candidates"]:
        assert tuple(candidate) == JSON_KEYS
        assert len(candidate["position"]) == 3 and len(candidate["approach"]) == 3
        assert candidate["primitive"] in ("fingertip", "palm", "wrapping")
        assert 0 < candidate["width"] < 1 and 0 < candidate["thickness"] < 1
    extended = select_grasps(points).to_json_dict(extended=True)["candidates"][0]
    assert {"closing", "yaw", "curvature_case"} <= set(extended)


def test_weights_change_the_ranking() -> None:
    """gamma only: the best candidate is the one nearest the centre; alpha only on the ladder: the flat axis."""
    points, _ = syn.ladder_surface((0.09, 0.06, 0.03), 0.04, 0.03, 20000, _rng())
    only_h = select_grasps(points, SelectionConfig(alpha=0, beta=0, gamma=1))
    assert only_h.best.relative_position == max(c.relative_position for c in only_h.candidates)
    only_s = select_grasps(points, SelectionConfig(alpha=1, beta=0, gamma=0))
    assert only_s.best.closing_axis == 1


def test_open3d_frame_method() -> None:
    """The free open3d box gives the same widths on a clean box."""
    points, _ = syn.box_surface((0.06, 0.04, 0.10), 20000, _rng())
    result = select_grasps(points, frame_method="open3d")
    np.testing.assert_allclose(np.sort(_max_widths(result)), [0.04, 0.06], atol=2 * MM)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"alpha": -1.0}, "alpha"),
        ({"alpha": 0.0, "beta": 0.0, "gamma": 0.0}, "alpha \\+ beta \\+ gamma"),
        ({"harmonics": 0}, "harmonics"),
        ({"smoothness_threshold": 0.0}, "smoothness_threshold"),
        ({"smoothness_margin": 0.5}, "smoothness_margin"),
        ({"up_world": (0.0, 0.0, 0.0)}, "up_world"),
        ({"min_profile_bins": 4}, "min_profile_bins"),
        ({"profile_step": -0.001}, "profile_step"),
    ],
)
def test_config_validation(kwargs: dict, match: str) -> None:
    """Out-of-range settings raise SelectionConfigError naming the field."""
    with pytest.raises(SelectionConfigError, match=match):
        SelectionConfig(**kwargs)


def test_segmentation_config_validation() -> None:
    """Segmentation settings are checked too."""
    with pytest.raises(SelectionConfigError, match="plane_distance"):
        SegmentationConfig(plane_distance=0)
    with pytest.raises(SelectionConfigError, match="max_plane_tilt_deg"):
        SegmentationConfig(max_plane_tilt_deg=90)


def test_hand_parameters_are_read_not_hard_coded() -> None:
    """A hand with thicker fingertips slices at its own w/2."""
    hand = dataclasses.replace(HandConfig(), fingertip_thickness=0.04)
    points, _ = syn.box_surface((0.06, 0.04, 0.10), 20000, _rng())
    result = select_grasps(points, SelectionConfig(hand=hand))
    assert len(result.profiles.z_candidates) == 5  # 100 mm / 20 mm
