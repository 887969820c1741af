"""Rows of the paper's tabular data groups, read and checked: one :class:`ParsedEpisode` per execution.

The CSV format and how rows form executions are documented in :mod:`graspprim.dataset.import_csv`; this module
only parses. Each row is checked on its own and against its execution (``M`` constant, at most one
``stop = 1``, ids consecutive), and every problem is kept with its line number in the file, so one run reports
all of them.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from graspprim.dataset.errors import DatasetError
from graspprim.dataset.schema import OUTCOME_NAMES, PRIMITIVE_BY_M

__all__ = ["MAX_REPORTED", "REOPEN_DEG", "CsvImportError", "ParsedEpisode", "parse_csv"]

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
