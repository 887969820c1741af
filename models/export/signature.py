"""How an exported model's inputs map to a group as the hand measures it, and the rows to check it on.

The card's input names decide the exported signature. Names the group itself gives are derived inside the
typed entry point ``graspprim_stop(int mode, uint8_t tactile, uint8_t pressure, float angle_deg, ...)``:

======================  ==========================================================================
input name              computed from the typed arguments
======================  ==========================================================================
``M_1``, ``M_2``, ``M_3``  ``mode == k`` (1 fingertip, 2 palm, 3 wrapping)
``T0`` .. ``T7``        bit i of ``tactile`` (bit 0, the least significant, is ``T0``)
``P0`` .. ``P7``        bit i of ``pressure`` (1 = the cup's vacuum passed -40 kPa)
``A_bin``               ``floor(angle_deg / 5)`` clipped to 0..35, as the collector and the service bin it
``A_deg``               ``angle_deg`` itself
======================  ==========================================================================

The servo load of the ``paper+load`` input set (:mod:`graspprim.models.inputs`) is one more argument
``float L_Nm`` (N·m): ``L_Nm`` is passed through, and the tree's ``L_bin`` is computed from it in C by a binary
search over the float32 loads at which training's binning moves to the next bin (found by bisecting that very
function over the float32 numbers), so the C bin equals training's for every float32 reading, whatever
arithmetic training's rule uses. Every
other name becomes one more ``float`` argument after ``angle_deg``, named after the column, in card order: the
caller passes the value exactly as the design matrix holds it. Inputs that come from earlier groups
(``lag{j}_*``) have no typed form; such a model is exported through the generic ``float features[N]`` entry
point only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from graspprim.models.export.errors import ExportError
from graspprim.sim_collect.hand.config import ANGLE_BIN_DEG, N_ANGLE_BINS

__all__ = ["TYPED_ARGUMENTS", "GroupSignature", "angle_bins", "design_inputs", "group_signature", "typed_inputs",
           "typed_table"]

TYPED_ARGUMENTS = ("mode", "tactile", "pressure", "angle_deg")
LOAD_ARGUMENT = "L_Nm"  # the servo load reading, N·m (graspprim.models.inputs.LOAD_COLUMN)
_BIT = re.compile(r"^([TP])([0-7])$")
_MODE = re.compile(r"^M_([123])$")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class GroupSignature:
    """The typed entry point of one input list.

    Attributes:
        names: The model's input names, in order.
        extras: The names passed as extra ``float`` arguments after ``angle_deg`` (card order).
        load_edges: float32 loads (N·m) at which bins 1, 2, ... begin, when ``L_bin`` is computed from the
            ``L_Nm`` argument (:func:`float32_edges` of training's binning, which puts loads <= 0 in bin 0).
    """

    names: tuple[str, ...]
    extras: tuple[str, ...]
    load_edges: tuple[float, ...] | None = None

    def c_expression(self, name: str) -> str:
        """C99 expression (``float``) of input ``name`` from the typed arguments."""
        if m := _MODE.match(name):
            return f"(mode == {m.group(1)} ? 1.0f : 0.0f)"
        if b := _BIT.match(name):
            arg = "tactile" if b.group(1) == "T" else "pressure"
            return f"(float)(({arg} >> {b.group(2)}) & 1u)"
        if name == "A_bin":
            return "(float)graspprim_angle_bin(angle_deg)"
        if name == "A_deg":
            return "angle_deg"
        if name == "L_bin" and self.load_edges is not None:
            return f"(float)graspprim_load_bin({LOAD_ARGUMENT})"
        return name

    def c_goes_right(self, name: str, threshold: str, binary: bool) -> str:
        """C99 condition "``name`` > ``threshold``" (a split's right branch) on the typed arguments and the locals
        ``a_bin`` / ``l_bin`` of the group entry point; ``binary`` when 0 <= threshold < 1 (a bit test suffices)."""
        if m := _MODE.match(name):
            return f"mode == {m.group(1)}" if binary else f"!((mode == {m.group(1)} ? 1.0 : 0.0) <= {threshold})"
        if b := _BIT.match(name):
            arg = "tactile" if b.group(1) == "T" else "pressure"
            bit = f"(({arg} >> {b.group(2)}) & 1u)"
            return bit if binary else f"!((double){bit} <= {threshold})"
        if name == "A_bin":
            return f"!(a_bin <= {threshold})"
        if name == "A_deg":
            return f"!(angle_deg <= {threshold})"
        if name == "L_bin" and self.load_edges is not None:
            return f"!(l_bin <= {threshold})"
        return f"!({name} <= {threshold})"

    def c_parameters(self) -> str:
        """The typed entry point's parameter list."""
        return ", ".join(["int mode", "uint8_t tactile", "uint8_t pressure", "float angle_deg",
                          *(f"float {e}" for e in self.extras)])


def _derived(name: str) -> bool:
    return bool(_MODE.match(name) or _BIT.match(name) or name in ("A_bin", "A_deg"))


def _load_binning() -> Any:
    """The tree's load binning (``graspprim.models.inputs.load_bins``: float64 N·m -> int bins), or ``None``
    where that module is absent."""
    try:
        from graspprim.models.inputs import load_bins
    except ImportError:
        return None
    return load_bins


def _ordered(x: Any) -> np.ndarray:
    """float32 -> int64 keys in the order of the floats (so a bisection can walk every float32)."""
    bits = np.atleast_1d(np.asarray(x, np.float32)).view(np.int32).astype(np.int64)
    return np.where(bits < 0, -(bits & 0x7FFFFFFF), bits)


def _unordered(key: np.ndarray) -> np.ndarray:
    key = np.asarray(key, np.int64)
    return np.where(key < 0, (-key) | 0x80000000, key).astype(np.uint32).view(np.float32)


def float32_edges(binning: Any, lo: float = -1e6, hi: float = 1e6) -> np.ndarray:
    """Bin edges of a non-decreasing binning over float32 inputs, found by bisecting the binning itself.

    Args:
        binning: float64 array -> int bins (fed float32 values widened to float64, as training feeds them).
        lo, hi: Range searched; inputs outside it fall in the bins of ``lo`` / ``hi``.

    Returns:
        float32 (m,) increasing: ``e_k`` is the smallest float32 with ``binning(e_k) >= binning(lo) + k + 1``,
        so ``binning(x) = binning(lo) + #{k : x >= e_k}`` for every float32 x in [lo, hi], whatever arithmetic
        the binning uses.
    """
    def f(x: np.ndarray) -> np.ndarray:
        return np.asarray(binning(np.asarray(x, np.float32).astype(np.float64)), np.int64)

    first, last = (int(v) for v in f(np.asarray([lo, hi], np.float32)))
    targets = np.arange(first + 1, last + 1)
    low = np.full(len(targets), _ordered(lo)[0], np.int64)  # f(low) < target
    high = np.full(len(targets), _ordered(hi)[0], np.int64)  # f(high) >= target
    while (high - low > 1).any():
        mid = (low + high) // 2
        above = f(_unordered(mid)) >= targets
        high, low = np.where(above, mid, high), np.where(above, low, mid)
    return _unordered(high)


def group_signature(names: tuple[str, ...]) -> GroupSignature | None:
    """The typed entry point of ``names``, or ``None`` when some input comes from an earlier group (``lag*``).

    Raises:
        ExportError: an extra input name is not a C identifier or clashes with a typed argument.
    """
    if any(n.startswith("lag") for n in names):
        return None
    binning = _load_binning() if "L_bin" in names else None
    edges = None if binning is None else tuple(float(e) for e in float32_edges(binning))
    extras = tuple(dict.fromkeys(LOAD_ARGUMENT if (n == "L_bin" and edges) else n for n in names if not _derived(n)))
    for e in extras:
        if not _IDENT.match(e) or e in TYPED_ARGUMENTS or e.startswith("graspprim_"):
            raise ExportError(f"input {e!r} cannot be a C argument name (expected an identifier other than "
                              f"{list(TYPED_ARGUMENTS)})")
    return GroupSignature(names=tuple(names), extras=extras, load_edges=edges)


def angle_bins(angle_deg: np.ndarray) -> np.ndarray:
    """``floor(A / 5)`` clipped to 0..35 (int64), the rule of ``sim_collect.hand.config.angle_bin``."""
    a = np.maximum(np.asarray(angle_deg, dtype=np.float64), 0.0)
    return np.minimum(np.floor_divide(a, ANGLE_BIN_DEG), N_ANGLE_BINS - 1).astype(np.int64)


def design_inputs(groups: pd.DataFrame, card: dict) -> np.ndarray:
    """The design matrix (n, len(features)) float32 a model with this card was trained on.

    The card's input set (``inputs``; absent means the paper's) is rebuilt with
    :func:`graspprim.models.features.design_matrix` itself when its column names equal the card's ``features``;
    otherwise each current-group feature is read from the ``groups`` column of the same name. Rows follow
    ``groups`` sorted by episode and group.

    Raises:
        ExportError: a feature has neither rule (naming it).
    """
    from graspprim.models.features import design_matrix, feature_names

    features, history = list(card["features"]), int(card.get("history") or 0)
    df = groups.sort_values(["episode_index", "group_index"], kind="stable").reset_index(drop=True)
    if card.get("inputs") is None and features == feature_names(history):
        return design_matrix(df, history)[0]
    if card.get("inputs") is not None:  # an input set beyond the paper's (e.g. paper+load, L binned for the tree)
        binned = any(f == "L_bin" for f in features)
        if features == feature_names(history, card["inputs"], binned):
            return design_matrix(df, history, card["inputs"], binned)[0]
    cols = []
    for name in features:
        if m := _MODE.match(name):
            cols.append((df["M"].to_numpy(np.int64) == int(m.group(1))).astype(np.float32))
        elif name in df.columns:
            cols.append(df[name].to_numpy(np.float32))
        else:
            raise ExportError(f"cannot rebuild input {name!r} from the dataset's groups (columns: "
                              f"{list(df.columns)[:12]}...)")
    return np.stack(cols, axis=1).astype(np.float32)


def typed_table(groups: pd.DataFrame, signature: GroupSignature) -> np.ndarray:
    """Typed arguments per group (n, 4 + extras) float64: mode, tactile mask, pressure mask, angle_deg, extras.

    Rows follow ``groups`` sorted by episode and group, as :func:`design_inputs`.
    """
    df = groups.sort_values(["episode_index", "group_index"], kind="stable").reset_index(drop=True)
    weights = 1 << np.arange(8)
    tactile = (df[[f"T{i}" for i in range(8)]].to_numpy(np.float64) >= 0.5) @ weights
    pressure = (df[[f"P{i}" for i in range(8)]].to_numpy(np.float64) >= 0.5) @ weights
    angle = df["A_deg"].to_numpy(np.float32).astype(np.float64)
    extras = [df[e].to_numpy(np.float32).astype(np.float64) for e in signature.extras]
    return np.stack([df["M"].to_numpy(np.float64), tactile, pressure, angle, *extras], axis=1)


def typed_inputs(table: np.ndarray, signature: GroupSignature) -> np.ndarray:
    """The model inputs (n, len(names)) float32 that the typed arguments ``table`` encode (the Python side of
    the typed entry point)."""
    mode, tactile, pressure = (table[:, i].astype(np.int64) for i in range(3))
    angle = table[:, 3].astype(np.float32)
    extra_of = {e: table[:, 4 + i] for i, e in enumerate(signature.extras)}
    cols = []
    for name in signature.names:
        if m := _MODE.match(name):
            cols.append(mode == int(m.group(1)))
        elif b := _BIT.match(name):
            cols.append(((tactile if b.group(1) == "T" else pressure) >> int(b.group(2))) & 1)
        elif name == "A_bin":
            cols.append(angle_bins(angle))
        elif name == "A_deg":
            cols.append(angle)
        elif name == "L_bin" and signature.load_edges is not None:
            cols.append(_load_binning()(extra_of[LOAD_ARGUMENT].astype(np.float32).astype(np.float64)))
        else:
            cols.append(extra_of[name])
    return np.stack(cols, axis=1).astype(np.float32)
