"""Paper-style groups, episode/object splits and the package's public names."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import graspprim.dataset as dataset
from graspprim.dataset import DatasetError, DatasetFormatError, groups_view, split_by_episode, split_by_object
from graspprim.dataset.schema import STATE_NAMES


def _frames(rows: list[tuple]) -> pd.DataFrame:
    """rows: (episode, M, n_touch, a_bin, stop, outcome) -> a frames table with those values."""
    out = []
    counters: dict[int, int] = {}
    for ep, m, n_touch, a_bin, stop, outcome in rows:
        frame = {"episode_index": ep, "frame_index": counters.get(ep, 0), "M": np.float32(m)}
        counters[ep] = frame["frame_index"] + 1
        for j, name in enumerate(STATE_NAMES[1:17]):
            frame[name] = np.float32(1.0 if j < n_touch else 0.0)
        frame.update(A_deg=np.float32(a_bin * 5 + 1), A_bin=a_bin, stop=stop, outcome=outcome,
                     object=f"obj{ep % 2}", category="c", primitive="palm", task="t")
        out.append(frame)
    return pd.DataFrame(out)


def test_consecutive_identical_frames_merge_keeping_labels():
    frames = _frames([
        (0, 2, 0, 0, 0, 0), (0, 2, 0, 0, 0, 0),          # group 0: 2 frames
        (0, 2, 1, 0, 0, 0), (0, 2, 1, 0, 1, 1), (0, 2, 1, 0, 0, 1),  # group 1: first hold mid-group, outcome 0
        (0, 2, 1, 1, 0, 1), (0, 2, 1, 1, 0, 2),          # group 2: angle bin changes; starts holding -> stop
        (0, 2, 0, 0, 0, 1),                              # group 3: same key as group 0, not consecutive; a later hold
        (1, 2, 0, 0, 0, 0),                              # group 4: new episode, same key
        (1, 2, 1, 0, 0, 1),                              # group 5: that episode's first hold
    ])
    groups = groups_view(frames)
    assert len(groups) == 6
    assert list(groups["n_frames"]) == [2, 3, 2, 1, 1, 1]
    assert list(groups["outcome"]) == [0, 0, 1, 1, 0, 1]
    # Stopping when group 1 begins drops the object; the first group that starts holding is the stop.
    assert list(groups["stop"]) == [0, 0, 1, 0, 0, 1]
    assert list(groups["group_index"]) == [0, 1, 2, 3, 0, 1]
    assert list(groups["frame_start"]) == [0, 2, 5, 7, 0, 1]
    assert groups["M"].dtype == np.int64 and list(groups["object"]) == ["obj0"] * 4 + ["obj1"] * 2


def test_shuffled_frames_give_the_groups_of_sorted_ones():
    """groups_view sorts only frames that are out of order (the reader's are not); the result is the same."""
    rng = np.random.default_rng(0)
    rows = [(ep, 1 + ep % 3, int(n), int(a), 0, int(o)) for ep in range(6) for n, a, o in
            zip(np.sort(rng.integers(0, 9, 30)), rng.integers(0, 2, 30), np.sort(rng.integers(0, 3, 30)), strict=True)]
    frames = _frames(rows)
    shuffled = frames.sample(frac=1.0, random_state=1)
    pd.testing.assert_frame_equal(groups_view(shuffled), groups_view(frames), check_exact=True)
    assert len(groups_view(frames.iloc[:0])) == 0


def test_groups_follow_time_order_not_row_order():
    frames = _frames([(0, 1, 0, 0, 0, 0), (0, 1, 0, 1, 0, 0), (0, 1, 0, 0, 0, 0)])
    assert len(groups_view(frames.iloc[::-1])) == 3


def test_groups_need_the_key_columns():
    with pytest.raises(DatasetFormatError, match="A_bin"):
        groups_view(_frames([(0, 1, 0, 0, 0, 0)]).drop(columns=["A_bin"]))


def test_split_by_episode_is_seeded_and_never_cuts_an_episode():
    frames = _frames([(ep, 1, k % 3, k, 0, 0) for ep in range(10) for k in range(4)])
    train, test = split_by_episode(frames, 0.3, seed=7)
    again_train, again_test = split_by_episode(frames, 0.3, seed=7)
    assert test.equals(again_test) and train.equals(again_train)
    assert set(train["episode_index"]).isdisjoint(test["episode_index"])
    assert test["episode_index"].nunique() == 3 and len(train) + len(test) == len(frames)
    with pytest.raises(ValueError, match="test_fraction"):
        split_by_episode(frames, 1.0, seed=0)


def test_split_by_object_holds_out_whole_objects():
    frames = _frames([(ep, 1, 0, k, 0, 0) for ep in range(4) for k in range(3)])
    train, test = split_by_object(frames, ["obj1"])
    assert set(test["object"]) == {"obj1"} and set(train["object"]) == {"obj0"}
    with pytest.raises(DatasetError, match=r"known objects: \['obj0', 'obj1'\]"):
        split_by_object(frames, ["unicorn"])


def test_every_public_name_resolves():
    for name in dataset.__all__:
        assert getattr(dataset, name) is not None, name


def test_a_group_carries_the_load_of_its_first_frame():
    """L_Nm is not a key: it changes inside a group, and the group keeps what a policy sees when the group begins."""
    frames = _frames([(0, 2, 0, 0, 0, 0), (0, 2, 0, 0, 0, 0), (0, 2, 1, 0, 0, 1), (0, 2, 1, 0, 0, 1),
                      (1, 2, 1, 0, 0, 1)])
    frames["L_Nm"] = np.array([0.20, 0.25, 0.61, 0.70, 0.33], np.float32)
    groups = groups_view(frames.iloc[::-1])
    assert list(groups["n_frames"]) == [2, 2, 1]
    assert groups["L_Nm"].tolist() == pytest.approx([0.20, 0.61, 0.33])
    assert groups["L_Nm"].dtype == np.float32
    assert "L_Nm" not in groups_view(frames.drop(columns=["L_Nm"])).columns
