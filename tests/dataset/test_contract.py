"""What the reader accepts from datasets other writers made: derived, optional and ignored features, and the errors.

Each case takes a dataset our writer made and rewrites ``meta/info.json`` and the data file the way another
writer (or an older graspprim) would have left them.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from graspprim.dataset import DatasetFormatError, groups_view, load_episodes, load_frames
from graspprim.dataset.reader import read_dataset
from graspprim.dataset.schema import LOAD_NAME, SCHEMA_VERSION, SCHEMA_VERSION_KEY, STATE_NAMES
from graspprim.dataset.synthetic import write_synthetic_dataset

DATA = "data/chunk-000/file-000.parquet"
EPISODES = "meta/episodes/chunk-000/file-000.parquet"


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    return write_synthetic_dataset(tmp_path_factory.mktemp("pristine"), 4, n_frames=40)


@pytest.fixture(scope="module")
def original(pristine):
    return load_frames(pristine)


@pytest.fixture
def dataset(pristine, tmp_path) -> Path:
    root = tmp_path / "ds"
    shutil.copytree(pristine, root)
    return root


def _edit(root: Path, info_change: Callable[[dict], None] | None = None,
          data_change: Callable[[pa.Table], pa.Table] | None = None) -> None:
    if info_change is not None:
        path = root / "meta/info.json"
        info = json.loads(path.read_text())
        info_change(info)
        path.write_text(json.dumps(info))
    if data_change is not None:
        table = pq.read_table(root / DATA)
        pq.write_table(data_change(table).replace_schema_metadata(None), root / DATA)


def _drop(root: Path, *names: str) -> None:
    _edit(root, lambda i: [i["features"].pop(n) for n in names], lambda t: t.drop_columns(list(names)))


def _set(table: pa.Table, name: str, values: np.ndarray) -> pa.Table:
    width = values.shape[1]
    flat = pa.array(values.reshape(-1))
    column = flat if width == 1 else pa.FixedSizeListArray.from_arrays(flat, width)
    if name in table.column_names:
        return table.set_column(table.column_names.index(name), name, column)
    return table.append_column(name, column)


def _state(table: pa.Table) -> np.ndarray:
    return table.column("observation.state").combine_chunks().flatten().to_numpy().reshape(table.num_rows, -1)


def test_angle_bin_is_derived_when_absent(dataset, original):
    _drop(dataset, "observation.angle_bin")
    view = read_dataset(dataset)
    np.testing.assert_array_equal(view.frames["A_bin"].to_numpy(), original["A_bin"].to_numpy())
    assert view.frames["A_bin"].dtype == np.int64
    assert any("observation.angle_bin is not stored" in n for n in view.notes)


def test_privileged_features_are_optional(dataset, original):
    privileged = [n for n in json.loads((dataset / "meta/info.json").read_text())["features"]
                  if n.startswith("privileged.")]
    _drop(dataset, *privileged)
    view = read_dataset(dataset)
    assert not any(c.startswith("priv_") for c in view.frames.columns)
    assert view.frames[STATE_NAMES].equals(original[STATE_NAMES])
    assert any("lacks the privileged ground truth" in n for n in view.notes)


def test_an_old_dataset_without_the_load_loads_and_says_so(dataset, original):
    _drop(dataset, "observation.motor_load")
    _edit(dataset, lambda i: i.pop(SCHEMA_VERSION_KEY))  # written before the writer stamped its schema version
    view = read_dataset(dataset)
    assert LOAD_NAME not in view.frames.columns and LOAD_NAME not in groups_view(view.frames).columns
    assert view.plan.schema_version == 1 and not view.has_load
    assert any(n.startswith("lacks the motor load") for n in view.notes)
    assert len(view.frames) == len(original)


def test_load_as_a_19th_state_name(dataset, original):
    load = original[LOAD_NAME].to_numpy()[:, None].astype(np.float32)

    def info(i):
        i["features"].pop("observation.motor_load")
        i["features"]["observation.state"].update(shape=[19], names=[*STATE_NAMES, LOAD_NAME])

    _edit(dataset, info, lambda t: _set(t.drop_columns(["observation.motor_load"]), "observation.state",
                                        np.hstack([_state(t), load])))
    view = read_dataset(dataset)
    np.testing.assert_array_equal(view.frames[LOAD_NAME].to_numpy(), original[LOAD_NAME].to_numpy())
    assert view.plan.load_source == "observation.state"
    groups = groups_view(view.frames)
    first = view.frames.set_index(["episode_index", "frame_index"])[LOAD_NAME]
    np.testing.assert_array_equal(groups[LOAD_NAME].to_numpy(),
                                  first.loc[list(zip(groups["episode_index"], groups["frame_start"],
                                                     strict=True))].to_numpy())


def test_state_names_in_another_order_and_extra_features(dataset, original):
    order = [*STATE_NAMES[::-1], "gripper_temp_c"]

    def info(i):
        i["features"]["observation.state"].update(shape=[19], names={"motors": order})
        i["features"]["action"] = {"dtype": "float32", "shape": [1], "names": ["target_deg"]}
        i["features"]["observation.images.top"] = {"dtype": "video", "shape": [48, 64, 3], "names": None}
        i.pop("robot_type")  # another writer's dataset
        i.pop(SCHEMA_VERSION_KEY)

    def data(t):
        state = _state(t)[:, ::-1]
        t = _set(t, "observation.state", np.hstack([state, np.full((t.num_rows, 1), 31.0, np.float32)]))
        return _set(t, "action", np.zeros((t.num_rows, 1), np.float32))

    _edit(dataset, info, data)
    view = read_dataset(dataset)
    assert view.frames[STATE_NAMES].equals(original[STATE_NAMES])
    ignored = "\n".join(view.notes)
    assert "action" in ignored and "observation.images.top (camera video)" in ignored
    assert "observation.state[gripper_temp_c]" in ignored and view.plan.schema_version is None


def test_state_stored_as_float64_and_labels_as_int32(dataset, original):
    def info(i):
        i["features"]["observation.state"]["dtype"] = "float64"
        i["features"]["label.stop"]["dtype"] = "int32"

    def data(t):
        t = _set(t, "observation.state", _state(t).astype(np.float64))
        return t.set_column(t.column_names.index("label.stop"), "label.stop", t.column("label.stop").cast(pa.int32()))

    _edit(dataset, info, data)
    frames = load_frames(dataset)
    assert frames["A_deg"].dtype == np.float32 and frames["stop"].dtype == np.int64
    assert frames[[*STATE_NAMES, "stop"]].equals(original[[*STATE_NAMES, "stop"]])


def test_a_foreign_dataset_describes_its_episodes_from_what_it_holds(dataset):
    _edit(dataset, lambda i: [i.pop(key) for key in ("robot_type", SCHEMA_VERSION_KEY)])
    table = pq.read_table(dataset / EPISODES)
    pq.write_table(table.drop_columns([n for n in table.column_names if n.startswith("graspprim/")]),
                   dataset / EPISODES)
    episodes = load_episodes(dataset)
    assert list(episodes["object"]) == ["paper_cup_70", "apple", "pen", "book"]  # from "grasp <object> with ..."
    assert list(episodes["primitive"]) == ["fingertip", "palm", "wrapping", "fingertip"]  # LeRobot's M stats
    assert set(episodes["category"]) == {"unknown"} and list(episodes["seed"]) == [-1] * 4
    assert list(load_frames(dataset).groupby("episode_index")["primitive"].first()) == list(episodes["primitive"])


@pytest.mark.parametrize(
    ("change", "file", "column", "expected"),
    [
        (lambda r: _drop(r, "label.stop"), "meta/info.json", "label.stop", "expected dtype int64 shape [1]"),
        (lambda r: _edit(r, lambda i: i["features"]["label.outcome"].update(dtype="float32")), "meta/info.json",
         "label.outcome", "expected dtype in ['int64', 'int32', 'bool'] and shape [1]"),
        (lambda r: _edit(r, lambda i: i["features"]["observation.motor_load"].update(shape=[2])), "meta/info.json",
         "observation.motor_load", "shape [1]"),
        (lambda r: _edit(r, lambda i: i["features"]["observation.state"].update(
            names=[*STATE_NAMES[:-1], "angle"])), "meta/info.json", "observation.state", "lacks ['A_deg']"),
        (lambda r: _edit(r, lambda i: i["features"]["observation.state"].update(names=None)), "meta/info.json",
         "observation.state", "one name per dimension"),
        (lambda r: _edit(r, lambda i: i.update({SCHEMA_VERSION_KEY: SCHEMA_VERSION + 1})), "meta/info.json",
         SCHEMA_VERSION_KEY, "upgrade graspprim"),
        (lambda r: _edit(r, None, lambda t: _set(t, "observation.state", np.where(
            np.arange(18) == 0, 7.0, _state(t)).astype(np.float32))), DATA, "observation.state",
         "observation.state[M] must be in {1, 2, 3}, got 7.0 (frame index 0)"),
        (lambda r: _edit(r, None, lambda t: t.set_column(t.column_names.index("observation.motor_load"),
                                                         "observation.motor_load",
                                                         t.column("observation.motor_load").cast(pa.float64()))),
         DATA, "observation.motor_load", "expected float"),
    ],
)
def test_one_error_names_the_file_the_feature_and_what_was_expected(dataset, change, file, column, expected):
    change(dataset)
    with pytest.raises(DatasetFormatError) as err:
        load_frames(dataset)
    assert err.value.column == column and err.value.path is not None
    assert str(err.value.path).endswith(file) and expected in str(err.value)


def test_the_schema_version_key_is_read(dataset):
    assert json.loads((dataset / "meta/info.json").read_text())[SCHEMA_VERSION_KEY] == SCHEMA_VERSION  # stamped
    _edit(dataset, lambda i: i.update({SCHEMA_VERSION_KEY: 2}))
    assert read_dataset(dataset).plan.schema_version == 2
    assert read_dataset(dataset).notes[0].startswith("graspprim schema 2: ")


def test_the_writer_takes_a_load_in_every_frame_or_in_none():
    """NaN throughout is a hand without a load sensor; NaN in some frames only is a broken record."""
    from graspprim.dataset import EpisodeRecordError
    from graspprim.dataset.synthetic import synthetic_episode
    from graspprim.dataset.validation import check_episode_record

    record = synthetic_episode(0, n_frames=20)
    record.frames["observation.motor_load"] = np.full((20, 1), np.nan, np.float32)
    cols, _ = check_episode_record(record, fps=100)
    assert np.isnan(cols["observation.motor_load"]).all()
    record.frames["observation.motor_load"][5:] = 0.3
    with pytest.raises(EpisodeRecordError, match="NaN in some frames only"):
        check_episode_record(record, fps=100)
    record.frames["observation.motor_load"][:5] = np.inf
    with pytest.raises(EpisodeRecordError, match="holds NaN or inf"):
        check_episode_record(record, fps=100)
