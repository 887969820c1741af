"""The classifiers' design matrix: paper-style data groups discretised as in Wu et al., plus a short history.

Paper 004 (Sec. V) feeds the decision tree one data group {M, T, P, A}: the primitive M (here one-hot), the 8
tactile switches T and the 8 suction switches P as bits, and the motor angle A in 36 bins of 5 degrees. Each row
of :func:`design_matrix` is that current group followed by the ``history`` previous groups of the same episode
(most recent first), each slot with a validity flag that is 0 where the episode had not yet reached that far
back (the slot's features are then zero). Memoryless models read only the first :func:`n_current_features`
columns (:class:`CurrentGroup`), so every model of the registry takes the same X.

The input set (:mod:`graspprim.models.inputs`) chooses what a group holds: ``paper`` is the 20 columns above
(unchanged, bit for bit); ``paper+load`` appends the servo load as a 21st column, ``L_bin`` (0.05 N·m bins) for
the decision tree or ``L_Nm`` (raw N·m) for every other model, and each history slot grows by the same column.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_array, check_is_fitted

from graspprim.models.errors import DatasetColumnsError
from graspprim.models.inputs import DEFAULT_INPUTS, LOAD_COLUMN, check_inputs, has_load, load_bins, require_inputs

__all__ = ["GROUP_FEATURES", "CurrentGroup", "current_features", "design_matrix", "feature_names", "group_features",
           "history_of", "n_current_features", "sort_groups"]

TACTILE = [f"T{i}" for i in range(8)]
SUCTION = [f"P{i}" for i in range(8)]
#: Inputs of one group, exactly as the paper discretises them: M one-hot, T/P 8-bit, A in 36 bins (0..35).
GROUP_FEATURES = ["M_1", "M_2", "M_3", *TACTILE, *SUCTION, "A_bin"]
N_ANGLE_BINS = 36
_REQUIRED = ["episode_index", "group_index", "M", *TACTILE, *SUCTION, "A_bin", "stop"]


def group_features(inputs: str = DEFAULT_INPUTS, binned_load: bool = False) -> list[str]:
    """Columns of one group for an input set: :data:`GROUP_FEATURES`, plus ``L_bin`` (binned) or ``L_Nm`` (raw)
    for ``paper+load``."""
    if not has_load(inputs):
        return list(GROUP_FEATURES)
    return [*GROUP_FEATURES, "L_bin" if binned_load else LOAD_COLUMN]


def n_current_features(inputs: str = DEFAULT_INPUTS) -> int:
    """Number of columns of the current group at the front of X (20 for ``paper``, 21 for ``paper+load``)."""
    return len(GROUP_FEATURES) + (1 if has_load(inputs) else 0)


def feature_names(history: int = 8, inputs: str = DEFAULT_INPUTS, binned_load: bool = False) -> list[str]:
    """Column names of :func:`design_matrix` output: :func:`group_features`, then ``lag{j}_<feature>`` and
    ``lag{j}_valid`` for j = 1..history (lag 1 is the previous group)."""
    group = group_features(inputs, binned_load)
    names = list(group)
    for j in range(1, history + 1):
        names += [f"lag{j}_{f}" for f in group] + [f"lag{j}_valid"]
    return names


def history_of(n_features: int, inputs: str = DEFAULT_INPUTS) -> int:
    """History length k of an X with ``n_features`` columns (inverse of ``len(feature_names(k, inputs))``).

    Raises:
        DatasetColumnsError: if ``n_features`` is not ``f + (f + 1) k`` for some k >= 0 (f = 20 for ``paper``,
            21 for ``paper+load``).
    """
    f = n_current_features(inputs)
    k, rest = divmod(n_features - f, f + 1)
    if n_features < f or rest:
        raise DatasetColumnsError(f"X has {n_features} columns; expected {f} + {f + 1} * history for input set "
                                  f"{inputs!r} (see models.features.design_matrix)")
    return k


def _check_groups(groups: pd.DataFrame) -> None:
    missing = [c for c in _REQUIRED if c not in groups.columns]
    if missing:
        raise DatasetColumnsError(f"groups table lacks column(s) {missing}; expected the output of "
                                  "graspprim.dataset.groups.groups_view")
    for name in _REQUIRED:
        if not (pd.api.types.is_integer_dtype(groups[name]) or pd.api.types.is_float_dtype(groups[name])
                or pd.api.types.is_bool_dtype(groups[name])):
            raise DatasetColumnsError(f"column '{name}' has dtype {groups[name].dtype}; expected a numeric dtype")
        if groups[name].isna().any():
            raise DatasetColumnsError(f"column '{name}' has missing values")
    bad_m = ~groups["M"].isin([1, 2, 3])
    if bad_m.any():
        raise DatasetColumnsError(f"column 'M' must be 1, 2 or 3 (the primitive); got {groups['M'][bad_m].iloc[0]!r}")
    a_bin = groups["A_bin"].to_numpy()
    if len(a_bin) and (a_bin.min() < 0 or a_bin.max() >= N_ANGLE_BINS):
        raise DatasetColumnsError(f"column 'A_bin' must lie in 0..{N_ANGLE_BINS - 1}; got {a_bin.min()}..{a_bin.max()}")
    if not groups["stop"].isin([0, 1]).all():
        raise DatasetColumnsError("column 'stop' must be 0 or 1")


def current_features(groups: pd.DataFrame, inputs: str = DEFAULT_INPUTS, binned_load: bool = False) -> np.ndarray:
    """The current-group block of X.

    Args:
        groups: Table with ``M, T0..T7, P0..P7, A_bin`` (switches are thresholded at 0.5), and ``L_Nm`` for
            ``paper+load``.
        inputs: Input set (:data:`graspprim.models.inputs.INPUT_SETS`).
        binned_load: Encode L as its 0.05 N·m bin (the tree) instead of raw N·m.

    Returns:
        float32 array of shape (n, 20) (``paper``) or (n, 21) in the order of :func:`group_features`.
    """
    n = len(groups)
    out = np.empty((n, n_current_features(inputs)), np.float32)
    m = groups["M"].to_numpy(np.int64)
    out[:, :3] = m[:, None] == np.arange(1, 4)[None, :]
    for j, name in enumerate(TACTILE + SUCTION):  # one switch column at a time (no float64 copy of all 16)
        values = groups[name].to_numpy()
        if values.dtype.kind not in "biuf":
            values = groups[name].to_numpy(np.float64)
        out[:, 3 + j] = values >= 0.5  # >= 0.5 in a column's own numeric dtype is >= 0.5 in float64
    out[:, 19] = groups["A_bin"].to_numpy(np.float32)
    if has_load(inputs):
        load = groups[LOAD_COLUMN].to_numpy(np.float64)
        out[:, 20] = (load_bins(load) if binned_load else load).astype(np.float32)
    return out


def sort_groups(groups: pd.DataFrame) -> pd.DataFrame:
    """``groups`` sorted by ``episode_index`` then ``group_index`` (stable), with a fresh 0..n-1 index.

    The rows are only reordered (copied) when they are not in that order already, as ``groups_view`` and
    :func:`graspprim.models.sources.load_groups` return them.
    """
    episode = groups["episode_index"].to_numpy()
    group = groups["group_index"].to_numpy()
    if len(groups) > 1:
        step = np.diff(episode)
        in_order = bool(((step > 0) | ((step == 0) & (np.diff(group) >= 0))).all())
    else:
        in_order = True
    if in_order:
        return groups.reset_index(drop=True)  # a stable sort of sorted rows keeps them as they are
    return groups.sort_values(["episode_index", "group_index"], kind="stable").reset_index(drop=True)


def design_matrix(groups: pd.DataFrame, history: int = 8, inputs: str = DEFAULT_INPUTS,
                  binned_load: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows of current group + history for every group of every episode.

    Args:
        groups: Paper-style groups (:func:`graspprim.dataset.groups.groups_view`), with at least
            ``episode_index, group_index, M, T0..T7, P0..P7, A_bin, stop``.
        history: Number k >= 0 of previous groups of the same episode appended to each row.
        inputs: Input set: ``paper`` (the paper's group, the default) or ``paper+load`` (needs ``L_Nm``).
        binned_load: With ``paper+load``, the tree's encoding of L (its 0.05 N·m bin) instead of raw N·m.

    Returns:
        ``(X, y, groups)``: X float32 of shape (n, f + (f + 1) k) with columns :func:`feature_names`
        (f = 20 for ``paper``, 21 for ``paper+load``), y int64 (n,)
        the ``stop`` label, and the int64 ``episode_index`` (n,) for grouped splits. Rows are sorted by episode,
        then group.

    Raises:
        DatasetColumnsError: naming a missing column (``L_Nm`` for ``paper+load``, with what to do), a
            non-numeric dtype, missing values or values out of range.
        ModelsError: an unknown input set.
        ValueError: if ``history`` is negative.
    """
    if not isinstance(history, int | np.integer) or history < 0:
        raise ValueError(f"history must be an int >= 0, got {history!r}")
    check_inputs(inputs)
    _check_groups(groups)
    require_inputs(groups, inputs)
    df = sort_groups(groups)
    n, f = len(df), n_current_features(inputs)
    # X is allocated once and filled block by block (no per-lag blocks joined by a copy of the whole matrix).
    X = np.zeros((n, f + (f + 1) * history), np.float32)
    X[:, :f] = current_features(df, inputs, binned_load)
    cur = X[:, :f]
    episode = df["episode_index"].to_numpy(np.int64)
    for j in range(1, history + 1):
        start = f + (f + 1) * (j - 1)
        if n > j:
            same = episode[j:] == episode[:-j]
            lagged = X[j:, start:start + f]
            lagged[...] = cur[:-j]
            lagged[~same] = 0.0  # a slot the episode has not reached: features zero, flag 0
            X[j:, start + f] = same
    return X, df["stop"].to_numpy(np.int64), episode


class CurrentGroup(TransformerMixin, BaseEstimator):
    """Keep only the current group's columns of a :func:`design_matrix` X (the memoryless models' input).

    Args:
        n_features: Number of leading columns kept (default :func:`n_current_features`).
    """

    def __init__(self, n_features: int = len(GROUP_FEATURES)) -> None:
        self.n_features = n_features

    def fit(self, X, y=None):  # noqa: ARG002 - sklearn signature
        """Check X has at least ``n_features`` columns; returns self."""
        X = check_array(X, dtype=np.float32)
        if X.shape[1] < self.n_features:
            raise DatasetColumnsError(f"X has {X.shape[1]} columns; CurrentGroup needs at least {self.n_features}")
        self.n_features_in_ = X.shape[1]
        return self

    def transform(self, X) -> np.ndarray:
        """Return ``X[:, :n_features]`` as float32, shape (n, n_features)."""
        check_is_fitted(self, "n_features_in_")
        X = check_array(X, dtype=np.float32)
        if X.shape[1] != self.n_features_in_:
            raise DatasetColumnsError(f"X has {X.shape[1]} columns; fitted with {self.n_features_in_}")
        return X[:, : self.n_features]

    def get_feature_names_out(self, input_features=None) -> np.ndarray:  # noqa: ARG002
        """Names of the kept columns (:data:`GROUP_FEATURES` order, then ``L`` for a ``paper+load`` group)."""
        return np.asarray([*GROUP_FEATURES, "L"][: self.n_features], dtype=object)
