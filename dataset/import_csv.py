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

import csv
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from graspprim.dataset.errors import DatasetError
from graspprim.dataset.schema import (
    EPISODE_FEATURES,
    MOTOR_LOAD_FEATURE,
    OUTCOME_HOLD,
    OUTCOME_NAMES,
    PRIMITIVE_BY_M,
    EpisodeRecord,
    angle_bins,
)

__all__ = ["CsvImportConfig", "CsvImportError", "CsvImportResult", "import_csv", "parse_csv"]

MAX_REPORTED = 20
REOPEN_DEG = 10.0  # without an episode column, an angle falling back by more than this starts a new execution
_ALIASES = {"a_deg": "a", "l_nm": "l", "label": "stop"}
_M_BY_NAME = {name: m for m, name in PRIMITIVE_BY_M.items()}
_OUTCOME_BY_NAME = {name: o for o, name in OUTCOME_NAMES.items()}


class CsvImportError(DatasetError):
    """A CSV that cannot become a dataset. ``errors`` holds ``(line, message)`` for every bad row found."""

    def __init__(self, path: Path, errors: list[tuple[int, str]]) -> None:
        self.path = Path(path)
        self.errors = list(errors)
        shown = [f"  line {line}: {msg}" if line else f"  {msg}" for line, msg in self.errors[:MAX_REPORTED]]
        more = len(self.errors) - MAX_REPORTED
        tail = [f"  ... and {more} more"] if more > 0 else []
        super().__init__("\n".join([f"{self.path}: {len(self.errors)} problem(s), nothing written:", *shown, *tail]))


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


@dataclass
class ParsedEpisode:
    """One execution read from the CSV: its rows' values and the lines they came from."""

    key: str
    lines: list[int] = field(default_factory=list)
    m: list[int] = field(default_factory=list)
    bits: list[list[int]] = field(default_factory=list)  # 16 per row: T0..T7, P0..P7
    a_deg: list[float] = field(default_factory=list)
    load_nm: list[float] = field(default_factory=list)
    stop: list[int] = field(default_factory=list)
    outcome: list[int] = field(default_factory=list)
    obj: str | None = None
    category: str | None = None


@dataclass(frozen=True)
class CsvImportResult:
    """What :func:`import_csv` wrote: the dataset folder, its executions and groups, and the notes."""

    out: Path
    episodes: int
    rows: int
    notes: tuple[str, ...]


def _bits(row: dict[str, str], prefix: str) -> list[int]:
    if prefix in row:
        text = row[prefix].replace(" ", "")
        if len(text) != 8 or set(text) - {"0", "1"}:
            raise ValueError(f"{prefix.upper()} must be 8 characters of 0/1 ({prefix.upper()}0 first), got "
                             f"{row[prefix]!r} (quote it so a spreadsheet keeps leading zeros)")
        return [int(c) for c in text]
    out = []
    for i in range(8):
        value = row[f"{prefix}{i}"].strip()
        if value not in ("0", "1", "0.0", "1.0"):
            raise ValueError(f"{prefix.upper()}{i} must be 0 or 1, got {value!r}")
        out.append(int(float(value)))
    return out


def _code(text: str, by_name: dict[str, int], allowed: tuple[int, ...], what: str) -> int:
    value = text.strip().lower()
    if value in by_name:
        return by_name[value]
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if number not in allowed:
        names = f" or {sorted(by_name)}" if by_name else ""
        raise ValueError(f"{what} must be one of {list(allowed)}{names}, got {text!r}")
    return int(number)


def _angle(text: str, what: str, low: float | None, high: float | None) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} must be a number, got {text!r}") from None
    if not np.isfinite(value) or (low is not None and value < low) or (high is not None and value > high):
        span = f" in [{low:g}, {high:g}]" if low is not None and high is not None else " finite"
        raise ValueError(f"{what} must be{span}, got {text!r}")
    return value


def _header(names: list[str], line: int) -> tuple[dict[str, int], list[tuple[int, str]]]:
    cols = {}
    for i, name in enumerate(names):
        key = name.strip().lower()
        cols[_ALIASES.get(key, key)] = i
    problems = []
    for need, alternatives in (("m", None), ("t", [f"t{i}" for i in range(8)]), ("p", [f"p{i}" for i in range(8)]),
                               ("a", None)):
        if need not in cols and not (alternatives and all(a in cols for a in alternatives)):
            hint = f" (or {need.upper()}0..{need.upper()}7)" if alternatives else ""
            problems.append((line, f"missing column {need.upper()}{hint}; the header is {names}"))
    if "stop" not in cols and "outcome" not in cols:
        problems.append((line, f"missing the label: a column stop (or label) and/or outcome; the header is {names}"))
    if "episode" not in cols and "stop" not in cols and not problems:
        problems.append((line, "without an episode column the executions are cut at stop = 1 rows: add a stop or an "
                            "episode column"))
    return cols, problems


def parse_csv(path: Path) -> tuple[list[ParsedEpisode], dict[str, bool]]:
    """Read and check every row; the executions in file order and which optional columns were present.

    Raises:
        CsvImportError: listing every bad row by its line number in the file (a bad header by its own).
    """
    path = Path(path)
    try:
        handle = path.open(newline="", encoding="utf-8-sig")
    except OSError as exc:
        raise CsvImportError(path, [(0, f"cannot open ({exc})")]) from exc
    with handle:
        rows = ((n, next(csv.reader([text]))) for n, text in enumerate(handle, start=1)
                if text.strip() and not text.lstrip().startswith("#"))
        try:
            header_line, header = next(rows)
        except StopIteration:
            raise CsvImportError(path, [(1, "empty file: expected a header and one row per data group")]) from None
        cols, errors = _header(header, header_line)
        if errors:
            raise CsvImportError(path, errors)
        present = {k: k in cols for k in ("l", "stop", "outcome", "episode", "object", "category")}
        episodes: list[ParsedEpisode] = []
        seen: set[str] = set()
        for line, values in rows:
            if len(values) != len(header):
                errors.append((line, f"{len(values)} fields, the header has {len(header)}"))
                continue
            row = {name: values[i].strip() for name, i in cols.items()}
            try:
                _add_row(episodes, seen, row, present, line)
            except ValueError as exc:
                errors.append((line, str(exc)))
    if not episodes and not errors:
        errors.append((header_line, "no data rows after the header"))
    if errors:
        raise CsvImportError(path, errors)
    return episodes, present


def _add_row(episodes: list[ParsedEpisode], seen: set[str], row: dict[str, str], present: dict[str, bool],
             line: int) -> None:
    m = _code(row["m"], _M_BY_NAME, (1, 2, 3), "M")
    bits = _bits(row, "t") + _bits(row, "p")
    a = _angle(row["a"], "A (degrees)", 0.0, 180.0)
    load = _angle(row["l"], "L (N·m)", None, None) if present["l"] else float("nan")
    stop = _code(row["stop"], {}, (0, 1), "stop") if present["stop"] else None
    outcome = _code(row["outcome"], _OUTCOME_BY_NAME, (0, 1, 2), "outcome") if present["outcome"] else None
    if present["episode"]:
        key = row["episode"]
        if not key:
            raise ValueError("episode is empty")
        if not episodes or episodes[-1].key != key:
            if key in seen:
                raise ValueError(f"episode {key!r} comes back after other rows; an execution's rows must be "
                                 "consecutive")
            seen.add(key)
            episodes.append(ParsedEpisode(key))
    elif not episodes or _starts_execution(episodes[-1], m, a):
        episodes.append(ParsedEpisode(str(len(episodes))))
    ep = episodes[-1]
    if ep.m and m != ep.m[0]:
        raise ValueError(f"M changes from {ep.m[0]} to {m} within execution {ep.key!r} (first row on line "
                         f"{ep.lines[0]}); separate executions with an episode column")
    if stop == 1 and 1 in ep.stop:
        raise ValueError(f"second stop = 1 in execution {ep.key!r} (the first on line "
                         f"{ep.lines[ep.stop.index(1)]}); the paper labels at most one per execution")
    for attr, name in (("obj", "object"), ("category", "category")):
        if present[name]:
            value = row[name]
            if not value:
                raise ValueError(f"{name} is empty")
            if getattr(ep, attr) is None:
                setattr(ep, attr, value)
            elif getattr(ep, attr) != value:
                raise ValueError(f"{name} changes from {getattr(ep, attr)!r} to {value!r} within execution "
                                 f"{ep.key!r}")
    ep.lines.append(line)
    ep.m.append(m)
    ep.bits.append(bits)
    ep.a_deg.append(a)
    ep.load_nm.append(load)
    ep.stop.append(-1 if stop is None else stop)
    ep.outcome.append(-1 if outcome is None else outcome)


def _starts_execution(previous: ParsedEpisode, m: int, a_deg: float) -> bool:
    """Without an episode column: a row after a stop = 1 row, with another M, or whose angle fell back by more than
    :data:`REOPEN_DEG` (the hand opened again) starts a new execution."""
    return previous.stop[-1] == 1 or previous.m[-1] != m or a_deg < previous.a_deg[-1] - REOPEN_DEG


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


def _notes(episodes: list[ParsedEpisode], present: dict[str, bool]) -> list[str]:
    notes = []
    if not present["outcome"]:
        notes.append("no outcome column: outcome derived from stop (drop before the stop row, hold from it on; "
                     "no crush)")
    if not present["stop"]:
        notes.append("no stop column: stop = the first hold row of each execution")
    if not present["l"]:
        notes.append("no L column: the dataset lacks the motor load")
    if not present["episode"]:
        notes.append(f"no episode column: {len(episodes)} executions cut after each stop = 1 row")
    if not present["object"]:
        notes.append("no object column: every execution is one object (leave-objects-out needs two or more)")
    return notes
