"""``graspprim dataset import-csv``: the paper's tabular data groups into a LeRobot v3.0 dataset.

One CSV row is one data group {M, T, P, A} of Wu et al. with its label; a header names the columns
(case-insensitive, any order; ``#`` lines and blank lines are skipped):

============  ========  ==========================================================================================
column        needed    values
============  ========  ==========================================================================================
``M``         yes       1 fingertip, 2 palm, 3 wrapping (or the name)
``T``         yes       the 8 tactile switches: ``T`` as 8 characters of 0/1 (``T0`` first), or columns ``T0..T7``
``P``         yes       the 8 suction switches, the same way (1: the cup's vacuum passed -40 kPa)
``A``         yes       drive-motor angle in degrees, 0..180 (also ``A_deg``)
``L``         no        the drive servo's load reading in N·m (also ``L_Nm``)
``stop``      one of    the paper's label: 1 at the first moment stopping holds firmly and delicately (``label``)
``outcome``   the two   what stopping at this moment gives: 0 drop/slip, 1 hold, 2 crush (or the name)
``episode``   no        execution id: rows with the same id, consecutive, form one episode
``object``    no        object name (constant over an episode); ``category`` likewise
============  ========  ==========================================================================================

**Episodes.** With an ``episode`` column, each run of rows sharing an id is one execution (an id may not come
back after another one), and ``M`` must stay constant over an execution. Without it, an execution runs over
consecutive rows up to and including a row with ``stop = 1``, and also ends before a row whose ``M`` differs or
whose angle ``A`` fell back by more than 10 degrees (the hand opened again for a new grasp); rows after the
last such cut form a final execution, which may never have held.

**Labels.** Without ``outcome``, it is derived from ``stop``: 0 (drop) before an execution's stop row, 1 (hold)
from it on -- the stop label says nothing of crushing, so such a dataset has no crush. Without ``stop``, it is
1 at the first row of each execution whose outcome is hold. At most one ``stop = 1`` per execution.

**Frames.** Each row becomes one frame at a nominal ``fps`` (the paper logs a group when the state changes,
not at a fixed rate); ``A_bin`` = floor(A / 5 deg). Simulation's ``privileged.*`` ground truth is NaN
(not measured), as is ``observation.motor_load`` without an ``L`` column; the reader treats both as absent.

**Failure.** Every bad row is reported by its line number in the file and nothing is written; the
dataset is built in a temporary folder beside ``--out`` and renamed into place only once complete.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from graspprim.dataset.csv_rows import CsvImportError, ParsedEpisode, parse_csv
from graspprim.dataset.schema import (
    EPISODE_FEATURES,
    MOTOR_LOAD_FEATURE,
    OUTCOME_HOLD,
    PRIMITIVE_BY_M,
    EpisodeRecord,
    angle_bins,
)

# CsvImportError, ParsedEpisode and parse_csv (the parsing, in graspprim.dataset.csv_rows) are re-exported here.
__all__ = ["CsvImportConfig", "CsvImportError", "CsvImportResult", "ParsedEpisode", "episode_record", "import_csv",
           "parse_csv"]


@dataclass(frozen=True)
class CsvImportConfig:
    """Options of an import.

    Attributes:
        fps: Nominal frame rate of the written dataset (Hz); one row is one frame.
        default_object: Object name of executions without an ``object`` column (default: the CSV's file stem).
        default_category: Category of executions without a ``category`` column.
    """

    fps: int = 100
    default_object: str | None = None
    default_category: str = "unknown"


@dataclass(frozen=True)
class CsvImportResult:
    """What :func:`import_csv` wrote: the dataset folder, its executions and groups, and the notes."""

    out: Path
    episodes: int
    rows: int
    notes: tuple[str, ...]


def _labels(ep: ParsedEpisode, present: dict[str, bool]) -> tuple[np.ndarray, np.ndarray]:
    n = len(ep.lines)
    stop = np.asarray(ep.stop, dtype=np.int64)
    outcome = np.asarray(ep.outcome, dtype=np.int64)
    if not present["outcome"]:
        at = np.flatnonzero(stop == 1)
        outcome = np.where(np.arange(n) >= (at[0] if at.size else n), OUTCOME_HOLD, 0).astype(np.int64)
    if not present["stop"]:
        stop = np.zeros(n, np.int64)
        holds = np.flatnonzero(outcome == OUTCOME_HOLD)
        if holds.size:
            stop[holds[0]] = 1
    return stop, outcome


def episode_record(index: int, ep: ParsedEpisode, present: dict[str, bool], source: str,
                   config: CsvImportConfig) -> EpisodeRecord:
    """The :class:`EpisodeRecord` of one parsed execution (privileged ground truth NaN, see the module doc)."""
    n = len(ep.lines)
    a_deg = np.asarray(ep.a_deg, dtype=np.float32)
    state = np.column_stack([np.asarray(ep.m, np.float32), np.asarray(ep.bits, np.float32), a_deg])
    stop, outcome = _labels(ep, present)
    frames: dict[str, np.ndarray] = {
        "observation.state": state,
        "observation.angle_bin": angle_bins(a_deg)[:, None],
        "label.stop": stop[:, None],
        "label.outcome": outcome[:, None],
    }
    for name, spec in EPISODE_FEATURES.items():
        if name.startswith("privileged."):
            frames[name] = np.full((n, spec["shape"][0]), np.nan, dtype=np.float32)
    frames[MOTOR_LOAD_FEATURE] = np.asarray(ep.load_nm, dtype=np.float32)[:, None]
    primitive = PRIMITIVE_BY_M[ep.m[0]]
    obj = ep.obj or config.default_object or Path(source).stem
    meta: dict[str, Any] = {
        "object": obj, "category": ep.category or config.default_category, "primitive": primitive, "seed": -1,
        "draw": {}, "source": {"csv": Path(source).name, "episode": ep.key, "lines": [ep.lines[0], ep.lines[-1]]},
    }
    return EpisodeRecord(index, f"grasp {obj} with {primitive}", frames, meta)


def import_csv(path: Path, out: Path, config: CsvImportConfig | None = None) -> CsvImportResult:
    """Convert a CSV of data groups into a LeRobot v3.0 dataset at ``out`` (see the module docstring).

    Args:
        path: The CSV file.
        out: Dataset folder to create; it must not exist (or be an empty folder).
        config: Frame rate and defaults for the object and category.

    Returns:
        What was written.

    Raises:
        CsvImportError: bad rows (all of them, by line number) or an ``out`` that already holds files; nothing
            is written.
    """
    from graspprim.dataset.writer import DatasetWriter  # pyarrow and the writer only once the CSV is good

    config = config or CsvImportConfig()
    path, out = Path(path), Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise CsvImportError(path, [(0, f"--out {out} already exists and is not an empty folder; choose another")])
    episodes, present = parse_csv(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.importing-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        writer = DatasetWriter(tmp, fps=config.fps, repo_id=f"graspprim/{out.name}")
        for i, ep in enumerate(episodes):
            writer.add_episode(episode_record(i, ep, present, str(path), config))
        writer.consolidate()
        if out.exists():
            out.rmdir()
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return CsvImportResult(out=out, episodes=len(episodes), rows=sum(len(e.lines) for e in episodes),
                           notes=tuple(_notes(episodes, present)))


def _first(values: list[int], value: int) -> int | None:
    return values.index(value) if value in values else None


def _notes(episodes: list[ParsedEpisode], present: dict[str, bool]) -> list[str]:
    notes = []
    if not present["outcome"]:
        notes.append("no outcome column: outcome derived from stop (drop before the stop row, hold from it on; "
                     "no crush)")
    if not present["stop"]:
        notes.append("no stop column: stop = the first hold row of each execution")
    if not present["l"]:
        notes.append("no L column: the dataset lacks the motor load")
    if present["stop"] and present["outcome"]:
        disagree = [ep.key for ep in episodes if _first(ep.stop, 1) != _first(ep.outcome, OUTCOME_HOLD)]
        if disagree:
            notes.append(f"{len(disagree)} execution(s) whose stop = 1 row is not their first hold row (e.g. "
                         f"{disagree[0]!r}): the groups, and so training, take stop from the first hold")
    if not present["episode"]:
        notes.append(f"no episode column: {len(episodes)} executions cut after stop = 1 rows, M changes and "
                     "reopenings")
    if not present["object"]:
        notes.append("no object column: every execution is one object (leave-objects-out needs two or more)")
    return notes
