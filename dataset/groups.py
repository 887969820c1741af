"""The paper's "data groups": runs of consecutive frames whose discretised inputs do not change.

Wu et al. log a group only when the sensed state changes, so within an episode consecutive frames with
identical discretised ``{M, T0..T7, P0..P7, A_bin}`` are one group. A policy acts on a group when its state is
first seen, so a group's labels are those of stopping at its first frame: ``outcome`` is the first frame's, and
``stop`` (the paper's label, at most one per execution) marks the first group of the execution whose outcome is
*hold*. Taking the frame-level stop as the maximum over the group instead would mark the group in which the
first holding frame falls; that frame is usually mid-group, and stopping when such a group begins still drops
the object in most executions.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from graspprim.dataset.errors import DatasetFormatError
from graspprim.dataset.schema import LOAD_NAME, OUTCOME_HOLD, STATE_NAMES

__all__ = ["FRAME_INPUTS", "GROUP_KEY_COLUMNS", "groups_view"]

SWITCH_COLUMNS = [n for n in STATE_NAMES if n[0] in "TP"]
GROUP_KEY_COLUMNS = ["M", *SWITCH_COLUMNS, "A_bin"]
_CARRIED = ("object", "category", "primitive", "task")
#: Every frame column :func:`groups_view` reads (or carries when present): what
#: ``load_frames(root, columns=FRAME_INPUTS)`` needs to build for it, the privileged columns left unread.
FRAME_INPUTS = ["episode_index", "frame_index", *GROUP_KEY_COLUMNS, "A_deg", "stop", "outcome", LOAD_NAME,
                 *_CARRIED]


def _require(frames: pd.DataFrame, columns: list[str]) -> None:
    missing = [c for c in columns if c not in frames.columns]
    if missing:
        raise DatasetFormatError(f"frames table lacks {missing}", column=missing[0])


def groups_view(frames: pd.DataFrame) -> pd.DataFrame:
    """Merge consecutive identical discretised frames of each episode into paper-style groups.

    Args:
        frames: One row per frame, as :func:`~graspprim.dataset.reader.load_frames` returns (needs
            ``episode_index, frame_index, M, T0..T7, P0..P7, A_bin, A_deg, stop, outcome``).

    Returns:
        One row per group, in episode then time order: ``episode_index, group_index`` (0-based within the
        episode), ``frame_start`` (frame_index of its first frame), ``n_frames``, the key columns ``M,
        T0..T7, P0..P7, A_bin`` as int64 (switches thresholded at 0.5), ``A_deg`` of the first frame,
        ``L_Nm`` of the first frame when the frames have it (float32, N·m), ``outcome`` (first), ``stop``
        (1 at the episode's first group whose outcome is hold), plus ``object, category, primitive, task``
        when present.
        ``len(result)`` is the paper-style group count.

    Raises:
        DatasetFormatError: if a needed column is missing.
    """
    _require(frames, ["episode_index", "frame_index", *GROUP_KEY_COLUMNS, "A_deg", "stop", "outcome"])
    order = _time_order(frames["episode_index"].to_numpy(np.int64), frames["frame_index"].to_numpy(np.int64))

    def column(name: str, dtype: type | None = None) -> np.ndarray:
        """One whole column in episode then time order (a view when it is in order and of that dtype)."""
        values = frames[name].to_numpy(dtype)
        return values if order is None else values[order]

    def at_first(name: str, dtype: type | None = None) -> np.ndarray:
        """One column's values at each group's first frame, gathered before any conversion (no column copy)."""
        series = frames[name]
        if dtype is not None and not isinstance(series.dtype, np.dtype):  # extension dtypes: convert as before
            return column(name, dtype)[first]
        return series.to_numpy()[rows].astype(dtype, copy=False) if dtype is not None else series.to_numpy()[rows]

    n = len(frames)
    episode = column("episode_index", np.int64)
    # A group starts where the episode or any discretised key changes. The keys are compared one column at a
    # time, in the column's own numeric dtype (float32 >= 0.5 is float64 >= 0.5; rint is exact in both), so
    # no float64 or int64 copy of the frames' key block is ever made.
    new = np.ones(n, dtype=bool)
    if n > 1:
        new[1:] = episode[1:] != episode[:-1]
        for name in GROUP_KEY_COLUMNS:
            values = _numeric(frames, name, order)
            if name == "M":
                values = np.rint(values).astype(np.int64, copy=False)
            elif name != "A_bin":
                values = values >= 0.5
            elif values.dtype.kind not in "biu":
                values = values.astype(np.int64)  # a float bin column: compared as its int64 values, as before
            new[1:] |= values[1:] != values[:-1]
            del values
    first = np.flatnonzero(new)
    rows = first if order is None else order[first]  # the first frames' positions in ``frames``
    n_groups = len(first)
    out = pd.DataFrame({"episode_index": episode[first]})
    starts_episode = np.ones(n_groups, dtype=bool)
    starts_episode[1:] = out["episode_index"].to_numpy()[1:] != out["episode_index"].to_numpy()[:-1]
    episode_start = np.maximum.accumulate(np.where(starts_episode, np.arange(n_groups), 0)) if n_groups else first
    out["group_index"] = np.arange(n_groups) - episode_start
    out["frame_start"] = at_first("frame_index", np.int64)
    out["n_frames"] = np.diff(np.append(first, n)).astype(np.int64)
    out["M"] = np.rint(at_first("M", np.float64)).astype(np.int64)
    for name in SWITCH_COLUMNS:
        out[name] = (at_first(name, np.float64) >= 0.5).astype(np.int64)
    out["A_bin"] = at_first("A_bin", np.int64)
    out["A_deg"] = at_first("A_deg")
    if LOAD_NAME in frames.columns:
        out[LOAD_NAME] = at_first(LOAD_NAME)
    outcome = at_first("outcome", np.int64)
    out["outcome"] = outcome
    holds = pd.Series(outcome == OUTCOME_HOLD)
    # The first hold of each episode: a hold whose episode has had no hold before it.
    earlier = holds.groupby(out["episode_index"].to_numpy()).cumsum() - holds
    out["stop"] = (holds & (earlier == 0)).to_numpy().astype(np.int64)
    for name in _CARRIED:
        if name in frames.columns:
            out[name] = frames[name].iloc[rows].to_numpy()
    return out


def _numeric(frames: pd.DataFrame, name: str, order: np.ndarray | None) -> np.ndarray:
    """A column in episode then time order, in its own dtype when that is a numpy number (a view when in order),
    else converted to float64 as before."""
    values = frames[name].to_numpy()
    if values.dtype.kind not in "biuf":
        values = frames[name].to_numpy(np.float64)
    return values if order is None else values[order]


def _time_order(episode: np.ndarray, frame: np.ndarray) -> np.ndarray | None:
    """Row order sorting by (episode, frame), stable; ``None`` when the rows are in that order already."""
    if len(episode) < 2:
        return None
    step = np.diff(episode)
    if ((step > 0) | ((step == 0) & (np.diff(frame) >= 0))).all():
        return None
    return np.lexsort((frame, episode))
