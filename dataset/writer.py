"""The dataset writer: durable per-episode staging plus idempotent consolidation into LeRobot v3.0 files.

Typical use by the collection loop::

    writer = DatasetWriter(Path("out/ds"), fps=100)
    todo = [i for i in range(n) if i not in writer.completed_episodes()]   # --resume
    for i in todo:
        writer.add_episode(run_episode(i))       # durable once it returns
        if i % 10 == 0:
            writer.consolidate()                 # the dataset on disk is loadable after each call
    writer.consolidate()

Guarantees:
    * ``add_episode`` writes one staging file atomically (temp + fsync + ``os.replace``); many processes may
      call it at once for different episodes. Only one process may call ``consolidate`` at a time.
    * ``consolidate`` writes the data files first, then ``meta/episodes``, ``meta/tasks.parquet``,
      ``meta/stats.json`` and ``meta/info.json`` last, each atomically. Episodes are only ever appended in
      index order, so a kill at any instant leaves every file parseable and the state described by the
      (old or new) ``info.json`` loadable.
    * The consolidated files are a pure function of the staged episodes ``0..k-1`` (sorted; fixed Parquet
      options; canonical JSON; exact numpy statistics): a killed-and-resumed run gives byte-identical files
      to a straight one.
    * LeRobot addresses episodes by position, so only the contiguous prefix ``0..k-1`` of staged episodes is
      consolidated; staged episodes after a gap are kept durable and reported as ``pending``.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa

from graspprim.dataset.atomic import TMP_MARK, atomic_write_json, atomic_write_parquet
from graspprim.dataset.columns import array_from_column
from graspprim.dataset.errors import DatasetError, DatasetFormatError
from graspprim.dataset.layout import (
    DEFAULT_DATA_FILE_SIZE_IN_MB,
    INFO_PATH,
    STATS_PATH,
    TASKS_PATH,
    build_info,
    data_file,
    episodes_file,
    next_chunk_file,
)
from graspprim.dataset.reader import read_info
from graspprim.dataset.schema import FEATURES, EpisodeRecord
from graspprim.dataset.staging import STAGING_DIR, StagedEpisode, read_header, read_staged, scan_staging, write_staged
from graspprim.dataset.stats import feature_stats, stats_to_json
from graspprim.dataset.tables import EpisodePlacement, episodes_table, frame_table, tasks_table
from graspprim.dataset.validation import check_episode_record

__all__ = ["ConsolidationReport", "DatasetWriter"]

log = logging.getLogger(__name__)
_TMP_PID = re.compile(re.escape(TMP_MARK) + r"(\d+)$")


@dataclass(frozen=True)
class ConsolidationReport:
    """What one :meth:`DatasetWriter.consolidate` call wrote.

    Attributes:
        episodes: Episodes in the consolidated dataset (``0..episodes-1``).
        frames: Frames over those episodes.
        tasks: Distinct tasks.
        pending: Staged episodes left out because an earlier index is not staged yet.
        data_files: Data files written, relative to the root.
    """

    episodes: int
    frames: int
    tasks: int
    pending: tuple[int, ...]
    data_files: tuple[str, ...]


class DatasetWriter:
    """Writes a graspprim dataset in the LeRobot v3.0 layout (see the module docstring for the guarantees).

    Args:
        root: Dataset folder (created if needed).
        fps: Frame rate of every episode (Hz); ``timestamp = frame_index / fps``.
        repo_id: LeRobot repo id the dataset is meant to be loaded under (not stored in the files).
        chunk_size: Files per ``chunk-XXX`` folder (LeRobot's ``chunks_size``).
        data_files_size_in_mb: A new data file is started before one would exceed this (in-memory Arrow size).
    """

    def __init__(self, root: Path, fps: int, repo_id: str = "graspprim/sim", chunk_size: int = 1000,
                 data_files_size_in_mb: int = DEFAULT_DATA_FILE_SIZE_IN_MB) -> None:
        if not isinstance(fps, int) or isinstance(fps, bool) or fps <= 0:
            raise ValueError(f"fps must be a positive int, got {fps!r}")
        if chunk_size < 1 or data_files_size_in_mb < 1:
            raise ValueError(f"chunk_size and data_files_size_in_mb must be >= 1, got {chunk_size}, "
                             f"{data_files_size_in_mb}")
        self.root = Path(root)
        self.fps = fps
        self.repo_id = repo_id
        self.chunk_size = int(chunk_size)
        self.data_files_size_in_mb = int(data_files_size_in_mb)
        self.root.mkdir(parents=True, exist_ok=True)
        self._cache: dict[int, tuple[tuple[int, int, int], StagedEpisode]] = {}
        self._check_existing_info()

    def _check_existing_info(self) -> None:
        if (self.root / INFO_PATH).exists():
            info = read_info(self.root)
            if info["fps"] != self.fps:
                raise DatasetError(f"{self.root / INFO_PATH}: dataset was written at {info['fps']} fps, "
                                   f"writer opened with fps={self.fps}")

    def completed_episodes(self) -> set[int]:
        """Episodes durably staged on disk (resume skips these). Unreadable staging files are left out, with a
        warning, so that a resumed run writes them again."""
        done: set[int] = set()
        for ep, path in scan_staging(self.root).items():
            try:
                read_header(path)
            except DatasetFormatError as exc:
                log.warning("ignoring unreadable staged episode: %s", exc)
                continue
            done.add(ep)
        return done

    def add_episode(self, record: EpisodeRecord) -> None:
        """Validate and stage one episode; it is durable once this returns (re-adding an index replaces it).

        Raises:
            EpisodeRecordError: naming the episode and the feature or meta key that breaks the schema.
        """
        columns, meta = check_episode_record(record, self.fps)
        write_staged(self.root, int(record.episode_index), record.task, meta, columns, self.fps)

    def _load(self, ep: int, path: Path) -> StagedEpisode:
        """Read a staged episode, reusing the copy read by an earlier consolidate while the file is unchanged."""
        st = path.stat()
        key = (st.st_mtime_ns, st.st_size, st.st_ino)
        hit = self._cache.get(ep)
        if hit is not None and hit[0] == key:
            return hit[1]
        staged = read_staged(path)
        if staged.fps != self.fps:
            raise DatasetFormatError(f"staged at {staged.fps} fps, writer is at {self.fps}", path=path, column="fps")
        self._cache[ep] = (key, staged)
        return staged

    def consolidate(self) -> ConsolidationReport:
        """(Re)write the v3.0 files from the staged episodes ``0..k-1``; data first, ``meta/info.json`` last.

        Returns:
            What was written; ``pending`` lists staged episodes held back by a gap.

        Raises:
            DatasetFormatError: if a staged episode in the prefix cannot be read (the message names its file).
        """
        self._remove_dead_temp_files()
        staged = scan_staging(self.root)
        k = 0
        while k in staged:
            k += 1
        pending = tuple(ep for ep in staged if ep >= k)
        if k == 0:
            return ConsolidationReport(0, 0, 0, pending, ())
        episodes = [self._load(ep, staged[ep]) for ep in range(k)]

        tasks: dict[str, int] = {}
        for ep in episodes:
            tasks.setdefault(ep.task, len(tasks))
        limit = self.data_files_size_in_mb * 1024 * 1024
        placements: list[EpisodePlacement] = []
        files: list[list[pa.Table]] = [[]]
        file_ids = [(0, 0)]
        size, start = 0, 0
        for ep in episodes:
            table = frame_table(ep, start, tasks[ep.task], self.fps)
            if files[-1] and size + table.nbytes > limit:
                files.append([])
                file_ids.append(next_chunk_file(*file_ids[-1], self.chunk_size))
                size = 0
            files[-1].append(table)
            size += table.nbytes
            placements.append(EpisodePlacement(ep, tasks[ep.task], start, *file_ids[-1]))
            start += table.num_rows

        written = []
        for (chunk, file), tables in zip(file_ids, files, strict=True):
            path = data_file(self.root, chunk, file)
            atomic_write_parquet(path, pa.concat_tables(tables).combine_chunks())
            written.append(path)
        all_frames = pa.concat_tables([t for tables in files for t in tables])
        episodes_path = episodes_file(self.root, 0, 0)
        atomic_write_parquet(episodes_path, episodes_table(placements))
        atomic_write_parquet(self.root / TASKS_PATH, tasks_table(list(tasks)))
        atomic_write_json(self.root / STATS_PATH, stats_to_json(self._global_stats(all_frames)))
        info = build_info(fps=self.fps, features=FEATURES, total_episodes=k, total_frames=start,
                          total_tasks=len(tasks), chunks_size=self.chunk_size,
                          data_files_size_in_mb=self.data_files_size_in_mb)
        atomic_write_json(self.root / INFO_PATH, info)
        self._remove_stale(set(written) | {episodes_path})
        rel = tuple(str(p.relative_to(self.root)) for p in written)
        return ConsolidationReport(k, start, len(tasks), pending, rel)

    @staticmethod
    def _global_stats(frames: pa.Table) -> dict[str, dict[str, np.ndarray]]:
        return {name: feature_stats(array_from_column(frames.column(name), spec), spec["dtype"])
                for name, spec in FEATURES.items()}

    def _remove_stale(self, keep: set[Path]) -> None:
        """Delete consolidated Parquet files the new info.json no longer refers to (after it is written)."""
        for folder in (self.root / "data", self.root / "meta" / "episodes"):
            for path in folder.glob("chunk-*/file-*.parquet"):
                if path not in keep:
                    path.unlink()

    def _remove_dead_temp_files(self) -> None:
        """Delete temp files left by killed processes (those whose pid no longer runs)."""
        for folder in (self.root / STAGING_DIR, self.root / "meta", self.root / "data"):
            if not folder.is_dir():
                continue
            for path in folder.rglob(f".*{TMP_MARK}*"):
                match = _TMP_PID.search(path.name)
                if match and not _pid_alive(int(match.group(1))):
                    path.unlink(missing_ok=True)


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
