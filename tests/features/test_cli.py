"""``graspprim select`` (wrapped in a local Typer app) and the Fig. 4/5 reproductions."""

from __future__ import annotations

import json

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from graspprim.features import synthetic as syn
from graspprim.features.cli import select
from graspprim.features.cloud_io import save_cloud
from graspprim.features.plots import paper_figures
from graspprim.features.selection import JSON_KEYS

app = typer.Typer()
app.command()(select)
runner = CliRunner()


@pytest.fixture(scope="module")
def pen_ply(tmp_path_factory) -> str:
    """A pen lying on a table, as a PLY file."""
    points, normals = syn.lying_cylinder_surface(0.005, 0.14, 20000, np.random.default_rng(1))
    scene = syn.with_table(points[syn.visible_from(points, normals, np.array([0.2, -0.4, 0.6]))], 20000,
                           np.random.default_rng(2))  # fmt: skip
    return str(save_cloud(tmp_path_factory.mktemp("cli") / "pen.ply", scene))


def test_select_json(pen_ply: str) -> None:
    """--json prints {"candidates": [...]} with exactly the documented keys, SI units, best first."""
    result = runner.invoke(app, ["--cloud", pen_ply, "--json", "--top", "0"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert list(out) == ["candidates"] and out["candidates"]
    for candidate in out["candidates"]:
        assert tuple(candidate) == JSON_KEYS
    scores = [c["score"] for c in out["candidates"]]
    assert scores == sorted(scores, reverse=True)
    assert any(c["primitive"] == "fingertip" and abs(c["width"] - 0.01) < 0.003 for c in out["candidates"])


def test_select_table_and_top(pen_ply: str) -> None:
    """The default output is a table of the --top best candidates."""
    result = runner.invoke(app, ["--cloud", pen_ply, "--top", "2"])
    assert result.exit_code == 0, result.output
    assert "grasp candidates" in result.output and "primitive" in result.output
    rows = [line for line in result.output.splitlines() if line.startswith("│")]
    assert [row.split("│")[1].strip() for row in rows] == ["1", "2"]


def test_select_plot_dir(pen_ply: str, tmp_path) -> None:
    """--plot-dir writes one width-profile figure per closing axis."""
    result = runner.invoke(app, ["--cloud", pen_ply, "--json", "--plot-dir", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["pen_profile_axis0.png", "pen_profile_axis1.png"]


def test_select_errors_are_clean(tmp_path) -> None:
    """A missing file or a too-small cloud: one error line, exit code 2, no traceback."""
    result = runner.invoke(app, ["--cloud", str(tmp_path / "missing.ply")])
    assert result.exit_code == 2 and "not found" in result.output
    small = save_cloud(tmp_path / "small.npy", np.zeros((10, 3)))
    result = runner.invoke(app, ["--cloud", str(small)])
    assert result.exit_code == 2 and "fewer than the minimum of 50" in result.output
    assert "Traceback" not in result.output


def test_paper_figures(tmp_path) -> None:
    """Figs. 4 and 5 are written: a smooth box and a stepped ladder."""
    paths = paper_figures(tmp_path)
    assert [p.name for p in paths] == ["fig4_box.png", "fig5_ladder.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
