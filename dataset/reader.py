"""Read a LeRobot v3.0 dataset into pandas, checking every file against the data contract on the way.

Any v3.0 dataset whose ``observation.state`` has the documented names is read, whoever wrote it
(:mod:`graspprim.dataset.contract` says what is required, derived, optional and ignored). The reader trusts
``meta/info.json`` as the commit point: it reads exactly the ``total_episodes`` episodes and ``total_frames``
frames it announces, so a dataset caught mid-consolidation reads as its last consistent state. Anything
off-contract raises :class:`DatasetFormatError` naming the file and the column.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from graspprim.dataset.columns import array_from_column, arrow_type
from graspprim.dataset.contract import ANGLE_BIN_FEATURE, FeaturePlan, resolve_features
from graspprim.dataset.episodes import read_episodes
from graspprim.dataset.errors import DatasetFormatError
from graspprim.dataset.groups import groups_view
from graspprim.dataset.layout import CODEBASE_VERSION, INFO_PATH, TASKS_PATH, data_file
from graspprim.dataset.schema import (
    EPISODE_FEATURES,
    LOAD_NAME,
    MOTOR_LOAD_FEATURE,
    PRIMITIVE_BY_M,
    STATE_NAMES,
    angle_bins,
    flat_columns,
)
from graspprim.dataset.splits import split_by_episode, split_by_object
from graspprim.dataset.validation import first_out_of_range

# groups_view and the splits live in their own modules and are re-exported here, beside the loaders.
__all__ = ["DatasetView", "groups_view", "load_episodes", "load_frames", "read_dataset", "read_info", "read_plan",
           "split_by_episode", "split_by_object"]

_INFO_KEYS = ("codebase_version", "fps", "total_episodes", "total_frames", "total_tasks", "data_path", "features")
_BOOKKEEPING = ("timestamp", "frame_index", "episode_index", "index", "task_index")


def read_plan(root: Path) -> tuple[dict[str, Any], FeaturePlan]:
    """Load ``meta/info.json`` and resolve its features (see :func:`~graspprim.dataset.contract.resolve_features`).

    Raises:
        DatasetFormatError: missing or unparsable file, missing key, other codebase version, a required feature
            missing or a used one mistyped (naming the file, the feature and what was expected).
    """
    path = Path(root) / INFO_PATH
    if not path.is_file():
        raise DatasetFormatError("missing (not a LeRobot v3.0 dataset, or never consolidated)", path=path)
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DatasetFormatError(f"not valid JSON ({exc})", path=path) from exc
    if not isinstance(info, dict):
        raise DatasetFormatError("not a JSON object", path=path)
    for key in _INFO_KEYS:
        if key not in info:
            raise DatasetFormatError("missing key", path=path, column=key)
    if info["codebase_version"] != CODEBASE_VERSION:
        raise DatasetFormatError(f"codebase_version {info['codebase_version']!r}, expected {CODEBASE_VERSION!r} "
                                 "(convert older LeRobot datasets with LeRobot's own v2.1 -> v3.0 script)",
                                 path=path, column="codebase_version")
    return info, resolve_features(info, path)


def read_info(root: Path) -> dict[str, Any]:
    """Load and check ``meta/info.json`` (as :func:`read_plan`) and return its content."""
    return read_plan(root)[0]


def load_episodes(root: Path) -> pd.DataFrame:
    """One row per episode.

    Returns:
        Columns ``episode_index, task, length, object, category, primitive, seed, draw`` (a dict),
        ``geometry_<key>`` for each of :data:`~graspprim.dataset.schema.GEOMETRY_KEYS` (NaN where not recorded),
        ``dataset_from_index``, ``dataset_to_index``, ``data_chunk_index``, ``data_file_index``. For a dataset
        another writer made, see :func:`~graspprim.dataset.episodes.read_episodes` for what fills the
        graspprim columns.

    Raises:
        DatasetFormatError: naming the file and column that breaks the schema.
    """
    root = Path(root)
    info, plan = read_plan(root)
    return read_episodes(root, info, plan)[0]


def _read_tasks(root: Path) -> list[str]:
    path = root / TASKS_PATH
    table = _read_parquet(path, {"task_index": [pa.int64()]}, None)
    frame = table.to_pandas()
    order = np.argsort(frame["task_index"].to_numpy(), kind="stable")
    if not np.array_equal(frame["task_index"].to_numpy()[order], np.arange(len(frame))):
        raise DatasetFormatError("task_index is not 0..n-1", path=path, column="task_index")
    return [str(t) for t in frame.index.to_numpy()[order]]


def _read_parquet(path: Path, expected: dict[str, list[pa.DataType]], columns: list[str] | None) -> pa.Table:
    """Read ``columns`` (all when ``None``) of a Parquet file, checking each expected column's Arrow type."""
    if not path.is_file():
        raise DatasetFormatError("missing file", path=path)
    try:
        schema = pq.read_schema(path)
        for name, types in expected.items():
            if name not in schema.names:
                raise DatasetFormatError("missing column", path=path, column=name)
            if schema.field(name).type not in types:
                raise DatasetFormatError(f"type {schema.field(name).type}, expected {types[0]}", path=path,
                                         column=name)
        return pq.read_table(path, columns=columns)
    except (OSError, pa.ArrowException) as exc:
        raise DatasetFormatError(f"unreadable Parquet ({exc})", path=path) from exc


def _accepted_types(spec: dict[str, Any]) -> list[pa.DataType]:
    """Arrow types a feature of this declared spec may be stored as: LeRobot's, or a variable-length list."""
    typ = arrow_type(spec)
    if pa.types.is_fixed_size_list(typ):
        return [typ, pa.list_(pa.field("element", typ.value_type)), pa.list_(typ.value_type)]
    return [typ]


@dataclass
class DatasetView:
    """A dataset as the reader sees it.

    Attributes:
        info: ``meta/info.json`` content.
        plan: How its features were resolved.
        episodes: :func:`load_episodes` output.
        frames: :func:`load_frames` output.
        notes: What a user should know (derived columns, absent and ignored features, defaults filled in).
    """

    info: dict[str, Any]
    plan: FeaturePlan
    episodes: pd.DataFrame
    frames: pd.DataFrame
    notes: list[str] = field(default_factory=list)

    @property
    def has_load(self) -> bool:
        """Whether the frames carry the servo load column ``L_Nm``."""
        return LOAD_NAME in self.frames.columns


def _frame_arrays(root: Path, plan: FeaturePlan, episodes: pd.DataFrame, total: int) -> dict[str, np.ndarray]:
    """Every used feature over frames ``0..total-1`` in index order, converted to graspprim's dtypes."""
    expected = {name: _accepted_types(spec) for name, spec in plan.read.items()}
    parts: dict[str, list[np.ndarray]] = {name: [] for name in plan.read}
    for chunk, file in sorted(set(zip(episodes["data_chunk_index"], episodes["data_file_index"], strict=True))):
        path = data_file(root, int(chunk), int(file))
        table = _read_parquet(path, expected, list(plan.read))
        if table.num_rows and pc.max(table.column("index")).as_py() >= total:  # rows past info.json's commit
            table = table.filter(pc.less(table.column("index"), total))
        arrays = {}
        for name, spec in plan.read.items():
            try:
                arrays[name] = array_from_column(table.column(name), spec)
            except ValueError as exc:
                raise DatasetFormatError(f"rows are not {spec['shape'][0]} values wide ({exc})", path=path,
                                         column=name) from exc
        _check_values(path, plan, arrays)
        for name, values in arrays.items():
            parts[name].append(values)
    data = {}
    for name, spec in plan.read.items():  # one feature at a time: its parts are freed as it is joined
        pieces = parts.pop(name)
        data[name] = np.concatenate(pieces) if pieces else np.zeros((0, spec["shape"][0]), np.dtype(spec["dtype"]))
        del pieces
    index = data["index"][:, 0].astype(np.int64)
    if len(index) == total and np.array_equal(index, np.arange(total)):
        return data  # the files hold the frames in index order (as the writer writes them): no copy
    order = np.argsort(index, kind="stable")
    if len(index) != total or not np.array_equal(index[order], np.arange(total)):
        raise DatasetFormatError(f"{len(index)} frames with index < {total}, expected exactly 0..{total - 1}",
                                 path=root / "data", column="index")
    return {name: values[order] for name, values in data.items()}


def _check_values(path: Path, plan: FeaturePlan, arrays: dict[str, np.ndarray]) -> None:
    """The schema's value ranges on one data file's rows (M, switches, A_deg, angle bin, labels)."""
    state = arrays["observation.state"][:, list(plan.state_index)].astype(np.float64)
    if not np.isfinite(state).all():
        raise DatasetFormatError(f"holds NaN or inf in {STATE_NAMES}", path=path, column="observation.state")
    bins = arrays[ANGLE_BIN_FEATURE] if ANGLE_BIN_FEATURE in arrays else angle_bins(state[:, 17])
    bad = first_out_of_range({"observation.state": state, ANGLE_BIN_FEATURE: bins,
                              "label.stop": arrays["label.stop"], "label.outcome": arrays["label.outcome"]})
    if bad is not None:
        what, allowed, value, row = bad
        frame = int(arrays["index"][row, 0])
        raise DatasetFormatError(f"{what} must be {allowed}, got {value!r} (frame index {frame})", path=path,
                                 column=what.split("[")[0])


def _columns(plan: FeaturePlan, arrays: dict[str, np.ndarray], notes: list[str]) -> dict[str, np.ndarray]:
    """The flat frame columns in the documented order (see :func:`load_frames`)."""
    data: dict[str, np.ndarray] = {}
    for name in ("episode_index", "frame_index"):
        data[name] = arrays[name][:, 0].astype(np.int64)
    data["timestamp"] = arrays["timestamp"][:, 0].astype(np.float32)
    state = arrays["observation.state"].astype(np.float32, copy=False)
    for j, name in zip(plan.state_index, STATE_NAMES, strict=True):
        data[name] = state[:, j]
    stored_bin = arrays.get(ANGLE_BIN_FEATURE)
    data["A_bin"] = stored_bin[:, 0].astype(np.int64) if stored_bin is not None else angle_bins(data["A_deg"])
    data["stop"] = arrays["label.stop"][:, 0].astype(np.int64)
    data["outcome"] = arrays["label.outcome"][:, 0].astype(np.int64)
    if plan.load_source is not None:
        raw = (arrays[MOTOR_LOAD_FEATURE][:, 0] if plan.load_source == MOTOR_LOAD_FEATURE
               else arrays["observation.state"][:, plan.load_state_index])
        load = raw.astype(np.float32)
        if len(load) and np.isnan(load).all():
            notes.append(f"lacks the motor load: {plan.load_source} is NaN in every frame (no load sensor)")
        else:
            data[LOAD_NAME] = load
            missing = int(pd.Series(np.isnan(load)).groupby(data["episode_index"]).all().sum())
            if missing:
                notes.append(f"motor load is NaN (not measured) in {missing} episode(s)")
    unmeasured = []
    for name, spec in EPISODE_FEATURES.items():
        if not name.startswith("privileged.") or name not in arrays:
            continue
        values = arrays[name].astype(np.dtype(spec["dtype"]), copy=False)
        if values.size and np.isnan(values).all():
            unmeasured.append(name)
            continue
        for j, column in enumerate(flat_columns(name)):
            data[column] = values[:, j]
    if unmeasured:
        notes.append(f"NaN in every frame (not measured), treated as absent: {', '.join(unmeasured)}")
    return data


def read_dataset(root: Path) -> DatasetView:
    """Read a whole dataset: info, plan, episodes, frames and the notes ``dataset info`` prints.

    Raises:
        DatasetFormatError: naming the file and the column that breaks the contract.
    """
    root = Path(root)
    info, plan = read_plan(root)
    episodes, notes = read_episodes(root, info, plan)
    notes = [*plan.notes(), *notes]
    tasks = _read_tasks(root)
    arrays = _frame_arrays(root, plan, episodes, int(info["total_frames"]))
    out = pd.DataFrame(_columns(plan, arrays, notes))
    ep = out["episode_index"].to_numpy()
    if not plan.written_by_graspprim and len(out):
        # The primitive of an episode another writer made is its M (constant over an execution).
        first_m = out.groupby("episode_index", sort=True)["M"].first()
        names = first_m.round().astype(int).map(PRIMITIVE_BY_M)
        episodes["primitive"] = names.reindex(episodes["episode_index"]).fillna("unknown").to_numpy()
    by_ep = episodes.set_index("episode_index")
    if len(ep) and not np.isin(ep, by_ep.index.to_numpy()).all():
        raise DatasetFormatError(f"frames of episode {int(ep[~np.isin(ep, by_ep.index)][0])}, which meta/episodes "
                                 "does not list", path=root / "data", column="episode_index")
    for key in ("object", "category", "primitive"):
        out[key] = by_ep[key].reindex(ep).to_numpy()
    task_index = arrays["task_index"][:, 0].astype(np.int64)
    if len(task_index) and (task_index.max() >= len(tasks) or task_index.min() < 0):
        raise DatasetFormatError(f"task_index {task_index.max()} but only {len(tasks)} tasks", path=root / TASKS_PATH,
                                 column="task_index")
    out["task"] = np.asarray(tasks, dtype=object)[task_index] if len(task_index) else []
    return DatasetView(info=info, plan=plan, episodes=episodes, frames=out, notes=notes)


def load_frames(root: Path) -> pd.DataFrame:
    """One row per frame, sorted by global index.

    Returns:
        Columns ``episode_index, frame_index, timestamp, M, T0..T7, P0..P7, A_deg, A_bin, stop, outcome``, then
        ``L_Nm`` (the servo load reading, N·m) when the dataset has it, the privileged ground truth as
        ``priv_*`` (see :func:`~graspprim.dataset.schema.flat_columns`) where the dataset has it, then
        ``object, category, primitive, task``. ``A_bin`` is computed from ``A_deg`` when not stored. Dtypes:
        ``M..A_deg``, ``L_Nm``, ``timestamp`` float32; indices, ``A_bin`` and labels int64.

    Raises:
        DatasetFormatError: missing ``meta/info.json``, missing column, wrong dtype, truncated Parquet, a value
            out of range..., naming the file and the column.
    """
    return read_dataset(root).frames
