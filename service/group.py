"""One data group as the service receives it, and its encoding into the models' feature row.

A group is ``{"mode", "tactile", "pressure", "angle_deg"}``: the primitive (1 fingertip, 2 palm, 3 wrapping, or
its name), 8 tactile bits, 8 suction bits and the motor angle in degrees (0-180). The models read it as in
:mod:`graspprim.models.features`: ``M`` one-hot, the 16 bits, and ``A_bin = floor(A / 5)`` clipped to 0..35.

Validation itself is :class:`graspprim.service.schemas.Group` (HTTP) / ``StreamMessage`` (WebSocket).
"""

from __future__ import annotations

__all__ = ["MODE_NAMES", "GroupValues", "angle_bin", "encode_current", "mode_number"]

MODE_NAMES = {"fingertip": 1, "palm": 2, "wrapping": 3}
_N_BINS = 36
GroupValues = tuple[int, tuple[int, ...], tuple[int, ...], int]


def angle_bin(angle_deg: float) -> int:
    """Motor-angle bin 0..35 of an angle in degrees (5-degree bins, 180 falls in bin 35)."""
    return min(_N_BINS - 1, max(0, int(angle_deg // 5)))


def mode_number(mode: int | str) -> int:
    """Primitive number 1..3 of ``mode`` (a number or a name); assumes it was validated."""
    return MODE_NAMES[mode] if isinstance(mode, str) else int(mode)


def encode_current(M: int, T: tuple[int, ...], P: tuple[int, ...], A_bin: int) -> list[float]:
    """The 20 current-group features (:data:`graspprim.models.features.GROUP_FEATURES` order)."""
    return [float(M == 1), float(M == 2), float(M == 3), *map(float, T), *map(float, P), float(A_bin)]
