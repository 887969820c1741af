"""``graspprim dataset``: inspect a dataset on disk, or import the paper's tabular data groups.

Examples::

    graspprim dataset info out/ds            # a table: episodes, frames, groups, positives, outcomes, notes
    graspprim dataset info out/ds --json     # the same numbers as JSON
    graspprim dataset import-csv hand.csv --out out/hand    # CSV rows {M, T, P, A[, L], label} -> LeRobot v3.0
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from graspprim.dataset.errors import DatasetError
from graspprim.dataset.schema import OUTCOME_NAMES

PAPER_GROUPS, PAPER_POSITIVES = 3132, 592  # paper 004, Table III

__all__ = ["app", "import_csv_command", "info", "print_summary", "summarize"]

app = typer.Typer(help="Inspect datasets (LeRobot v3.0 layout) and import CSV data groups.", no_args_is_help=True,
                  add_completion=False, pretty_exceptions_enable=False)


@app.callback()
def _group() -> None:
    """Inspect datasets (LeRobot v3.0 layout) and import CSV data groups."""


def _outcomes(groups, by: str) -> dict[str, dict[str, int]]:
    out: dict[str, dict[str, int]] = {}
    for key, part in groups.groupby(by, sort=True):
        counts = part["outcome"].value_counts()
        row = {OUTCOME_NAMES[o]: int(counts.get(o, 0)) for o in sorted(OUTCOME_NAMES)}
        row["episodes"] = int(part["episode_index"].nunique())
        out[str(key)] = row
    return out


def summarize(root: Path) -> dict[str, Any]:
    """The numbers ``dataset info`` prints.

    Args:
        root: Dataset folder.

    Returns:
        ``episodes, frames, groups`` (paper-style, see :func:`~graspprim.dataset.groups.groups_view`),
        ``positives`` (``stop = 1`` groups and frames, with their shares), ``episodes_with_hold``, group
        outcome counts per primitive and per object category, ``schema_version`` (graspprim schema that wrote
        it, ``None`` for another writer), ``has_motor_load`` and ``notes`` (derived, absent and ignored
        features: see :mod:`graspprim.dataset.contract`).

    Raises:
        DatasetFormatError: if the dataset is missing or off-schema.
    """
    from graspprim.dataset.groups import groups_view  # pandas: only when a dataset is read
    from graspprim.dataset.reader import read_dataset

    view = read_dataset(root)
    info, frames = view.info, view.frames
    groups = groups_view(frames)
    pos_frames, pos_groups = int(frames["stop"].sum()), int(groups["stop"].sum())
    return {
        "root": str(root),
        "fps": int(info["fps"]),
        "episodes": int(info["total_episodes"]),
        "frames": len(frames),
        "groups": len(groups),
        "positives": {
            "groups": pos_groups,
            "group_share": pos_groups / len(groups) if len(groups) else 0.0,
            "frames": pos_frames,
            "frame_share": pos_frames / len(frames) if len(frames) else 0.0,
        },
        "episodes_with_hold": int(groups.groupby("episode_index")["stop"].max().sum()),
        "outcomes_by_primitive": _outcomes(groups, "primitive"),
        "outcomes_by_category": _outcomes(groups, "category"),
        "schema_version": view.plan.schema_version,
        "has_motor_load": view.has_load,
        "notes": list(view.notes),
    }


def _table(title: str, rows: dict[str, dict[str, int]], first: str) -> Table:
    table = Table(title=title)
    table.add_column(first)
    names = ["episodes", *(OUTCOME_NAMES[o] for o in sorted(OUTCOME_NAMES))]
    for name in names:
        table.add_column(name, justify="right")
    for key, row in rows.items():
        table.add_row(key, *(str(row[n]) for n in names))
    return table


@app.command()
def info(
    directory: Path = typer.Argument(..., help="Dataset folder (holds meta/info.json)."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of tables."),
) -> None:
    """Episodes, frames, paper-style groups, positives (stop = 1) and outcomes per primitive and category.

    Reads any LeRobot v3.0 dataset whose observation.state names M, T0..T7, P0..P7, A_deg (any writer); the
    notes say what was computed (the angle bin), what the dataset lacks (motor load, privileged ground truth)
    and which of its features graspprim ignores (cameras, actions).
    """
    try:
        summary = summarize(directory)
    except DatasetError as exc:
        typer.secho(f"error: {exc}", fg=typer.colors.RED, err=True)
        raise typer.Exit(2) from exc
    if as_json:
        typer.echo(json.dumps(summary, indent=2, sort_keys=True))
        return
    print_summary(summary)


def print_summary(summary: dict[str, Any]) -> None:
    """Print a :func:`summarize` result as text and tables, with the paper's positive share beside ours."""
    console = Console()
    pos = summary["positives"]
    console.print(f"[bold]{summary['root']}[/bold]  ({summary['fps']} Hz)")
    console.print(f"episodes {summary['episodes']}   frames {summary['frames']}   groups {summary['groups']}   "
                  f"executions reaching a hold {summary['episodes_with_hold']}")
    console.print(f"positives (stop = 1): {pos['groups']} groups ({pos['group_share']:.1%}; paper "
                  f"{PAPER_POSITIVES}/{PAPER_GROUPS} = {PAPER_POSITIVES / PAPER_GROUPS:.1%}), "
                  f"{pos['frames']} frames ({pos['frame_share']:.2%})")
    for note in summary.get("notes", []):
        console.print(f"note: {note}", soft_wrap=True)
    console.print(_table("group outcomes per primitive", summary["outcomes_by_primitive"], "primitive"))
    console.print(_table("group outcomes per object category", summary["outcomes_by_category"], "category"))


@app.command("import-csv")
def import_csv_command(
    file: Path = typer.Argument(..., help="CSV with a header: M, T (8 chars of 0/1) or T0..T7, P or P0..P7, A "
                                         "(degrees), optional L (N·m), stop and/or outcome, optional episode, "
                                         "object, category."),
    out: Path = typer.Option(..., "--out", help="Dataset folder to create (must not exist, or be empty)."),
    fps: int = typer.Option(100, "--fps", min=1, help="Nominal frame rate written (one CSV row = one frame)."),
    default_object: str = typer.Option(None, "--object", help="Object of rows without an object column "
                                       "(default: the file's stem)."),
    default_category: str = typer.Option("unknown", "--category", help="Category of rows without a category "
                                         "column."),
) -> None:
    """Import the paper's tabular data groups (one row per group) into a LeRobot v3.0 dataset.

    Rows with the same `episode` value form one execution; without that column an execution runs up to and
    including a row with stop = 1, or until M changes or A falls back by more than 10 degrees. Every bad row is
    reported by its line number and nothing is written (the dataset is built beside --out and renamed into place
    at the end).
    """
    from graspprim.dataset.import_csv import CsvImportConfig, import_csv

    config = CsvImportConfig(fps=fps, default_object=default_object, default_category=default_category)
    try:
        result = import_csv(file, out, config)
    except DatasetError as exc:
        typer.secho(f"error: {exc}", fg=typer.colors.RED, err=True)
        raise typer.Exit(2) from exc
    typer.echo(f"wrote {result.out}: {result.episodes} execution(s), {result.rows} data groups")
    for note in result.notes:
        typer.echo(f"note: {note}")
