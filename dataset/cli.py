"""``graspprim dataset``: inspect a dataset on disk.

Examples::

    graspprim dataset info out/ds            # a table: episodes, frames, groups, positives, outcomes
    graspprim dataset info out/ds --json     # the same numbers as JSON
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

__all__ = ["app", "info", "print_summary", "summarize"]

app = typer.Typer(help="Inspect graspprim datasets (LeRobot v3.0 layout).", no_args_is_help=True,
                  add_completion=False, pretty_exceptions_enable=False)


@app.callback()
def _group() -> None:
    """Inspect graspprim datasets (LeRobot v3.0 layout)."""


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
        ``positives`` (``stop = 1`` groups and frames, with their shares), ``episodes_with_hold``, and group
        outcome counts per primitive and per object category.

    Raises:
        DatasetFormatError: if the dataset is missing or off-schema.
    """
    from graspprim.dataset.groups import groups_view  # pandas: only when a dataset is read
    from graspprim.dataset.reader import load_frames, read_info

    info = read_info(root)
    frames = load_frames(root)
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
    """Episodes, frames, paper-style groups, positives (stop = 1) and outcomes per primitive and category."""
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
    console.print(_table("group outcomes per primitive", summary["outcomes_by_primitive"], "primitive"))
    console.print(_table("group outcomes per object category", summary["outcomes_by_category"], "category"))
