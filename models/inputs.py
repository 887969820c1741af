"""Input sets of the stop models, chosen by name at training time: what a model reads from one data group.

* ``paper`` (the default): the paper's group {M, T, P, A} exactly as Wu et al. discretise it (M one-hot, the 16
  switch bits, ``A_bin`` = 5-degree motor-angle bins 0..35). Its design matrix is the one this package has
  always built, bit for bit.
* ``paper+load``: the same plus the drive servo's load reading L (N·m, column :data:`LOAD_COLUMN` of the frames
  and of ``groups_view``): the tendon load the position servo exerts, which tracks how hard the hand squeezes.
  The decision tree (``dt``) reads it discretised the way the paper discretises A -- fixed-width bins,
  :data:`LOAD_BIN_NM` = 0.05 N·m wide over 0..:data:`LOAD_RANGE_NM` = 2.5 N·m, i.e. :data:`N_LOAD_BINS` = 50
  bins 0..49 (``L_bin = floor(20 L)``, clipped -- multiplying by the 20 bins per N·m rather than dividing by
  0.05, which is not exact in binary and would put 2.0 N·m in bin 39; a reading below 0 falls in bin 0, one at
  or above 2.45 N·m in bin 49). The servo reads ~0.2 N·m while closing freely, ~0.5-1 N·m on a firm wrap and
  stalls near 2 N·m, so 0.05 N·m steps resolve the free-closing plateau from first contact and the range keeps
  headroom above stall. Every other model reads L raw, in N·m (the GRU and the ensembles need no binning).

A model's card records its set (``inputs``; a card without the key was trained on ``paper``), and so does the
report, the information ceiling and the compiled tree.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from graspprim.models.errors import DatasetColumnsError, ModelsError

__all__ = ["DEFAULT_INPUTS", "INPUT_SETS", "LOAD_BIN_NM", "LOAD_COLUMN", "LOAD_RANGE_NM", "N_LOAD_BINS",
           "available_inputs", "binned_load_for", "card_inputs", "check_inputs", "describe", "has_load", "load_bin",
           "load_bins", "parse_inputs", "require_inputs"]

INPUT_SETS = ("paper", "paper+load")
DEFAULT_INPUTS = "paper"
#: Column of the servo load reading in frames and groups, N·m.
LOAD_COLUMN = "L_Nm"
#: Width of one load bin of the tree, N·m.
LOAD_BIN_NM = 0.05
#: Upper end of the binned range, N·m (the servo stalls near 2 N·m).
LOAD_RANGE_NM = 2.5
N_LOAD_BINS = int(round(LOAD_RANGE_NM / LOAD_BIN_NM))  # 50
_BINS_PER_NM = int(round(1.0 / LOAD_BIN_NM))  # 20: an exact integer, so bin edges fall on k * 0.05 N·m


def check_inputs(inputs: str) -> str:
    """Return ``inputs`` if it names an input set.

    Raises:
        ModelsError: naming the bad value and listing :data:`INPUT_SETS`.
    """
    if inputs not in INPUT_SETS:
        raise ModelsError(f"unknown input set {inputs!r}; expected one of {list(INPUT_SETS)}")
    return inputs


def has_load(inputs: str) -> bool:
    """True when the input set reads the servo load L."""
    return check_inputs(inputs) == "paper+load"


def parse_inputs(text: str) -> tuple[str, ...]:
    """Split a comma-separated list of input sets (``"paper,paper+load"``), checking each, without duplicates.

    Raises:
        ModelsError: for an empty list or an unknown name.
    """
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names:
        raise ModelsError(f"no input set in {text!r}; expected a comma-separated subset of {list(INPUT_SETS)}")
    for name in names:
        check_inputs(name)
    return names


def binned_load_for(model: str) -> bool:
    """Whether ``model`` reads L binned (the paper's decision tree ``dt``) rather than raw (every other model)."""
    return model == "dt"


def load_bin(load_nm: float) -> int:
    """Load bin 0..49 of one reading in N·m (``floor(20 L)`` clipped), as the training rows compute it."""
    return min(N_LOAD_BINS - 1, max(0, math.floor(load_nm * _BINS_PER_NM)))


def load_bins(load_nm: Any) -> np.ndarray:
    """:func:`load_bin` of many readings (the same float64 product and floor); int64 (n,)."""
    values = np.asarray(load_nm, dtype=np.float64)
    return np.clip(np.floor(values * _BINS_PER_NM), 0, N_LOAD_BINS - 1).astype(np.int64)


def available_inputs(groups: pd.DataFrame) -> tuple[str, ...]:
    """The input sets a groups table supports: ``paper`` always, ``paper+load`` when it has :data:`LOAD_COLUMN`."""
    return INPUT_SETS if LOAD_COLUMN in groups.columns else (DEFAULT_INPUTS,)


def require_inputs(groups: pd.DataFrame, inputs: str, where: str = "the dataset") -> None:
    """Check ``groups`` carries what ``inputs`` reads (the load column, finite, for ``paper+load``).

    Raises:
        ModelsError: unknown input set.
        DatasetColumnsError: naming :data:`LOAD_COLUMN` and what to do when it is missing, non-numeric or not
            finite.
    """
    if not has_load(inputs):
        return
    if LOAD_COLUMN not in groups.columns:
        raise DatasetColumnsError(
            f"input set 'paper+load' needs the servo load column '{LOAD_COLUMN}' (N·m), which {where} lacks; "
            "collect the dataset with a graspprim version that records the motor load, or use --inputs paper")
    column = groups[LOAD_COLUMN]
    if not (pd.api.types.is_float_dtype(column) or pd.api.types.is_integer_dtype(column)):
        raise DatasetColumnsError(f"column '{LOAD_COLUMN}' has dtype {column.dtype}; expected float (N·m)")
    values = column.to_numpy(np.float64)
    if not np.isfinite(values).all():
        raise DatasetColumnsError(f"column '{LOAD_COLUMN}' has {int((~np.isfinite(values)).sum())} missing or "
                                  "non-finite value(s); expected a load reading in N·m in every group")


def card_inputs(card: dict[str, Any]) -> str:
    """The input set of a model card (``paper`` for cards written before input sets existed).

    Raises:
        ModelsError: the card names an unknown set.
    """
    return check_inputs(str(card.get("inputs", DEFAULT_INPUTS)))


def describe(inputs: str) -> str:
    """One line saying what the set reads (for reports and ``--help``)."""
    if has_load(inputs):
        return (f"{{M, T, P, A}} + servo load L ({LOAD_COLUMN}, N·m; the tree reads {N_LOAD_BINS} bins of "
                f"{LOAD_BIN_NM:g} N·m over 0-{LOAD_RANGE_NM:g} N·m, the other models the raw reading)")
    return "{M, T, P, A}: the paper's data group (M one-hot, 16 switch bits, A in 36 bins of 5 degrees)"

