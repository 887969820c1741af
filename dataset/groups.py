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
    df = frames.sort_values(["episode_index", "frame_index"], kind="stable").reset_index(drop=True)
    keys = np.column_stack([
        np.rint(df["M"].to_numpy(np.float64)).astype(np.int64),
        (df[SWITCH_COLUMNS].to_numpy(np.float64) >= 0.5).astype(np.int64),
        df["A_bin"].to_numpy(np.int64),
    ]) if len(df) else np.zeros((0, len(GROUP_KEY_COLUMNS)), np.int64)
    episode = df["episode_index"].to_numpy(np.int64)
    new = np.ones(len(df), dtype=bool)
    if len(df) > 1:
        new[1:] = (episode[1:] != episode[:-1]) | (keys[1:] != keys[:-1]).any(axis=1)
    group_id = np.cumsum(new) - 1
    first = np.flatnonzero(new)
    n_groups = len(first)
    out = pd.DataFrame({"episode_index": episode[first]})
    starts_episode = np.ones(n_groups, dtype=bool)
    starts_episode[1:] = out["episode_index"].to_numpy()[1:] != out["episode_index"].to_numpy()[:-1]
    episode_start = np.maximum.accumulate(np.where(starts_episode, np.arange(n_groups), 0)) if n_groups else first
    out["group_index"] = np.arange(n_groups) - episode_start
    out["frame_start"] = df["frame_index"].to_numpy(np.int64)[first]
    out["n_frames"] = np.bincount(group_id, minlength=n_groups).astype(np.int64)
    for j, name in enumerate(GROUP_KEY_COLUMNS):
        out[name] = keys[first, j]
    out["A_deg"] = df["A_deg"].to_numpy()[first]
    if LOAD_NAME in df.columns:
        out[LOAD_NAME] = df[LOAD_NAME].to_numpy()[first]
    outcome = df["outcome"].to_numpy(np.int64)[first]
    out["outcome"] = outcome
    holds = pd.Series(outcome == OUTCOME_HOLD)
    # The first hold of each episode: a hold whose episode has had no hold before it.
    earlier = holds.groupby(out["episode_index"].to_numpy()).cumsum() - holds
    out["stop"] = (holds & (earlier == 0)).to_numpy().astype(np.int64)
    for name in _CARRIED:
        if name in df.columns:
            out[name] = df[name].to_numpy()[first]
    return out
