"""``graspprim dataset info`` through typer's CliRunner."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from graspprim.dataset import groups_view, load_frames
from graspprim.dataset.cli import app
from graspprim.dataset.synthetic import write_synthetic_dataset


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return write_synthetic_dataset(tmp_path_factory.mktemp("cli"), 6, n_frames=80)


def test_info_json_counts(root):
    result = CliRunner().invoke(app, ["info", str(root), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    frames = load_frames(root)
    assert (summary["episodes"], summary["frames"], summary["groups"]) == (6, 480, len(groups_view(frames)))
    assert summary["positives"]["frames"] == int(frames["stop"].sum())
    assert set(summary["outcomes_by_primitive"]) == {"fingertip", "palm", "wrapping"}
    assert summary["outcomes_by_category"]["cup"]["episodes"] == 2
    per_prim = summary["outcomes_by_primitive"]
    assert sum(sum(v for k, v in row.items() if k != "episodes") for row in per_prim.values()) == summary["groups"]


def test_info_table(root):
    result = CliRunner().invoke(app, ["info", str(root)])
    assert result.exit_code == 0, result.output
    assert "episodes 6" in result.output and "positives (stop = 1)" in result.output
    assert "wrapping" in result.output and "stationery" in result.output


def test_info_on_a_bad_folder_names_the_file(tmp_path):
    result = CliRunner().invoke(app, ["info", str(tmp_path)])
    assert result.exit_code == 2
    assert "meta/info.json" in result.output


def test_help():
    result = CliRunner().invoke(app, ["info", "--help"])
    assert result.exit_code == 0 and "--json" in result.output
