"""Read a LeRobot v3.0 dataset into pandas, checking every file against the data contract on the way.

Any v3.0 dataset whose ``observation.state`` has the documented names is read, whoever wrote it
(:mod:`graspprim.dataset.contract` says what is required, derived, optional and ignored). The reader trusts
``meta/info.json`` as the commit point: it reads exactly the ``total_episodes`` episodes and ``total_frames``
frames it announces, so a dataset caught mid-consolidation reads as its last consistent state. Anything
off-contract raises :class:`DatasetFormatError` naming the file and the column.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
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
__all__ = ["DatasetView", "frame_columns", "groups_view", "load_episodes", "load_frames", "read_dataset", "read_info",
           "read_plan", "split_by_episode", "split_by_object"]

_INFO_KEYS = ("codebase_version", "fps", "total_episodes", "total_frames", "total_tasks", "data_path", "features")
_BOOKKEEPING = ("timestamp", "frame_index", "episode_index", "index", "task_index")
# Read from every data file whatever columns are asked for: the value checks and the frame order need them.
_ALWAYS_READ = frozenset({"index", "episode_index", "task_index", "observation.state", "label.stop", "label.outcome",
                          ANGLE_BIN_FEATURE})
_STRINGS = ("object", "category", "primitive", "task")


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


def _frame_arrays(root: Path, plan: FeaturePlan, episodes: pd.DataFrame, total: int,
                  keep: frozenset[str] | None = None) -> tuple[dict[str, np.ndarray], tuple[int, int]]:
    """Used features over frames ``0..total-1`` in index order, converted to graspprim's dtypes.

    Every file's schema is checked for every feature of the plan, and the columns the value checks need
    (state, labels, angle bin, bookkeeping) are always read; only the features in ``keep`` (all when ``None``)
    are read beyond those and kept. Each kept feature is written straight into one array of ``total`` rows
    (no per-file parts, no concatenation, no reordering copy). Also returns the smallest and largest
    ``task_index`` seen, for the caller's check against ``meta/tasks.parquet``.
    """
    expected = {name: _accepted_types(spec) for name, spec in plan.read.items()}
    keep = frozenset(plan.read) if keep is None else frozenset(keep) & frozenset(plan.read)
    needed = [name for name in plan.read if name in keep or name in _ALWAYS_READ]
    store = {name: np.empty((total, plan.read[name]["shape"][0]), _stored_dtype(name)) for name in plan.read
             if name in keep}
    seen = np.zeros(total, dtype=bool)
    count, misplaced = 0, False
    task_lo, task_hi = 0, -1
    for chunk, file in sorted(set(zip(episodes["data_chunk_index"], episodes["data_file_index"], strict=True))):
        path = data_file(root, int(chunk), int(file))
        table = _read_parquet(path, expected, needed)
        if table.num_rows and pc.max(table.column("index")).as_py() >= total:  # rows past info.json's commit
            table = table.filter(pc.less(table.column("index"), total))
        arrays = {}
        for name in needed:
            spec = plan.read[name]
            try:
                arrays[name] = array_from_column(table.column(name), spec)
            except ValueError as exc:
                raise DatasetFormatError(f"rows are not {spec['shape'][0]} values wide ({exc})", path=path,
                                         column=name) from exc
        del table
        _check_values(path, plan, arrays)
        index = arrays["index"][:, 0].astype(np.int64)
        n = len(index)
        count += n
        if not n:
            continue
        task_lo = min(task_lo, int(arrays["task_index"].min()))
        task_hi = max(task_hi, int(arrays["task_index"].max()))
        first = int(index[0])
        if first >= 0 and first + n <= total and np.array_equal(index, np.arange(first, first + n)):
            where: slice | np.ndarray = slice(first, first + n)  # the writer's layout: one run of indices
            if seen[where].any():
                misplaced = True
        elif index.min() < 0:
            misplaced = True
            continue
        else:
            where = index
            if seen[where].any() or len(np.unique(index)) != n:
                misplaced = True
        seen[where] = True
        for name in store:
            store[name][where] = arrays[name]
        del arrays
    if misplaced or count != total or not seen.all():
        raise DatasetFormatError(f"{count} frames with index < {total}, expected exactly 0..{total - 1}",
                                 path=root / "data", column="index")
    return store, (task_lo, task_hi)


def _stored_dtype(name: str) -> np.dtype:
    """The dtype a feature is kept in (graspprim's, whatever the file stores): float32 for the state, the load,
    the privileged features and the timestamp, int64 for the indices, the angle bin and the labels."""
    floats = name in ("observation.state", MOTOR_LOAD_FEATURE, "timestamp") or name.startswith("privileged.")
    return np.dtype(np.float32 if floats else np.int64)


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


def _columns(plan: FeaturePlan, arrays: dict[str, np.ndarray], notes: list[str],
             wanted: frozenset[str] | None = None) -> dict[str, np.ndarray]:
    """The flat frame columns in the documented order (see :func:`load_frames`), those in ``wanted`` only (all
    when ``None``); 1-D views of ``arrays`` wherever the dtype already is graspprim's (no copy)."""
    def want(name: str) -> bool:
        return wanted is None or name in wanted

    data: dict[str, np.ndarray] = {}
    for name in ("episode_index", "frame_index"):
        if want(name):
            data[name] = arrays[name][:, 0].astype(np.int64, copy=False)
    if want("timestamp"):
        data["timestamp"] = arrays["timestamp"][:, 0].astype(np.float32, copy=False)
    state = arrays["observation.state"].astype(np.float32, copy=False)
    for j, name in zip(plan.state_index, STATE_NAMES, strict=True):
        if want(name):
            data[name] = state[:, j]
    if want("A_bin"):
        stored_bin = arrays.get(ANGLE_BIN_FEATURE)
        data["A_bin"] = (stored_bin[:, 0].astype(np.int64, copy=False) if stored_bin is not None
                         else angle_bins(state[:, plan.state_index[STATE_NAMES.index("A_deg")]]))
    for name, feature in (("stop", "label.stop"), ("outcome", "label.outcome")):
        if want(name):
            data[name] = arrays[feature][:, 0].astype(np.int64, copy=False)
    if plan.load_source is not None and want(LOAD_NAME):
        raw = (arrays[MOTOR_LOAD_FEATURE][:, 0] if plan.load_source == MOTOR_LOAD_FEATURE
               else arrays["observation.state"][:, plan.load_state_index])
        load = raw.astype(np.float32, copy=False)
        if len(load) and np.isnan(load).all():
            notes.append(f"lacks the motor load: {plan.load_source} is NaN in every frame (no load sensor)")
        else:
            data[LOAD_NAME] = load
            episode = arrays["episode_index"][:, 0]
            missing = int(pd.Series(np.isnan(load)).groupby(episode).all().sum())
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
            if want(column):
                data[column] = values[:, j]
    if unmeasured:
        notes.append(f"NaN in every frame (not measured), treated as absent: {', '.join(unmeasured)}")
    return data


def _features_for(plan: FeaturePlan, columns: frozenset[str]) -> frozenset[str]:
    """The stored features to keep so that the flat ``columns`` can be built (besides the always-read ones)."""
    keep = {"observation.state", "episode_index"}
    for name in ("frame_index", "timestamp"):
        if name in columns:
            keep.add(name)
    if "A_bin" in columns:
        keep.add(ANGLE_BIN_FEATURE)
    if "stop" in columns:
        keep.add("label.stop")
    if "outcome" in columns:
        keep.add("label.outcome")
    if LOAD_NAME in columns and plan.load_source == MOTOR_LOAD_FEATURE:
        keep.add(MOTOR_LOAD_FEATURE)
    if "task" in columns:
        keep.add("task_index")
    for name in EPISODE_FEATURES:
        if name.startswith("privileged.") and columns & set(flat_columns(name)):
            keep.add(name)
    return frozenset(keep)


def _string_column(values: pd.Series, positions: np.ndarray, categorical: bool = False) -> Any:
    """``values`` taken at ``positions``, as a frame column: the arrow-backed ``str`` array itself when that is
    the column's dtype (no Python string per frame), else the object array pandas infers the dtype from; with
    ``categorical``, a :class:`pandas.Categorical` of the distinct values (one small integer code per frame)."""
    if categorical:
        distinct = pd.Categorical(values)
        return pd.Categorical.from_codes(distinct.codes[positions], dtype=distinct.dtype)
    taken = values.take(positions)
    return taken.array if taken.dtype == "str" else taken.to_numpy()


def _read(root: Path, columns: Sequence[str] | None, categorical: bool = False) -> DatasetView:
    """:func:`read_dataset`, building only ``columns`` of the frames (all when ``None``), the string columns as
    :class:`pandas.Categorical` when ``categorical``."""
    root = Path(root)
    wanted = None if columns is None else frozenset(columns)
    info, plan = read_plan(root)
    episodes, notes = read_episodes(root, info, plan)
    notes = [*plan.notes(), *notes]
    tasks = _read_tasks(root)
    keep = None if wanted is None else _features_for(plan, wanted)
    arrays, (task_lo, task_hi) = _frame_arrays(root, plan, episodes, int(info["total_frames"]), keep)
    out = pd.DataFrame(_columns(plan, arrays, notes, wanted), copy=False)
    ep = arrays["episode_index"][:, 0]
    state = arrays.pop("observation.state")
    if not plan.written_by_graspprim and len(ep):
        # The primitive of an episode another writer made is its M (constant over an execution).
        m = state[:, plan.state_index[0]]
        first_m = pd.Series(m).groupby(ep, sort=True).first()
        names = first_m.round().astype(int).map(PRIMITIVE_BY_M)
        episodes["primitive"] = names.reindex(episodes["episode_index"]).fillna("unknown").to_numpy()
    del state
    # read_episodes guarantees the episodes are exactly 0..n-1, in order: episode e is row e.
    n_episodes = len(episodes)
    if len(ep) and (ep.min() < 0 or ep.max() >= n_episodes):
        bad = int(ep[(ep < 0) | (ep >= n_episodes)][0])
        raise DatasetFormatError(f"frames of episode {bad}, which meta/episodes does not list", path=root / "data",
                                 column="episode_index")
    for key in ("object", "category", "primitive"):
        if wanted is None or key in wanted:
            out[key] = _string_column(episodes[key], ep, categorical)
    if len(ep) and (task_hi >= len(tasks) or task_lo < 0):
        raise DatasetFormatError(f"task_index {task_hi} but only {len(tasks)} tasks", path=root / TASKS_PATH,
                                 column="task_index")
    if wanted is None or "task" in wanted:
        task_index = arrays["task_index"][:, 0]
        out["task"] = (_string_column(pd.Series(np.asarray(tasks, dtype=object)), task_index, categorical)
                       if len(task_index) else [])
    if wanted is not None:
        out = out[[c for c in columns if c in out.columns]]
    return DatasetView(info=info, plan=plan, episodes=episodes, frames=out, notes=notes)


def read_dataset(root: Path) -> DatasetView:
    """Read a whole dataset: info, plan, episodes, frames and the notes ``dataset info`` prints.

    Raises:
        DatasetFormatError: naming the file and the column that breaks the contract.
    """
    return _read(root, None)


def frame_columns() -> list[str]:
    """Every column name :func:`load_frames` can return, in its order (a dataset lacking ``L_Nm`` or some
    ``priv_*`` feature returns fewer); the names ``load_frames(root, columns=...)`` accepts."""
    privileged = [c for n in EPISODE_FEATURES if n.startswith("privileged.") for c in flat_columns(n)]
    return ["episode_index", "frame_index", "timestamp", *STATE_NAMES, "A_bin", "stop", "outcome", LOAD_NAME,
            *privileged, *_STRINGS]


def load_frames(root: Path, columns: Sequence[str] | None = None, categorical: bool = False) -> pd.DataFrame:
    """One row per frame, sorted by global index.

    Args:
        root: Dataset folder.
        columns: Build only these columns (names from :func:`frame_columns`), in this order; a name the dataset
            does not have (``L_Nm``, a ``priv_*`` it lacks or records as NaN throughout) is left out, as in the
            full read. The result equals ``load_frames(root)[[c for c in columns if c in that]]``, but only
            the stored features those columns need are read, beside the ones every read checks
            (``observation.state``, labels, angle bin, ``index``, ``episode_index``, ``task_index``); the
            schema of every file is still checked for every feature, the values of unread ones are not.
            ``None`` (the default) builds every column.
        categorical: Give ``object, category, primitive, task`` as :class:`pandas.Categorical` (the same values,
            one small integer code per frame instead of a string) rather than ``str``; what
            :func:`~graspprim.dataset.groups.groups_view` makes of them is the same.

    Returns:
        Columns ``episode_index, frame_index, timestamp, M, T0..T7, P0..P7, A_deg, A_bin, stop, outcome``, then
        ``L_Nm`` (the servo load reading, N·m) when the dataset has it, the privileged ground truth as
        ``priv_*`` (see :func:`~graspprim.dataset.schema.flat_columns`) where the dataset has it, then
        ``object, category, primitive, task``. ``A_bin`` is computed from ``A_deg`` when not stored. Dtypes:
        ``M..A_deg``, ``L_Nm``, ``timestamp`` float32; indices, ``A_bin`` and labels int64.

    Raises:
        ValueError: ``columns`` names a column :func:`frame_columns` does not list (the message lists them).
        DatasetFormatError: missing ``meta/info.json``, missing column, wrong dtype, truncated Parquet, a value
            out of range..., naming the file and the column.
    """
    if columns is not None:
        if isinstance(columns, str):
            raise ValueError(f"columns must be a list of column names, got the string {columns!r}")
        allowed = frame_columns()
        unknown = [c for c in columns if c not in allowed]
        if unknown:
            raise ValueError(f"load_frames has no column(s) {unknown}; allowed: {allowed}")
        columns = list(dict.fromkeys(columns))
    return _read(root, columns, categorical).frames
