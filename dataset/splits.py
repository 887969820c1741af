"""Train/test splits that never cut an episode (frames of one grasp are strongly correlated)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd

from graspprim.dataset.errors import DatasetError, DatasetFormatError

__all__ = ["split_by_episode", "split_by_object"]


def split_by_episode(frames: pd.DataFrame, test_fraction: float, seed: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Split rows (frames or groups) by episode, at random with a seed.

    Args:
        frames: Any table with an ``episode_index`` column (``load_frames`` or ``groups_view`` output).
        test_fraction: Share of episodes in the test part, in (0, 1); rounded, at least one episode each side.
        seed: Seed of ``numpy.random.default_rng``; the same seed gives the same split.

    Returns:
        ``(train, test)``, each keeping the input's row order and index.

    Raises:
        ValueError: if ``test_fraction`` is not in (0, 1) or there are fewer than two episodes.
        DatasetFormatError: if ``episode_index`` is missing.
    """
    if not 0.0 < float(test_fraction) < 1.0:
        raise ValueError(f"test_fraction must be in (0, 1), got {test_fraction!r}")
    if "episode_index" not in frames.columns:
        raise DatasetFormatError("table lacks the episode column", column="episode_index")
    episodes = np.unique(frames["episode_index"].to_numpy())
    if len(episodes) < 2:
        raise ValueError(f"need at least 2 episodes to split, got {len(episodes)}")
    n_test = min(max(int(round(test_fraction * len(episodes))), 1), len(episodes) - 1)
    test_eps = np.random.default_rng(seed).permutation(episodes)[:n_test]
    mask = frames["episode_index"].isin(test_eps).to_numpy()
    return frames[~mask], frames[mask]


def split_by_object(frames: pd.DataFrame, test_objects: Iterable[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Hold out whole objects: rows of ``test_objects`` go to test, the rest to train.

    Args:
        frames: Any table with an ``object`` column.
        test_objects: Object names to hold out; each must occur in ``frames``.

    Returns:
        ``(train, test)``, each keeping the input's row order and index.

    Raises:
        DatasetError: if a test object is unknown (the message lists the known ones) or none is given.
        DatasetFormatError: if ``object`` is missing.
    """
    if "object" not in frames.columns:
        raise DatasetFormatError("table lacks the object column", column="object")
    wanted = list(dict.fromkeys(test_objects))
    known = sorted(set(frames["object"].astype(str)))
    if not wanted:
        raise DatasetError(f"no test objects given; known objects: {known}")
    unknown = [o for o in wanted if o not in known]
    if unknown:
        raise DatasetError(f"unknown test objects {unknown}; known objects: {known}")
    mask = frames["object"].isin(wanted).to_numpy()
    if mask.all():
        raise DatasetError(f"holding out {wanted} leaves no training rows")
    return frames[~mask], frames[mask]
