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

__all__ = ["GROUP_KEY_COLUMNS", "groups_view"]

SWITCH_COLUMNS = [n for n in STATE_NAMES if n[0] in "TP"]
GROUP_KEY_COLUMNS = ["M", *SWITCH_COLUMNS, "A_bin"]
_CARRIED = ("object", "category", "primitive", "task")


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
        """One column in episode then time order (only the columns used are ever copied)."""
        values = frames[name].to_numpy(dtype)
        return values if order is None else values[order]

    n = len(frames)
    keys = np.column_stack([
        np.rint(column("M", np.float64)).astype(np.int64),
        *((column(name, np.float64) >= 0.5).astype(np.int64) for name in SWITCH_COLUMNS),
        column("A_bin", np.int64),
    ]) if n else np.zeros((0, len(GROUP_KEY_COLUMNS)), np.int64)
    episode = column("episode_index", np.int64)
    new = np.ones(n, dtype=bool)
    if n > 1:
        new[1:] = (episode[1:] != episode[:-1]) | (keys[1:] != keys[:-1]).any(axis=1)
    group_id = np.cumsum(new) - 1
    first = np.flatnonzero(new)
    n_groups = len(first)
    out = pd.DataFrame({"episode_index": episode[first]})
    starts_episode = np.ones(n_groups, dtype=bool)
    starts_episode[1:] = out["episode_index"].to_numpy()[1:] != out["episode_index"].to_numpy()[:-1]
    episode_start = np.maximum.accumulate(np.where(starts_episode, np.arange(n_groups), 0)) if n_groups else first
    out["group_index"] = np.arange(n_groups) - episode_start
    out["frame_start"] = column("frame_index", np.int64)[first]
    out["n_frames"] = np.bincount(group_id, minlength=n_groups).astype(np.int64)
    for j, name in enumerate(GROUP_KEY_COLUMNS):
        out[name] = keys[first, j]
    out["A_deg"] = column("A_deg")[first]
    if LOAD_NAME in frames.columns:
        out[LOAD_NAME] = column(LOAD_NAME)[first]
    outcome = column("outcome", np.int64)[first]
    out["outcome"] = outcome
    holds = pd.Series(outcome == OUTCOME_HOLD)
    # The first hold of each episode: a hold whose episode has had no hold before it.
    earlier = holds.groupby(out["episode_index"].to_numpy()).cumsum() - holds
    out["stop"] = (holds & (earlier == 0)).to_numpy().astype(np.int64)
    for name in _CARRIED:
        if name in frames.columns:
            out[name] = column(name)[first]
    return out


def _time_order(episode: np.ndarray, frame: np.ndarray) -> np.ndarray | None:
    """Row order sorting by (episode, frame), stable; ``None`` when the rows are in that order already."""
    if len(episode) < 2:
        return None
    step = np.diff(episode)
    if ((step > 0) | ((step == 0) & (np.diff(frame) >= 0))).all():
        return None
    return np.lexsort((frame, episode))
