"""Read a graspprim LeRobot v3.0 dataset into pandas, checking every file against the schema on the way.

The reader trusts ``meta/info.json`` as the commit point: it reads exactly the ``total_episodes`` episodes and
``total_frames`` frames it announces, so a dataset caught mid-consolidation reads as its last consistent state.
Anything off-schema raises :class:`DatasetFormatError` naming the file and the column.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from graspprim.dataset.columns import array_from_column, arrow_type
from graspprim.dataset.errors import DatasetFormatError
from graspprim.dataset.groups import groups_view
from graspprim.dataset.layout import CODEBASE_VERSION, INFO_PATH, TASKS_PATH, data_file, episodes_file
from graspprim.dataset.schema import EPISODE_FEATURES, FEATURES, GEOMETRY_KEYS, flat_columns
from graspprim.dataset.splits import split_by_episode, split_by_object
from graspprim.dataset.tables import GP

# groups_view and the splits live in their own modules and are re-exported here, beside the loaders.
__all__ = ["groups_view", "load_episodes", "load_frames", "read_info", "split_by_episode", "split_by_object"]

_INFO_KEYS = ("codebase_version", "fps", "total_episodes", "total_frames", "total_tasks", "data_path", "features")
_EPISODE_COLUMNS = {
    "episode_index": pa.int64(), "length": pa.int64(), "data/chunk_index": pa.int64(),
    "data/file_index": pa.int64(), "dataset_from_index": pa.int64(), "dataset_to_index": pa.int64(),
    GP + "object": pa.string(), GP + "category": pa.string(), GP + "primitive": pa.string(),
    GP + "seed": pa.int64(), GP + "draw": pa.string(),
    **{f"{GP}geometry/{k}": pa.float64() for k in GEOMETRY_KEYS},
}


def read_info(root: Path) -> dict[str, Any]:
    """Load and check ``meta/info.json``.

    Raises:
        DatasetFormatError: missing or unparsable file, missing key, other codebase version, or a feature whose
            dtype or shape differs from :data:`~graspprim.dataset.schema.FEATURES`.
    """
    path = Path(root) / INFO_PATH
    if not path.is_file():
        raise DatasetFormatError("missing (not a graspprim/LeRobot v3.0 dataset, or never consolidated)", path=path)
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DatasetFormatError(f"not valid JSON ({exc})", path=path) from exc
    for key in _INFO_KEYS:
        if key not in info:
            raise DatasetFormatError("missing key", path=path, column=key)
    if info["codebase_version"] != CODEBASE_VERSION:
        raise DatasetFormatError(f"codebase_version {info['codebase_version']!r}, expected {CODEBASE_VERSION!r}",
                                 path=path, column="codebase_version")
    for name, spec in FEATURES.items():
        got = info["features"].get(name)
        if got is None:
            raise DatasetFormatError("feature missing from 'features'", path=path, column=name)
        if got.get("dtype") != spec["dtype"] or list(got.get("shape", [])) != spec["shape"]:
            raise DatasetFormatError(f"dtype/shape {got.get('dtype')}{got.get('shape')}, expected "
                                     f"{spec['dtype']}{spec['shape']}", path=path, column=name)
    return info


def _read_parquet(path: Path, expected: dict[str, pa.DataType]) -> pa.Table:
    if not path.is_file():
        raise DatasetFormatError("missing file", path=path)
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise DatasetFormatError(f"unreadable Parquet ({exc})", path=path) from exc
    for name, typ in expected.items():
        if name not in table.column_names:
            raise DatasetFormatError("missing column", path=path, column=name)
        if table.schema.field(name).type != typ:
            raise DatasetFormatError(f"type {table.schema.field(name).type}, expected {typ}", path=path, column=name)
    return table


def _episodes_arrow(root: Path, info: dict[str, Any]) -> pa.Table:
    path = episodes_file(root, 0, 0)
    expected = dict(_EPISODE_COLUMNS)
    expected["tasks"] = pa.list_(pa.field("element", pa.string()))
    table = _read_parquet(path, expected)
    n = int(info["total_episodes"])
    table = table.filter(pc.less(table.column("episode_index"), n))
    got = table.column("episode_index").to_numpy()
    if not np.array_equal(np.sort(got), np.arange(n)):
        raise DatasetFormatError(f"episodes are not 0..{n - 1} as info.json says", path=path, column="episode_index")
    return table.take(pa.array(np.argsort(got, kind="stable")))


def load_episodes(root: Path) -> pd.DataFrame:
    """One row per episode.

    Returns:
        Columns ``episode_index, task, length, object, category, primitive, seed, draw`` (a dict),
        ``geometry_<key>`` for each of :data:`GEOMETRY_KEYS` (NaN where not recorded), ``dataset_from_index``,
        ``dataset_to_index``, ``data_chunk_index``, ``data_file_index``.

    Raises:
        DatasetFormatError: naming the file and column that breaks the schema.
    """
    root = Path(root)
    table = _episodes_arrow(root, read_info(root))
    col = {name: table.column(name).to_pylist() for name in table.column_names if not name.startswith("stats/")}
    out = pd.DataFrame({
        "episode_index": np.asarray(col["episode_index"], dtype=np.int64),
        "task": [t[0] if t else "" for t in col["tasks"]],
        "length": np.asarray(col["length"], dtype=np.int64),
        "object": col[GP + "object"],
        "category": col[GP + "category"],
        "primitive": col[GP + "primitive"],
        "seed": np.asarray(col[GP + "seed"], dtype=np.int64),
        "draw": [json.loads(d) for d in col[GP + "draw"]],
        **{f"geometry_{k}": np.asarray(col[f"{GP}geometry/{k}"], dtype=np.float64) for k in GEOMETRY_KEYS},
        "dataset_from_index": np.asarray(col["dataset_from_index"], dtype=np.int64),
        "dataset_to_index": np.asarray(col["dataset_to_index"], dtype=np.int64),
        "data_chunk_index": np.asarray(col["data/chunk_index"], dtype=np.int64),
        "data_file_index": np.asarray(col["data/file_index"], dtype=np.int64),
    })
    return out


def _read_tasks(root: Path) -> list[str]:
    path = root / TASKS_PATH
    table = _read_parquet(path, {"task_index": pa.int64()})
    frame = table.to_pandas()
    order = np.argsort(frame["task_index"].to_numpy(), kind="stable")
    if not np.array_equal(frame["task_index"].to_numpy()[order], np.arange(len(frame))):
        raise DatasetFormatError("task_index is not 0..n-1", path=path, column="task_index")
    return [str(t) for t in frame.index.to_numpy()[order]]


def load_frames(root: Path) -> pd.DataFrame:
    """One row per frame, sorted by global index.

    Returns:
        Columns ``episode_index, frame_index, timestamp, M, T0..T7, P0..P7, A_deg, A_bin, stop, outcome``, the
        privileged ground truth as ``priv_*`` (see :func:`~graspprim.dataset.schema.flat_columns`), then
        ``object, category, primitive, task``. Numeric columns keep their stored dtype (float32 or int64).

    Raises:
        DatasetFormatError: missing ``meta/info.json``, missing column, wrong dtype, truncated Parquet...,
            naming the file and the column.
    """
    root = Path(root)
    info = read_info(root)
    episodes = load_episodes(root)
    tasks = _read_tasks(root)
    expected = {name: arrow_type(spec) for name, spec in FEATURES.items()}
    total = int(info["total_frames"])
    parts = []
    for chunk, file in sorted(set(zip(episodes["data_chunk_index"], episodes["data_file_index"], strict=True))):
        path = data_file(root, int(chunk), int(file))
        table = _read_parquet(path, expected)
        parts.append(table.filter(pc.less(table.column("index"), total)).select(list(FEATURES)))
    frames = pa.concat_tables(parts) if parts else pa.table({n: pa.array([], type=t) for n, t in expected.items()})
    frames = frames.take(pa.array(np.argsort(frames.column("index").to_numpy(), kind="stable")))
    if frames.num_rows != total or not np.array_equal(frames.column("index").to_numpy(), np.arange(total)):
        raise DatasetFormatError(f"{frames.num_rows} frames with index < {total}, expected exactly 0..{total - 1}",
                                 path=root / "data", column="index")
    data: dict[str, Any] = {}
    for name in ("episode_index", "frame_index", "timestamp"):
        data[name] = array_from_column(frames.column(name), FEATURES[name])[:, 0]
    for name, spec in EPISODE_FEATURES.items():
        values = array_from_column(frames.column(name), spec)
        for j, column in enumerate(flat_columns(name)):
            data[column] = values[:, j]
    out = pd.DataFrame(data)
    by_ep = episodes.set_index("episode_index")
    ep = out["episode_index"].to_numpy()
    for key in ("object", "category", "primitive"):
        out[key] = by_ep[key].reindex(ep).to_numpy()
    task_index = array_from_column(frames.column("task_index"), FEATURES["task_index"])[:, 0]
    if len(task_index) and task_index.max() >= len(tasks):
        raise DatasetFormatError(f"task_index {task_index.max()} but only {len(tasks)} tasks", path=root / TASKS_PATH,
                                 column="task_index")
    out["task"] = np.asarray(tasks, dtype=object)[task_index] if len(task_index) else []
    return out
