"""The reader's view of a dataset, and DatasetFormatError naming the file and column for every kind of damage."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from graspprim.dataset import DatasetError, DatasetFormatError, DatasetWriter, load_episodes, load_frames
from graspprim.dataset.schema import STATE_NAMES
from graspprim.dataset.synthetic import synthetic_episode, write_synthetic_dataset

DATA = "data/chunk-000/file-000.parquet"
EPISODES = "meta/episodes/chunk-000/file-000.parquet"


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    return write_synthetic_dataset(tmp_path_factory.mktemp("pristine"), 3, n_frames=30)


@pytest.fixture
def dataset(pristine, tmp_path) -> Path:
    root = tmp_path / "ds"
    shutil.copytree(pristine, root)
    return root


def test_frames_have_the_documented_columns(pristine):
    frames = load_frames(pristine)
    expected = ["episode_index", "frame_index", "timestamp", *STATE_NAMES, "A_bin", "stop", "outcome", "L_Nm"]
    assert list(frames.columns[: len(expected)]) == expected
    assert list(frames.columns[-4:]) == ["object", "category", "primitive", "task"]
    assert {"priv_squeeze_force_n", "priv_object_pos_world_z", "priv_touch_n_T7", "priv_vacuum_kpa_P0",
            "priv_trial_slip_m"} <= set(frames.columns)
    assert frames["priv_trial_slip_m"].isna().any() and frames["priv_trial_slip_m"].notna().any()
    assert len(frames) == 90 and frames["A_deg"].dtype == "float32" and frames["L_Nm"].dtype == "float32"


def test_episodes_table(pristine):
    episodes = load_episodes(pristine)
    assert list(episodes["object"]) == ["paper_cup_70", "apple", "pen"]
    assert list(episodes["length"]) == [30, 30, 30] and isinstance(episodes.loc[0, "draw"], dict)


def _rewrite(path: Path, change) -> None:
    pq.write_table(change(pq.read_table(path)), path)


def _drop(name):
    return lambda t: t.drop_columns([name])


def _cast(name, typ):
    return lambda t: t.set_column(t.column_names.index(name), name, t.column(name).cast(typ))


@pytest.mark.parametrize(
    ("damage", "file", "column"),
    [
        (lambda r: (r / "meta/info.json").unlink(), "info.json", None),
        (lambda r: (r / "meta/info.json").write_text("{not json"), "info.json", None),
        (lambda r: _edit_info(r, lambda i: i.pop("fps")), "info.json", "fps"),
        (lambda r: _edit_info(r, lambda i: i["features"]["label.stop"].update(dtype="float32")), "info.json",
         "label.stop"),
        (lambda r: _edit_info(r, lambda i: i.update(codebase_version="v2.1")), "info.json", "codebase_version"),
        (lambda r: _rewrite(r / DATA, _drop("label.outcome")), "file-000.parquet", "label.outcome"),
        (lambda r: _rewrite(r / DATA, _cast("privileged.deform_rate", pa.float64())), "file-000.parquet",
         "privileged.deform_rate"),
        (lambda r: (r / DATA).write_bytes((r / DATA).read_bytes()[:-300]), "file-000.parquet", None),
        (lambda r: (r / DATA).unlink(), "file-000.parquet", None),
        (lambda r: _rewrite(r / EPISODES, _drop("graspprim/object")), "episodes/chunk-000/file-000.parquet",
         "graspprim/object"),
        (lambda r: _rewrite(r / EPISODES, _drop("dataset_from_index")), "episodes/chunk-000/file-000.parquet",
         "dataset_from_index"),
        (lambda r: (r / "meta/tasks.parquet").write_bytes(b"garbage"), "tasks.parquet", None),
        (lambda r: _edit_info(r, lambda i: i.update(total_episodes=4)), "file-000.parquet", "episode_index"),
    ],
)
def test_damaged_dataset_names_file_and_column(dataset, damage, file, column):
    damage(dataset)
    with pytest.raises(DatasetFormatError) as err:
        load_frames(dataset)
    assert file in str(err.value)
    assert isinstance(err.value, DatasetError)
    if column is not None:
        assert err.value.column == column and f"column '{column}'" in str(err.value)


def _edit_info(root: Path, change) -> None:
    path = root / "meta/info.json"
    info = json.loads(path.read_text())
    change(info)
    path.write_text(json.dumps(info))


def test_reader_trusts_info_json_as_commit_point(dataset):
    """Rows beyond info.json's totals (a consolidation that died before its last rename) are not read."""
    writer = DatasetWriter(dataset, fps=100)
    writer.add_episode(synthetic_episode(3, n_frames=30))
    info_before = (dataset / "meta/info.json").read_bytes()
    writer.consolidate()
    (dataset / "meta/info.json").write_bytes(info_before)
    assert load_frames(dataset)["episode_index"].max() == 2
