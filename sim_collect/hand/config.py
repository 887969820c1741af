"""Geometry and drive parameters of the soft suction hand (paper 004, Fig. 3).

All lengths in metres, angles in degrees where the name says ``_deg``. The MJCF in
``sim_collect/hand/soft_hand.xml`` is generated from these numbers by
:mod:`graspprim.sim_collect.hand.mjcf`, so the two can never disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from graspprim.sim_collect.errors import ConfigError

MOTOR_ANGLE_MAX_DEG = 180.0
ANGLE_BIN_DEG = 5.0  # 36 bins over 0..180 deg, as the paper discretises A
N_ANGLE_BINS = 36
N_PADS = 8  # 4 suction/tactile groups per finger
PAD_NAMES = (
    "left_proximal", "left_middle", "left_distal", "left_tip",
    "right_proximal", "right_middle", "right_distal", "right_tip",
)  # fmt: skip


@dataclass(frozen=True)
class HandConfig:
    """Soft hand parameters.

    Attributes:
        link_length: length of each of the 4 finger links (m); finger length l = 4 * link_length.
        fingertip_thickness: w in Fig. 3, the pad's extent along the finger (m); features slice at w/2.
        finger_width: extent of the finger across the closing plane (m).
        root_spacing: distance between the two finger roots on the palm (m).
        splay_deg: outward angle of each straight finger at A = 0 (deg); the open hand is a V, so the
            fingertips sweep down to their lowest point and then inward as the hand closes, which
            lets them pinch small objects at table height.
        tendon_ratio: r in tendon length = sum(q_finger) - r * A (rad per rad of motor).
        tendon_stiffness: elastic tendon stiffness (N m / rad); after contact the squeeze grows with A.
        joint_stiffness: return springs of the 4 joints, proximal to tip (N m / rad).
        joint_damping: damping of each finger joint (N m s / rad).
        suction_gain: suction force of one sealed cup at full vacuum (N).
        motor_speed_deg_s: closing rate of the drive motor during an execution (deg/s).
    """

    link_length: float = 0.032
    fingertip_thickness: float = 0.020
    finger_width: float = 0.030
    root_spacing: float = 0.040
    splay_deg: float = 25.0
    tendon_ratio: float = 0.7
    tendon_stiffness: float = 0.6
    joint_stiffness: tuple[float, float, float, float] = (0.05, 0.1, 0.3, 0.6)
    joint_damping: float = 0.01
    suction_gain: float = 1.0
    motor_speed_deg_s: float = 120.0

    def __post_init__(self) -> None:
        for name in ("link_length", "fingertip_thickness", "finger_width", "root_spacing",
                     "tendon_ratio", "tendon_stiffness", "suction_gain", "motor_speed_deg_s"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"HandConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if len(self.joint_stiffness) != 4 or min(self.joint_stiffness) <= 0:
            raise ConfigError(f"HandConfig.joint_stiffness must be 4 positive values, got {self.joint_stiffness!r}")

    @property
    def finger_length(self) -> float:
        """l in Fig. 3 (m)."""
        return 4 * self.link_length

    @property
    def open_distance(self) -> float:
        """d in Fig. 3: fingertip distance when fully open (m)."""
        return self.root_spacing + 2 * self.finger_length * math.sin(math.radians(self.splay_deg))


def angle_bin(angle_deg: float) -> int:
    """The paper's discretisation of the motor angle: floor(A / 5 deg), clipped to 0..35."""
    return int(min(max(angle_deg, 0.0) // ANGLE_BIN_DEG, N_ANGLE_BINS - 1))
