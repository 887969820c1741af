"""The paper's size rule that maps an object's width and thickness to a grasp primitive (paper 004, Sec. III).

Paper 004: "If the width and thickness are both small enough (width < 18 mm, thickness < 36 mm), the gripper
would choose the first grasp primitive. But when the object is wider and wider, only the second grasp
primitive can solve the problem. [...] as long as the width of object is beyond threshold value, the gripper
have to carry out the third grasp primitive [...] regardless of how large the thickness is."

Terms: *width* is the object's extent along the fingers' closing direction, *thickness* its extent along
the approach direction (how deep it would enter the hand), both in metres.

The thresholds are derived from the hand (:class:`~graspprim.sim_collect.hand.config.HandConfig`) so that the
paper's hand (fingertip thickness w = 20 mm) gives the paper's 18 mm / 36 mm:

* fingertip: ``width < 0.9 w`` (18 mm) and ``thickness < 1.8 w`` (36 mm): the object fits between the two
  fingertip pads, whose suction cups are ~w across, and does not reach past the distal pad;
* palm: otherwise, while ``width < root_spacing`` (40 mm for the default hand): a thin flat object passes
  between the finger roots, so it can be inserted as deep as the palm whatever its thickness;
* wrapping: ``width >= root_spacing``, regardless of thickness: the fingers must bend around the object.

This module deliberately imports nothing heavy (no open3d, no MuJoCo): the data collector and the
primitive-choice classifiers use it as their baseline.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from graspprim.features.errors import SelectionConfigError

Primitive = Literal["fingertip", "palm", "wrapping"]
PRIMITIVES: tuple[str, ...] = ("fingertip", "palm", "wrapping")
#: Paper 004 numbering of the primitives (the dataset's ``M``): 1 fingertip, 2 palm, 3 wrapping.
PRIMITIVE_IDS: dict[str, int] = {"fingertip": 1, "palm": 2, "wrapping": 3}

# Ratios that turn the paper's 18 mm / 36 mm into multiples of its fingertip thickness w = 20 mm.
FINGERTIP_WIDTH_PER_W = 0.9
FINGERTIP_THICKNESS_PER_W = 1.8


@dataclass(frozen=True)
class PrimitiveRule:
    """Width/thickness thresholds of the primitive rule (all in metres).

    Attributes:
        fingertip_width_max: widths strictly below this (and thin enough) use the fingertip primitive.
        fingertip_thickness_max: thicknesses strictly below this (and narrow enough) use fingertips.
        palm_width_max: other objects narrower than this go into the palm; wider ones are wrapped.
    """

    # Paper 004: 18 mm.
    fingertip_width_max: float = 0.018
    # Paper 004: 36 mm.
    fingertip_thickness_max: float = 0.036
    # The default hand's finger-root spacing.
    palm_width_max: float = 0.040

    def __post_init__(self) -> None:
        for name in ("fingertip_width_max", "fingertip_thickness_max", "palm_width_max"):
            value = getattr(self, name)
            if not value > 0:
                raise SelectionConfigError(f"PrimitiveRule.{name} must be > 0 (m), got {value!r}")
        if self.palm_width_max <= self.fingertip_width_max:
            raise SelectionConfigError(
                f"PrimitiveRule.palm_width_max ({self.palm_width_max}) must exceed fingertip_width_max "
                f"({self.fingertip_width_max})"
            )

    @classmethod
    def from_hand(cls, hand: object | None = None) -> PrimitiveRule:
        """Derive the thresholds from a hand's fingertip thickness w and finger-root spacing.

        Args:
            hand: a :class:`~graspprim.sim_collect.hand.config.HandConfig` (anything with
                ``fingertip_thickness`` and ``root_spacing`` in metres); ``None`` uses the default hand.

        Returns:
            The rule; for the default hand (w = 20 mm) it reproduces the paper's 18 mm / 36 mm.
        """
        if hand is None:
            from graspprim.sim_collect.hand.config import HandConfig

            hand = HandConfig()
        w = float(hand.fingertip_thickness)
        return cls(
            fingertip_width_max=FINGERTIP_WIDTH_PER_W * w,
            fingertip_thickness_max=FINGERTIP_THICKNESS_PER_W * w,
            palm_width_max=float(hand.root_spacing),
        )

    def classify(self, width: float, thickness: float) -> Primitive:
        """Choose the primitive for an object of the given size.

        Args:
            width: extent along the closing direction (m).
            thickness: extent along the approach direction (m).

        Returns:
            ``"fingertip"``, ``"palm"`` or ``"wrapping"``.

        Raises:
            SelectionConfigError: if a size is negative or not finite.
        """
        width, thickness = float(width), float(thickness)
        if not (width >= 0 and thickness >= 0) or width == float("inf") or thickness == float("inf"):
            raise SelectionConfigError(
                f"width and thickness must be finite and >= 0 (m), got width={width!r}, thickness={thickness!r}"
            )
        if width < self.fingertip_width_max and thickness < self.fingertip_thickness_max:
            return "fingertip"
        if width < self.palm_width_max:
            return "palm"
        return "wrapping"

    def primitive_id(self, width: float, thickness: float) -> int:
        """The paper's numeric primitive ``M`` (1 fingertip, 2 palm, 3 wrapping) for the given size (m)."""
        return PRIMITIVE_IDS[self.classify(width, thickness)]
