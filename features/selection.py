"""Point cloud to ranked grasp candidates (paper 004, Sec. IV): the pipeline entry point.

``select_grasps(points, config)``: validate -> remove the supporting plane and keep the object cluster ->
upright oriented box frame -> width profiles along both horizontal box axes (slices every w/2 from the
top) -> s, c, h per candidate -> score w = alpha s + beta c + gamma h -> primitive from width and thickness
-> drop candidates the hand cannot open around -> sort by score (ties: narrower first, then higher).

Each candidate is a top-down grasp (approach = -up) whose fingers close along one horizontal box axis;
its position is the box centre's vertical line at the slice height (world frame).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from graspprim.features.cloud_io import check_points
from graspprim.features.config import SelectionConfig
from graspprim.features.descriptors import CURVATURE_CASES, quadratic_curvature, relative_position, smoothness
from graspprim.features.object_frame import ObjectFrame, object_frame
from graspprim.features.segmentation import Segmentation, segment_object
from graspprim.features.width_profile import CLOSING_AXES, WidthProfiles, width_profiles

JSON_KEYS = (
    "position", "approach", "width", "thickness", "smoothness", "curvature", "relative_position", "score",
    "primitive",
)  # fmt: skip


@dataclass(frozen=True)
class GraspCandidate:
    """One ranked grasp (SI units, world frame).

    Attributes:
        position: grasp point, shape (3,) (m): box centre line at the slice height.
        approach: unit approach direction, shape (3,) (the hand moves along it; -up).
        closing: unit direction along which the fingers close, shape (3,) (a horizontal box axis).
        yaw: angle of ``closing``'s world-xy projection from the world x axis (rad, in (-pi/2, pi/2];
            the closing direction has no sign).
        width: object extent along ``closing`` at this slice (m).
        thickness: object extent along ``approach`` (m).
        smoothness: s.
        curvature: c.
        curvature_case: one of :data:`~graspprim.features.descriptors.CURVATURE_CASES`.
        relative_position: h.
        score: alpha s + beta c + gamma h.
        primitive: ``"fingertip"``, ``"palm"`` or ``"wrapping"``.
        closing_axis: object axis index (0 = longer horizontal side, 1 = shorter).
        height: slice height in the object frame (m, 0 = box centre).
    """

    position: np.ndarray
    approach: np.ndarray
    closing: np.ndarray
    yaw: float
    width: float
    thickness: float
    smoothness: float
    curvature: float
    curvature_case: str
    relative_position: float
    score: float
    primitive: str
    closing_axis: int
    height: float

    def to_json_dict(self, extended: bool = False) -> dict:
        """The candidate as JSON-ready values; keys exactly :data:`JSON_KEYS` unless ``extended``."""
        out = {
            "position": [float(v) + 0.0 for v in self.position],  # + 0.0 turns -0.0 into 0.0
            "approach": [float(v) + 0.0 for v in self.approach],
            "width": float(self.width),
            "thickness": float(self.thickness),
            "smoothness": float(self.smoothness),
            "curvature": float(self.curvature),
            "relative_position": float(self.relative_position),
            "score": float(self.score),
            "primitive": self.primitive,
        }
        if extended:
            out.update(
                closing=[float(v) + 0.0 for v in self.closing], yaw=float(self.yaw), curvature_case=self.curvature_case,
                closing_axis=int(self.closing_axis), height=float(self.height),
            )  # fmt: skip
        return out


@dataclass(frozen=True)
class SelectionResult:
    """Output of :func:`select_grasps`.

    Attributes:
        candidates: feasible candidates, best first.
        frame: the object frame (box).
        profiles: the width profiles along both closing axes.
        profile_smoothness: s of each closing axis' profile, shape (2,).
        profile_m: the largest |f''| of each profile (normalised units), shape (2,).
        fourier_coeffs: series coefficients per axis (normalised units), shape (2, 1 + 2 harmonics).
        segmentation: what was removed and kept.
        n_dropped: candidates dropped because the hand cannot open around them.
    """

    candidates: list[GraspCandidate]
    frame: ObjectFrame
    profiles: WidthProfiles
    profile_smoothness: np.ndarray
    profile_m: np.ndarray
    fourier_coeffs: np.ndarray
    segmentation: Segmentation
    n_dropped: int = 0
    extras: dict = field(default_factory=dict)

    @property
    def best(self) -> GraspCandidate | None:
        """The top candidate, or ``None`` if every candidate was dropped."""
        return self.candidates[0] if self.candidates else None

    def to_json_dict(self, extended: bool = False) -> dict:
        """``{"candidates": [...]}`` with each candidate's keys exactly :data:`JSON_KEYS` (SI units)."""
        return {"candidates": [c.to_json_dict(extended) for c in self.candidates]}


def _yaw_of(closing_world: np.ndarray, up: np.ndarray) -> float:
    """Yaw of a (sign-free) closing direction about up, in (-pi/2, pi/2] (rad)."""
    yaw = float(np.arctan2(closing_world[1], closing_world[0]))
    if yaw <= -np.pi / 2:
        yaw += np.pi
    elif yaw > np.pi / 2:
        yaw -= np.pi
    return yaw


def select_grasps(
    points: npt.ArrayLike, config: SelectionConfig | None = None, *, frame_method: str = "upright"
) -> SelectionResult:
    """Rank top-down grasp candidates on the object seen in a point cloud.

    Args:
        points: array-like, shape (N, 3), world frame (m), z up: a full view (table + object) or an
            already segmented object cloud.
        config: pipeline parameters; ``None`` uses the defaults.
        frame_method: ``"upright"`` (default) or ``"open3d"``, see :mod:`graspprim.features.object_frame`.

    Returns:
        The ranked candidates and the intermediate results.

    Raises:
        CloudError: for an invalid cloud (shape, empty, NaN/inf, fewer than ``config.min_points``).
        SegmentationError: if no object cluster of ``config.min_points`` points remains.
    """
    config = config or SelectionConfig()
    points_world = check_points(points, min_points=config.min_points)
    up_world = np.asarray(config.up_world, dtype=float)
    up_world = up_world / np.linalg.norm(up_world)
    seg = segment_object(points_world, up_world, config.segmentation, min_points=config.min_points)
    up = seg.plane.normal if seg.plane is not None else up_world
    support = seg.plane.offset if seg.plane is not None else None
    frame = object_frame(seg.points_object, up, support, frame_method)
    return rank_in_frame(seg, frame, up, config)


def rank_in_frame(seg: Segmentation, frame: ObjectFrame, up: np.ndarray, config: SelectionConfig) -> SelectionResult:
    """The part of :func:`select_grasps` after the box frame: slicing, descriptors, scores, ranking.

    Args:
        seg: the segmentation (its object points are sliced).
        frame: the object frame.
        up: unit up vector (3,), the frame's z axis.
        config: pipeline parameters.

    Returns:
        The ranked result.
    """
    points_object = frame.points_object_from_world(seg.points_object)
    profiles = width_profiles(
        points_object, frame.extents, config.slice_interval, config.fine_step, config.min_profile_bins,
        config.width_trim,
    )
    hand, rule = config.hand, config.primitive_rule
    thickness = float(frame.extents[2])
    z_c = profiles.z_candidates
    h = relative_position(z_c, 0.0, profiles.z_top)
    z_high = np.minimum(z_c + hand.finger_length, profiles.z_top)
    limit = hand.open_distance - config.open_clearance

    candidates: list[GraspCandidate] = []
    s_axes, m_axes, coeffs_axes = np.zeros(2), np.zeros(2), []
    n_dropped = 0
    for k in CLOSING_AXES:
        s, m, coeffs = smoothness(
            profiles.z_fine, profiles.widths_fine[k], profiles.z_top, profiles.length,
            config.harmonics, config.smoothness_threshold, config.smoothness_margin,
        )  # fmt: skip
        s_axes[k], m_axes[k] = s, m
        coeffs_axes.append(coeffs)
        c, case, _ = quadratic_curvature(
            profiles.z_fine, profiles.widths_fine[k], z_c, z_high, hand.open_distance,
            config.flat_tolerance, config.not_bending_curvature,
        )  # fmt: skip
        closing = frame.R_object_to_world[:, k]
        yaw = _yaw_of(closing, up)
        widths = profiles.widths_candidates[k]
        score = config.alpha * s + config.beta * c + config.gamma * h
        positions = frame.center_world[None, :] + z_c[:, None] * up[None, :]
        for i in range(z_c.shape[0]):
            if widths[i] >= limit:
                n_dropped += 1
                continue
            candidates.append(
                GraspCandidate(
                    position=positions[i], approach=-up, closing=closing, yaw=yaw, width=float(widths[i]),
                    thickness=thickness, smoothness=float(s), curvature=float(c[i]),
                    curvature_case=CURVATURE_CASES[int(case[i])], relative_position=float(h[i]),
                    score=float(score[i]), primitive=rule.classify(widths[i], thickness), closing_axis=k,
                    height=float(z_c[i]),
                )  # fmt: skip
            )
    candidates.sort(key=lambda g: (-round(g.score, 12), round(g.width, 9), -g.height, g.closing_axis))
    return SelectionResult(
        candidates=candidates, frame=frame, profiles=profiles, profile_smoothness=s_axes, profile_m=m_axes,
        fourier_coeffs=np.stack(coeffs_axes), segmentation=seg, n_dropped=n_dropped,
    )  # fmt: skip
