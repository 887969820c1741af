"""The three grasp primitives of paper 004 (Sec. III) as pre-grasp hand poses.

Poses are planned on the object's nominal pose (centred at the origin, yaw 0); the collection
loop then perturbs the object's real pose, as a perception error would.

* **fingertip** (top approach): the fingertip pads are aimed at the object's centre; for objects
  lying on the table the palm is set so that the closing tips brush the table and their pads meet
  at table height (TIP_SWEEP_CLEARANCE), pinching the object's sides down to a toothpick's.
* **palm** (top approach): a thin flat object standing on edge is inserted as deep as possible,
  until its top edge is 2 mm from the palm -- unless the fingers are longer than the object is
  tall: a finger closing on a thin object swings about its root nearly straight, so its tip would
  pass under the object's lower edge and meet the other finger there, never squeezing the object.
  Such an object is inserted only as deep as brings the closed fingertip pads onto its lower edge
  (:func:`pinch_depth`): the tips pinch the faces and curl in under the edge, so the object rests
  on them (the paper's "palm plying up") instead of toppling about a pinch line below its centre
  of mass. The thicker the object, the more edge there is to rest on: the pad centre sits
  w/2 - 2 * thickness from the edge (at most 14 mm below it), so a phone (8 mm) or a 14 mm book
  is carried by the tips curled under its edge, while a card or a pamphlet (< 1 mm, no edge to
  speak of) gets the whole pad on its faces and is held by friction.
* **wrapping** (side approach, horizontal closing plane): the palm stops short of the object's
  near face by a gap set from the object's width, so the fingers wrap around it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.hand.config import HandConfig
from graspprim.sim_collect.hand.mjcf import FINGER_THICKNESS, PAD_DEPTH
from graspprim.sim_collect.world.catalog import ObjectSpec
from graspprim.sim_collect.world.scene import needs_slot, support_height

PRIMITIVES = ("fingertip", "palm", "wrapping")  # M = 1, 2, 3 as in the paper
PRIMITIVE_CODE = {name: i + 1 for i, name in enumerate(PRIMITIVES)}
APPROACH_OF = {"fingertip": "top", "palm": "top", "wrapping": "side"}
TABLE_CLEARANCE = 0.002  # m, lowest fingertip point above the table
# Fingertip primitive on an object lying on the table: the palm height at which the closing tips brush
# the table (the V-shaped open hand sweeps the tips down, then inward, curling; the wedge pads' lower
# edges reach table height as they meet), so the pads pinch objects down to a toothpick's 1.7 mm.
TIP_SWEEP_CLEARANCE = -0.0035  # m, relative to a straight vertical finger
TIP_PAD_OFFSET = 0.010  # m, fingertip pad centre above the tip's end (the pad is flush with it)
PALM_PAD_HEIGHT_MIN = -0.014  # m, lowest closed fingertip pad centre relative to a short flat object's lower edge
STANDOFF = 0.05  # m, pre-grasp distance back along the approach


@dataclass(frozen=True)
class GraspPose:
    """A pre-grasp pose of the palm centre in the world frame.

    Attributes:
        primitive: ``fingertip``, ``palm`` or ``wrapping``.
        approach: ``top`` or ``side`` (see :class:`graspprim.sim_collect.world.scene.SceneOptions`).
        palm_pos_world: (3,) palm centre at the grasp (m).
        yaw_rad: wrist yaw about world z (rad).
        approach_dir_world: (3,) unit vector the hand moves along to reach the grasp.
    """

    primitive: str
    approach: str
    palm_pos_world: np.ndarray
    yaw_rad: float
    approach_dir_world: np.ndarray

    @property
    def code(self) -> int:
        """M in the paper's data group (1 fingertip, 2 palm, 3 wrapping)."""
        return PRIMITIVE_CODE[self.primitive]

    def standoff_pos_world(self) -> np.ndarray:
        """Where the approach starts: STANDOFF back along the approach direction (m)."""
        return self.palm_pos_world - STANDOFF * self.approach_dir_world


def section_outline(spec: ObjectSpec, n: int = 72) -> np.ndarray:
    """Outline of the object's horizontal cross-section at its widest, in its own frame (m), (n, 2)."""
    ex, ey, _ = spec.extents()
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    if spec.shape == "mesh":  # the convex outline of the mesh seen from above, sampled by angle
        from scipy.spatial import ConvexHull

        eq = ConvexHull(np.asarray(spec.prepared_mesh().vertices_m)[:, :2]).equations  # n . p + c <= 0 inside
        u = np.stack([np.cos(t), np.sin(t)], axis=1)
        along = u @ eq[:, :2].T
        with np.errstate(divide="ignore"):
            radius = np.where(along > 1e-12, -eq[:, 2] / along, np.inf).min(axis=1)
        return u * radius[:, None]
    if spec.shape == "box":
        u = np.stack([np.cos(t), np.sin(t)], axis=1)
        scale = np.max(np.abs(u) / np.array([ex / 2, ey / 2]), axis=1)
        return u / scale[:, None]  # the rectangle, sampled by angle
    if spec.shape == "capsule":
        r, half = spec.size["radius"], spec.size["length"] / 2
        pts = np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
        pts[:, 0] += np.where(pts[:, 0] >= 0, half, -half)
        return pts
    return np.stack([ex / 2 * np.cos(t), ey / 2 * np.sin(t)], axis=1)  # circle or ellipse


def wrap_gap(outline_xy: np.ndarray, hand: HandConfig, margin: float = 0.004) -> float:
    """Palm-to-object gap of the wrapping primitive, set from the object's width profile (m).

    The open hand is a V: at distance s in front of the palm the fingers' inner faces are
    root_spacing/2 + s*tan(splay) - inner_offset from the axis. The palm stops as close as the
    object's section still fits between them with ``margin`` to spare, so the fingers reach around
    its widest part when they close.

    Args:
        outline_xy: (n, 2) section outline with x along the approach and y along the closing
            direction, centred on the object (m).
        hand: hand parameters.
        margin: clearance to keep on each side (m).
    """
    tan = math.tan(math.radians(hand.splay_deg))
    inner = (FINGER_THICKNESS / 2 + PAD_DEPTH) / math.cos(math.radians(hand.splay_deg))
    s_rel = outline_xy[:, 0] - outline_xy[:, 0].min()  # distance behind the near face
    need = (np.abs(outline_xy[:, 1]) + margin - hand.root_spacing / 2 + inner) / tan - s_rel
    return max(0.005, float(need.max()))


def pinch_depth(hand: HandConfig, half_thickness: float) -> float:
    """Depth below the palm of the fingertip pad centre when a closing finger meets a thin object (m).

    The tendon bends mostly the compliant root joint (return springs stiffen toward the tip), so a
    finger closing on a thin object is close to a straight bar swinging about its root: its inner
    face at distance s along the finger is at ``root_spacing/2 - s sin(theta) - h cos(theta)`` from
    the hand's axis (h = finger half-thickness + pad depth, theta its inward tilt from vertical).
    This solves for the tilt at which the tip pad centre (s = l - TIP_PAD_OFFSET) touches a face
    ``half_thickness`` from the axis and returns that point's depth ``s cos(theta) - h sin(theta)``.

    Args:
        hand: hand parameters.
        half_thickness: half the object's extent along the closing direction (m).
    """
    s = hand.finger_length - TIP_PAD_OFFSET
    h = FINGER_THICKNESS / 2 + PAD_DEPTH
    reach = hand.root_spacing / 2 - half_thickness  # s sin(theta) + h cos(theta) = reach
    rho = math.hypot(s, h)
    theta = math.asin(min(1.0, max(-1.0, reach / rho))) - math.atan2(h, s)
    theta = max(theta, -math.radians(hand.splay_deg))  # a wide object is met before the finger is vertical
    return s * math.cos(theta) - h * math.sin(theta)


def check_primitive(primitive: str) -> str:
    """Return ``primitive`` if valid, else raise naming the allowed values."""
    if primitive not in PRIMITIVES:
        raise ConfigError(f"primitive must be one of {list(PRIMITIVES)}, got {primitive!r}")
    return primitive


def plan_grasp(spec: ObjectSpec, primitive: str, hand: HandConfig | None = None) -> GraspPose:
    """The pre-grasp pose of ``primitive`` for ``spec`` at its nominal pose."""
    hand = hand or HandConfig()
    check_primitive(primitive)
    ex, ey, ez = spec.extents()
    base = support_height(spec, hand) if needs_slot(spec) else 0.0
    top = base + ez
    centre_z = base + ez / 2
    length = hand.finger_length
    if primitive == "wrapping":
        # Close across the narrower horizontal side, approaching along the longer one.
        yaw = 0.0 if ey <= ex else math.pi / 2
        outline = section_outline(spec)
        if ey > ex:
            outline = outline[:, ::-1]
            depth = ey
        else:
            depth = ex
        gap = wrap_gap(outline, hand)
        z = min(max(centre_z, hand.finger_width / 2 + 0.004), max(top - 0.01, hand.finger_width / 2 + 0.004))
        approach = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        pos = -approach * (depth / 2 + gap) + np.array([0.0, 0.0, z])
        return GraspPose(primitive, "side", pos, yaw, approach)
    # Top approach: hand x (closing) along the narrower horizontal side.
    yaw = math.pi / 2 if ey <= ex else 0.0
    if primitive == "fingertip":
        z = max(centre_z + length - TIP_PAD_OFFSET, length + TIP_SWEEP_CLEARANCE)
    else:
        z = max(top + 0.002, length + TABLE_CLEARANCE)
        if needs_slot(spec):  # a short object: keep the closed fingertip pads on its faces (see pinch_depth)
            t = min(ex, ey)
            pad_height = max(PALM_PAD_HEIGHT_MIN, hand.fingertip_thickness / 2 - 2.0 * t)
            z = max(z, base + pad_height + pinch_depth(hand, t / 2))
    return GraspPose(primitive, "top", np.array([0.0, 0.0, z]), yaw, np.array([0.0, 0.0, -1.0]))
