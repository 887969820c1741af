"""Paths and ``meta/info.json`` of the LeRobot v3.0 on-disk layout (as in ``lerobot/datasets/utils.py`` 0.4.4).

::

    <root>/
      meta/info.json                                 codebase_version v3.0, fps, totals, features, path templates
      meta/stats.json                                per-feature min/max/mean/std/count/q01..q99 over all frames
      meta/tasks.parquet                             task string (pandas index) -> task_index
      meta/episodes/chunk-000/file-000.parquet       one row per episode: LeRobot columns + stats/* + graspprim/*;
                                                     more files by size, like the data files
      data/chunk-000/file-000.parquet                frames of many episodes, sorted by index; more files by size
                                                     (only the last one is ever rewritten: the writer appends)
      staging/episode_000123.parquet                 graspprim only: the durable record of an episode that is not
                                                     consolidated yet (see staging); removed once it is
      staging/writer_state_000123.json               graspprim only: the append-only writer's state for the
                                                     committed info.json (see append_state)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from graspprim.dataset.schema import SCHEMA_VERSION, SCHEMA_VERSION_KEY

__all__ = [
    "CODEBASE_VERSION",
    "DATA_PATH",
    "DATA_ROW_GROUP_ROWS",
    "EPISODES_ROW_GROUP_ROWS",
    "EPISODES_PATH",
    "INFO_PATH",
    "STATS_PATH",
    "TASKS_PATH",
    "build_info",
    "data_file",
    "episodes_file",
    "next_chunk_file",
]

CODEBASE_VERSION = "v3.0"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
CHUNK_FILE_PATTERN = "chunk-{chunk_index:03d}/file-{file_index:03d}"
DATA_PATH = "data/" + CHUNK_FILE_PATTERN + ".parquet"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE_PATTERN + ".parquet"
DEFAULT_DATA_FILE_SIZE_IN_MB = 100
# Rows per Parquet row group the writer uses (LeRobot reads any): ~4 MB of frames, ~1.3 MB of meta/episodes rows.
DATA_ROW_GROUP_ROWS = 16384
EPISODES_ROW_GROUP_ROWS = 256
DEFAULT_VIDEO_FILE_SIZE_IN_MB = 200
ROBOT_TYPE = "graspprim_soft_suction_hand"


def data_file(root: Path, chunk_index: int, file_index: int) -> Path:
    """Path of one data Parquet file."""
    return Path(root) / DATA_PATH.format(chunk_index=chunk_index, file_index=file_index)


def episodes_file(root: Path, chunk_index: int, file_index: int) -> Path:
    """Path of one ``meta/episodes`` Parquet file."""
    return Path(root) / EPISODES_PATH.format(chunk_index=chunk_index, file_index=file_index)


def next_chunk_file(chunk_index: int, file_index: int, chunks_size: int) -> tuple[int, int]:
    """The (chunk, file) after this one: ``chunks_size`` files per chunk folder, as LeRobot counts them."""
    if file_index == chunks_size - 1:
        return chunk_index + 1, 0
    return chunk_index, file_index + 1


def build_info(*, fps: int, features: dict[str, Any], total_episodes: int, total_frames: int, total_tasks: int,
               chunks_size: int, data_files_size_in_mb: int) -> dict[str, Any]:
    """The ``meta/info.json`` content: the keys LeRobot's ``create_empty_dataset_info`` writes, plus
    :data:`~graspprim.dataset.schema.SCHEMA_VERSION_KEY` (the graspprim schema version that wrote the dataset,
    which LeRobot ignores and the reader checks).

    Args:
        fps: Frame rate (Hz).
        features: Full feature spec (episode features plus bookkeeping columns).
        total_episodes: Episodes in the consolidated dataset (``0..total_episodes-1``).
        total_frames: Frames over all those episodes.
        total_tasks: Rows of ``meta/tasks.parquet``.
        chunks_size: Files per chunk folder.
        data_files_size_in_mb: Size above which a new data file is started.
    """
    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": ROBOT_TYPE,
        "total_episodes": total_episodes,
        "total_frames": total_frames,
        "total_tasks": total_tasks,
        "chunks_size": chunks_size,
        "data_files_size_in_mb": data_files_size_in_mb,
        "video_files_size_in_mb": DEFAULT_VIDEO_FILE_SIZE_IN_MB,
        "fps": fps,
        "splits": {"train": f"0:{total_episodes}"} if total_episodes else {},
        "data_path": DATA_PATH,
        "video_path": None,
        "features": {name: {"dtype": s["dtype"], "shape": list(s["shape"]), "names": s["names"]}
                     for name, s in features.items()},
        SCHEMA_VERSION_KEY: SCHEMA_VERSION,
    }
