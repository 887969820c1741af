"""The object as the depth view perceives it: what the grasp planner takes when the hand works from the camera.

Built only from one cloud's feature pipeline (:func:`graspprim.features.selection.select_grasps`, paper 004 Sec.
IV): the upright box frame (centre, yaw, extents), the supporting plane, the section outline of the seen points
and the grasp candidate the hand executes -- the best-ranked one that closes across the box's shorter side (as
the soft hand's planner closes every primitive), the best overall when none does: on a pen or an AA battery the
top-ranked candidate may close along the length, where the rule then picks wrapping for a 10 mm object.

A single view sees the object's near side; the outline is completed by mirroring the seen points through the box
centre (the box is the seen points' minimum-area rectangle, so a box, a cylinder or a cup seen from above and in
front comes out whole).

A single view of a ball or a fruit sees its front upper cap only, and the box of those points sits 7-9 mm toward
the camera; where a sphere fits the seen points (RMS under :data:`SPHERE_MAX_REL_RMS` of its radius, its centre a
radius above the table, its radius a plausible half-width of the box), the object is that sphere: its centre, and a
circular outline of its radius (0.5 mm from the true centre on the apple and the tennis ball).

A thin flat object standing on edge in a stand (a phone, a card) floats above the table in the view, since the
camera does not see the stand: its bottom is the lowest seen point when that is more than :data:`STAND_GAP_M`
above the plane and the box is flat (thinner than :data:`STAND_MAX_THICKNESS_M`, more than twice as tall and
long as thick). Everything else rests on the plane.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from graspprim.features.selection import SelectionResult

__all__ = ["SPHERE_MAX_REL_RMS", "STAND_GAP_M", "STAND_MAX_THICKNESS_M", "PerceivedObject", "perceive_object"]

#: Lowest seen point above the plane beyond which a flat object stands on something the camera does not see
#: (m): objects on the table show their lowest points 5-7 mm up (the segmentation drops 5 mm above the plane).
STAND_GAP_M = 0.008
#: Seen thickness below which an upright flat box may stand on edge (m): the stands hold boxes under 40 mm, and
#: the view adds 1-4 mm of depth noise to a face seen edge-on.
STAND_MAX_THICKNESS_M = 0.044
#: A sphere fit is taken when its RMS residual is below this share of its radius: 2.5-3 % on the apple and the
#: tennis ball; 4.9 % on the lemon, an ellipsoid whose 70 mm length the sphere's circle would shorten (the oracle
#: dropped it twice from that wrap); 12-16 % on cups, cylinders and boxes, whose planes a huge sphere can also fit
#: well but never with its centre a radius above the table.
SPHERE_MAX_REL_RMS = 0.04
_OUTLINE_ANGLES = np.linspace(0.0, 2.0 * np.pi, 72, endpoint=False)


@dataclass(frozen=True)
class PerceivedObject:
    """One view's object (world frame, metres, radians).

    Attributes:
        center_xy_world: (2,) box centre in the table plane.
        yaw_rad: angle of the box's x axis (its longer horizontal side) from the world x axis.
        extents_m: (3,) box extents along x, y and up, from its bottom (``base_z_m``) to its highest point.
        base_z_m: the box's bottom: the plane's height, or the lowest seen point on a stand.
        table_z_m: the supporting plane's height (0 when no plane was found).
        on_stand: the object stands on edge on something the camera does not see.
        outline_xy_m: (K, 2) vertices of the convex section outline in the box frame about its centre.
        shape: ``box`` (the seen points' box) or ``sphere`` (a sphere fitted to them gives centre and outline).
        candidate_rank: the executed candidate's index in the ranked candidates (0 = best).
        primitive: its primitive by the width/thickness rule.
        closing_axis: its closing axis (0 x, 1 y).
        slice_height_m: its slice height above the box centre.
        width_m: its width (the extent along the closing axis).
        thickness_m: its thickness (the extent along the approach).
        n_points: points of the object cluster.
    """

    center_xy_world: np.ndarray
    yaw_rad: float
    extents_m: np.ndarray
    base_z_m: float
    table_z_m: float
    on_stand: bool
    outline_xy_m: np.ndarray
    candidate_rank: int
    primitive: str
    closing_axis: int
    slice_height_m: float
    width_m: float
    thickness_m: float
    n_points: int
    shape: str = "box"

    def to_json_dict(self) -> dict[str, Any]:
        """JSON-ready values (``POST /v1/grasp``'s ``object``), read back by the planner's geometry."""
        return {"center_xy_world": [float(v) for v in self.center_xy_world], "yaw_rad": float(self.yaw_rad),
                "extents_m": [float(v) for v in self.extents_m], "base_z_m": float(self.base_z_m),
                "table_z_m": float(self.table_z_m), "on_stand": bool(self.on_stand),
                "outline_xy_m": [[round(float(x), 6), round(float(y), 6)] for x, y in self.outline_xy_m],
                "candidate_rank": int(self.candidate_rank), "primitive": self.primitive,
                "closing_axis": int(self.closing_axis), "slice_height_m": float(self.slice_height_m),
                "width_m": float(self.width_m), "thickness_m": float(self.thickness_m),
                "n_points": int(self.n_points), "shape": self.shape}


def _outline(points_box_xy: np.ndarray) -> np.ndarray:
    """Convex hull vertices (K, 2) of the seen points and their mirror image through the box centre."""
    from scipy.spatial import ConvexHull, QhullError

    both = np.vstack([points_box_xy, -points_box_xy])
    try:
        return both[ConvexHull(both).vertices]
    except (QhullError, ValueError):  # all on a line: its two ends
        ends = both[np.argsort(both @ np.array([1.0, 1e-3]))]
        return ends[[0, -1]]


def _sphere(points_world: np.ndarray, table_z: float, box_xy_extents: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Centre (3,) and radius (m) of a sphere resting on the table that fits the points (N, 3), else ``None``."""
    design = np.column_stack([2.0 * points_world, np.ones(len(points_world))])
    solution, *_ = np.linalg.lstsq(design, (points_world**2).sum(axis=1), rcond=None)
    centre = solution[:3]
    radius_sq = solution[3] + centre @ centre
    if radius_sq <= 0:
        return None
    radius = float(np.sqrt(radius_sq))
    rms = float(np.sqrt(np.mean((np.linalg.norm(points_world - centre, axis=1) - radius) ** 2)))
    rests = abs(centre[2] - table_z - radius) < 0.25 * radius  # a ball lies on the table, its centre a radius up
    plausible = 0.3 * box_xy_extents.max() <= radius <= 0.75 * box_xy_extents.max()
    return (centre, radius) if rms < SPHERE_MAX_REL_RMS * radius and rests and plausible else None


def perceive_object(result: SelectionResult) -> PerceivedObject | None:
    """The perceived object of a selection result, ``None`` without a feasible candidate.

    Args:
        result: :func:`~graspprim.features.selection.select_grasps` of one view (upright frame).
    """
    if not result.candidates:
        return None
    rank = next((i for i, c in enumerate(result.candidates) if c.closing_axis == 1), 0)
    chosen = result.candidates[rank]
    frame, seg = result.frame, result.segmentation
    up = frame.R_object_to_world[:, 2]
    heights = seg.points_object @ up
    table = float(seg.plane.offset) if seg.plane is not None else 0.0
    top, lowest = float(heights.max()), float(heights.min())
    x_len, y_len = float(frame.extents[0]), float(frame.extents[1])
    flat = y_len < STAND_MAX_THICKNESS_M and top - lowest > 2 * y_len and x_len > 2 * y_len
    on_stand = bool(seg.plane is not None and flat and lowest - table > STAND_GAP_M)
    base = lowest if on_stand else min(table, lowest)
    axis_x = frame.R_object_to_world[:, 0]
    centre_xy, shape = np.asarray(frame.center_world[:2], dtype=float), "box"
    sphere = None if on_stand or seg.plane is None else _sphere(seg.points_object, table, frame.extents[:2])
    if sphere is not None:
        centre_xy, shape = sphere[0][:2], "sphere"
        x_len = y_len = 2.0 * sphere[1]
        outline = sphere[1] * np.column_stack([np.cos(_OUTLINE_ANGLES), np.sin(_OUTLINE_ANGLES)])
    else:
        outline = _outline(frame.points_object_from_world(seg.points_object)[:, :2])
    return PerceivedObject(
        center_xy_world=centre_xy, yaw_rad=float(np.arctan2(axis_x[1], axis_x[0])),
        extents_m=np.array([x_len, y_len, top - base]), base_z_m=base, table_z_m=table, on_stand=on_stand,
        outline_xy_m=outline, candidate_rank=rank, primitive=chosen.primitive,
        closing_axis=int(chosen.closing_axis), slice_height_m=float(chosen.height), width_m=float(chosen.width),
        thickness_m=float(chosen.thickness), n_points=int(len(seg.points_object)), shape=shape)
