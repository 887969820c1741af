"""``graspprim select``: rank top-down grasps on the object in a point-cloud file.

Examples:
    graspprim select --cloud scene.ply                 # table of the 5 best candidates
    graspprim select --cloud object.pcd --json --top 0 # every candidate as JSON (SI units)
    graspprim select --cloud scene.npy --plot-dir out  # also write the width-profile figures

The JSON is ``{"candidates": [{position, approach, width, thickness, smoothness, curvature,
relative_position, score, primitive}, ...]}``, best first.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

from graspprim.features.errors import FeaturesError


def select(
    cloud: Path = typer.Option(..., "--cloud", help="PLY/PCD/XYZ (open3d) or .npy point cloud, metres, z up."),
    json_out: bool = typer.Option(False, "--json", help="Print the candidates as JSON instead of a table."),
    top: int = typer.Option(5, "--top", min=0, help="How many candidates to print (0 = all)."),
    plot_dir: Path | None = typer.Option(None, "--plot-dir", help="Write the width-profile figures here."),
) -> None:
    """Rank grasp positions on a point cloud (paper 004, Sec. IV): width, s, c, h, score and primitive."""
    from graspprim.features.cloud_io import load_cloud
    from graspprim.features.selection import select_grasps

    try:
        result = select_grasps(load_cloud(cloud))
    except FeaturesError as exc:
        typer.secho(f"error: {exc}", fg=typer.colors.RED, err=True)
        raise typer.Exit(code=2) from exc
    shown = result.candidates if top == 0 else result.candidates[:top]
    if json_out:
        typer.echo(json.dumps({"candidates": [c.to_json_dict() for c in shown]}, indent=2))
    else:
        _print_table(shown, len(result.candidates), result.n_dropped)
    if plot_dir is not None:
        from graspprim.features.plots import plot_width_profile

        for k in (0, 1):
            path = plot_width_profile(result, k, Path(plot_dir) / f"{cloud.stem}_profile_axis{k}.png", cloud.name)
            typer.echo(f"wrote {path}", err=json_out)


def _print_table(candidates: list, n_total: int, n_dropped: int) -> None:
    """Rich table of candidates (mm and degrees for reading; the JSON stays SI)."""
    import math

    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{n_total} grasp candidates ({n_dropped} too wide for the hand dropped)")
    for name in ("#", "position (mm)", "yaw (deg)", "width (mm)", "thickness (mm)", "s", "c", "h", "score",
                 "primitive"):  # fmt: skip
        table.add_column(name, justify="right" if name not in ("primitive", "position (mm)") else "left")
    for i, c in enumerate(candidates):
        position = ", ".join(f"{1000 * v:.1f}" for v in c.position)
        table.add_row(
            str(i + 1), position, f"{math.degrees(c.yaw):.1f}", f"{1000 * c.width:.1f}", f"{1000 * c.thickness:.1f}",
            f"{c.smoothness:.2f}", f"{c.curvature:.2f}", f"{c.relative_position:.2f}", f"{c.score:.3f}", c.primitive,
        )  # fmt: skip
    Console(width=140).print(table)
