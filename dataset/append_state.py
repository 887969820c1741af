"""The append-only writer's state: what the committed dataset holds, so a consolidation never re-reads it.

``<root>/staging/writer_state_<k:06d>.json`` is written just before the ``meta/info.json`` that announces
``k`` episodes, and older ones are removed only after that ``info.json`` is in place, so the state of the
committed ``info.json`` always exists (a kill in between leaves one more, which the next call removes). It holds:

* ``episodes``, ``frames``: the totals of ``info.json``;
* ``tasks``: the task strings in ``task_index`` order;
* ``data`` / ``meta_episodes``: the open (last) data file and ``meta/episodes`` file — chunk, file, the rows
  it holds in this state and their in-memory Arrow size in bytes (LeRobot's file-size rule runs on it);
* ``stats``: the exact :class:`~graspprim.dataset.stats.StatsAccumulator` state (float64 by ``repr``).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa

from graspprim.dataset.atomic import atomic_write_bytes
from graspprim.dataset.errors import DatasetFormatError
from graspprim.dataset.stats import StatsAccumulator

__all__ = ["STATE_FORMAT", "AppendState", "OpenFile", "load_state", "remove_states", "state_path", "write_state"]

STATE_FORMAT = 1
_NAME = re.compile(r"^writer_state_(\d{6,})\.json$")


@dataclass
class OpenFile:
    """The last file of one kind (data or ``meta/episodes``), which later episodes are appended to.

    Its rows are not kept in memory: each append streams them from the committed file
    (:class:`~graspprim.dataset.appender.OpenFileAppender`).

    Attributes:
        chunk: Chunk folder index.
        file: File index in the chunk.
        rows: Rows it holds.
        nbytes: In-memory Arrow size of those rows (bytes), summed per appended piece.
    """

    chunk: int
    file: int
    rows: int = 0
    nbytes: int = 0

    def add(self, table: pa.Table) -> None:
        """Count one appended piece (one episode's frames or one ``meta/episodes`` row)."""
        self.rows += table.num_rows
        self.nbytes += table.nbytes

    def to_json(self) -> dict[str, int]:
        return {"chunk": self.chunk, "file": self.file, "rows": self.rows, "nbytes": self.nbytes}


@dataclass
class AppendState:
    """Everything the writer needs to append to a committed dataset (see the module docstring).

    Attributes:
        episodes: Consolidated episodes ``0..episodes-1``.
        frames: Their frames.
        tasks: Task string -> ``task_index``, in index order.
        data: The open data file.
        meta: The open ``meta/episodes`` file.
        stats: The merged statistics of all consolidated frames.
    """

    episodes: int
    frames: int
    tasks: dict[str, int]
    data: OpenFile
    meta: OpenFile
    stats: StatsAccumulator

    @classmethod
    def empty(cls, stats: StatsAccumulator) -> AppendState:
        """The state of a dataset with no episode yet."""
        return cls(0, 0, {}, OpenFile(0, 0), OpenFile(0, 0), stats)

    def to_json(self) -> dict[str, Any]:
        return {"format": STATE_FORMAT, "episodes": self.episodes, "frames": self.frames, "tasks": list(self.tasks),
                "data": self.data.to_json(), "meta_episodes": self.meta.to_json(), "stats": self.stats.to_json()}


def state_path(root: Path, episodes: int) -> Path:
    """Path of the state committed with ``episodes`` consolidated episodes."""
    return Path(root) / "staging" / f"writer_state_{episodes:06d}.json"


def write_state(root: Path, state: AppendState) -> Path:
    """Write the state atomically (before the ``info.json`` that commits it)."""
    path = state_path(root, state.episodes)
    atomic_write_bytes(path, (json.dumps(state.to_json(), sort_keys=True) + "\n").encode("utf-8"))
    return path


def load_state(root: Path, episodes: int, features: dict[str, dict[str, Any]]) -> AppendState | None:
    """The state committed with ``episodes`` episodes, or ``None`` if there is no such file.

    Raises:
        DatasetFormatError: if the file exists but cannot be parsed, naming the file and the key.
    """
    path = state_path(root, episodes)
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if data.get("format") != STATE_FORMAT:
            raise DatasetFormatError(f"writer state format {data.get('format')!r}, expected {STATE_FORMAT}",
                                     path=path, column="format")
        if data["episodes"] != episodes:
            raise DatasetFormatError(f"holds {data['episodes']} episodes, info.json says {episodes}", path=path,
                                     column="episodes")
        opened = [OpenFile(int(d["chunk"]), int(d["file"]), int(d["rows"]), int(d["nbytes"]))
                  for d in (data["data"], data["meta_episodes"])]
        return AppendState(int(data["episodes"]), int(data["frames"]),
                           {task: i for i, task in enumerate(data["tasks"])}, opened[0], opened[1],
                           StatsAccumulator.from_json(data["stats"], features))
    except (ValueError, KeyError, TypeError) as exc:
        raise DatasetFormatError(f"unreadable writer state ({exc!r})", path=path) from exc


def remove_states(root: Path, keep: int) -> None:
    """Delete every state file but the one committed with ``keep`` episodes."""
    folder = Path(root) / "staging"
    if not folder.is_dir():
        return
    for path in folder.iterdir():
        match = _NAME.match(path.name)
        if match and int(match.group(1)) != keep:
            path.unlink(missing_ok=True)
