"""One data group as the service receives it, and its encoding into the models' feature row.

A group is ``{"mode", "tactile", "pressure", "angle_deg"}``: the primitive (1 fingertip, 2 palm, 3 wrapping, or
its name), 8 tactile bits, 8 suction bits and the motor angle in degrees (0-180), plus the optional ``load_nm``,
the drive servo's load reading in N·m. The models read it as in :mod:`graspprim.models.features`: ``M``
one-hot, the 16 bits, and ``A_bin = floor(A / 5)`` clipped to 0..35; a model of the ``paper+load`` input set
(:mod:`graspprim.models.inputs`, its card's ``inputs``) also reads the load -- raw N·m, or for the decision tree
its 0.05 N·m bin (:func:`graspprim.models.inputs.load_bin`) -- and a paper model ignores it.

Validation itself is :class:`graspprim.service.schemas.Group` (HTTP) / ``StreamMessage`` (WebSocket).
"""

from __future__ import annotations

__all__ = ["MODE_NAMES", "GroupValues", "angle_bin", "encode_current", "mode_number"]

MODE_NAMES = {"fingertip": 1, "palm": 2, "wrapping": 3}
_N_BINS = 36
GroupValues = tuple[int, tuple[int, ...], tuple[int, ...], int] | tuple[int, tuple[int, ...], tuple[int, ...], int,
                                                                        float | None]
"""``(M, T, P, A_bin)`` or ``(M, T, P, A_bin, load_nm)``; ``load_nm`` (N·m) may be ``None`` (not sent)."""


def angle_bin(angle_deg: float) -> int:
    """Motor-angle bin 0..35 of an angle in degrees (5-degree bins, 180 falls in bin 35)."""
    return min(_N_BINS - 1, max(0, int(angle_deg // 5)))


def mode_number(mode: int | str) -> int:
    """Primitive number 1..3 of ``mode`` (a number or a name); assumes it was validated."""
    return MODE_NAMES[mode] if isinstance(mode, str) else int(mode)


def encode_current(M: int, T: tuple[int, ...], P: tuple[int, ...], A_bin: int,
                   load_nm: float | None = None) -> list[float]:
    """The 20 current-group features (:data:`graspprim.models.features.GROUP_FEATURES` order), and the raw load
    (N·m) as a 21st when ``load_nm`` is given (the ``paper+load`` row of every model but the tree)."""
    row = [float(M == 1), float(M == 2), float(M == 3), *map(float, T), *map(float, P), float(A_bin)]
    if load_nm is not None:
        row.append(float(load_nm))
    return row
