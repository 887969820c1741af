"""``graspprim dataset import-csv``: the paper's tabular data groups into a dataset that reads, trains and reports."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from graspprim.dataset import groups_view, load_episodes, load_frames
from graspprim.dataset.cli import app
from graspprim.dataset.import_csv import CsvImportConfig, CsvImportError, ParsedEpisode, episode_record, import_csv
from graspprim.dataset.reader import read_dataset
from graspprim.dataset.schema import OUTCOME_NAMES, PRIMITIVE_BY_M, STATE_NAMES
from graspprim.dataset.synthetic import synthetic_episode, write_synthetic_dataset

N_EPISODES = 14


@pytest.fixture(scope="module")
def groups(tmp_path_factory) -> pd.DataFrame:
    """Paper-style groups of synthetic executions, with the servo load: the rows a real hand's log would hold."""
    return groups_view(load_frames(write_synthetic_dataset(tmp_path_factory.mktemp("src"), N_EPISODES, 80)))


def _write_csv(path: Path, groups: pd.DataFrame, *, episode=True, outcome=True, load=True, names=True) -> Path:
    """One row per group: M by name, T as an 8-character string, P as eight columns."""
    header = ["episode", "object", "category"] if episode else []
    header += ["M", "T", *(f"P{i}" for i in range(8)), "A_deg", *(["L"] if load else []), "stop",
               *(["outcome"] if outcome else [])]
    with path.open("w", newline="") as handle:
        out = csv.writer(handle)
        handle.write("# exported from the hand's logger\n")
        out.writerow(header)
        for g in groups.itertuples(index=False):
            row = [f"run-{g.episode_index}", g.object, g.category] if episode else []
            row += [PRIMITIVE_BY_M[g.M] if names else g.M, "".join(str(getattr(g, f"T{i}")) for i in range(8)),
                    *(getattr(g, f"P{i}") for i in range(8)), repr(float(g.A_deg))]
            row += [repr(float(g.L_Nm))] if load else []
            row += [g.stop, OUTCOME_NAMES[g.outcome] if names else g.outcome] if outcome else [g.stop]
            out.writerow(row)
    return path


def test_import_keeps_every_group_and_label(groups, tmp_path):
    result = import_csv(_write_csv(tmp_path / "hand.csv", groups), tmp_path / "ds")
    assert (result.episodes, result.rows) == (N_EPISODES, len(groups))
    assert not any("not their first hold" in n for n in result.notes)  # groups_view's stop is the first hold
    frames = load_frames(tmp_path / "ds")
    np.testing.assert_array_equal(frames[STATE_NAMES[:-1]].to_numpy(), groups[STATE_NAMES[:-1]].to_numpy())
    np.testing.assert_array_equal(frames["A_deg"].to_numpy(), groups["A_deg"].to_numpy())
    np.testing.assert_array_equal(frames["L_Nm"].to_numpy(), groups["L_Nm"].to_numpy())
    for column in ("A_bin", "outcome", "stop", "object", "category", "primitive"):
        assert list(frames[column]) == list(groups[column]), column
    assert list(frames["episode_index"]) == list(groups["episode_index"])
    # One row is one group, so the imported dataset's groups are the CSV's rows with the same labels.
    again = groups_view(frames)
    assert len(again) == len(groups) and list(again["stop"]) == list(groups["stop"])
    episodes = load_episodes(tmp_path / "ds")
    assert episodes.loc[3, "task"] == f"grasp {groups.loc[groups.episode_index == 3, 'object'].iloc[0]} with " \
                                      f"{groups.loc[groups.episode_index == 3, 'primitive'].iloc[0]}"
    assert not any(c.startswith("priv_") for c in frames.columns)  # NaN (not measured) -> absent


def test_without_episode_and_outcome_columns(groups, tmp_path):
    """Executions are cut after each stop = 1 row and where M changes (the synthetic primitives alternate, and some
    executions never hold); outcome is drop before the stop row and hold from it on."""
    result = import_csv(_write_csv(tmp_path / "plain.csv", groups, episode=False, outcome=False, load=False,
                                   names=False), tmp_path / "ds")
    frames = load_frames(tmp_path / "ds")
    m, stop = groups["M"].to_numpy(), groups["stop"].to_numpy()
    starts = np.flatnonzero(np.concatenate([[True], (stop[:-1] == 1) | (m[1:] != m[:-1])]))
    assert result.episodes == len(starts) and len(starts) > groups["stop"].sum()
    assert list(frames.groupby("episode_index").size()) == list(np.diff(np.append(starts, len(groups))))
    assert set(frames["object"]) == {"plain"} and "L_Nm" not in frames.columns
    for _, ep in frames.groupby("episode_index"):
        stop = ep["stop"].to_numpy()
        assert stop.sum() <= 1
        at = np.flatnonzero(stop)[0] if stop.any() else len(stop)
        assert list(ep["outcome"]) == [0] * at + [1] * (len(stop) - at)
    assert any("lacks the motor load" in n for n in read_dataset(tmp_path / "ds").notes)
    assert any("no outcome column" in n for n in result.notes)


BAD = """M,T,P,A,stop,episode
2,00000000,00000000,10,0,a
2,0000001,00000000,20,0,a
4,00000000,00000000,20,0,a
2,00000000,000000x0,20,0,a
2,00000000,00000000,181,0,a
2,00000000,00000000,30,1,a
2,00000000,00000000,35,1,a
3,00000000,00000000,35,0,a
1,00000000,00000000,5,0,b
1,00000000,00000000,5,0,a
1,00000000,00000000
"""


def test_bad_rows_are_reported_by_line_and_nothing_is_written(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(BAD)
    with pytest.raises(CsvImportError) as err:
        import_csv(path, tmp_path / "ds")
    lines = dict(err.value.errors)
    assert sorted(lines) == [3, 4, 5, 6, 8, 9, 11, 12]
    assert "T must be 8 characters" in lines[3] and "M must be one of [1, 2, 3]" in lines[4]
    assert "P must be 8 characters" in lines[5] and "A (degrees) must be in [0, 180], got '181'" in lines[6]
    assert "second stop = 1 in execution 'a' (the first on line 7)" in lines[8]
    assert "M changes from 2 to 3" in lines[9] and "comes back" in lines[11] and "3 fields" in lines[12]
    assert list(tmp_path.iterdir()) == [path]  # no dataset, no temporary folder


def test_a_stop_label_other_than_the_first_hold_is_noted(tmp_path):
    path = tmp_path / "late.csv"
    path.write_text("episode,M,T,P,A,stop,outcome\n"
                    "a,1,00000000,00000000,10,0,0\na,1,10000000,00000000,20,0,1\na,1,11000000,00000000,30,1,1\n")
    result = import_csv(path, tmp_path / "ds")
    assert any("1 execution(s) whose stop = 1 row is not their first hold row (e.g. 'a')" in n for n in result.notes)
    assert list(load_frames(tmp_path / "ds")["stop"]) == [0, 0, 1]  # stored as labelled
    assert list(groups_view(load_frames(tmp_path / "ds"))["stop"]) == [0, 1, 0]


def test_a_failure_while_writing_leaves_nothing(groups, tmp_path, monkeypatch):
    from graspprim.dataset.writer import DatasetWriter

    def die(self):
        raise OSError("disk full")

    monkeypatch.setattr(DatasetWriter, "consolidate", die)
    path = _write_csv(tmp_path / "hand.csv", groups.head(30))
    with pytest.raises(OSError, match="disk full"):
        import_csv(path, tmp_path / "ds")
    assert list(tmp_path.iterdir()) == [path]


def test_header_problems_and_an_existing_output(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text("M,T0,T1,A\n1,0,0,5\n")
    with pytest.raises(CsvImportError) as err:
        import_csv(path, tmp_path / "ds")
    text = str(err.value)
    assert "line 1: missing column T (or T0..T7)" in text and "missing column P" in text
    assert "missing the label" in text
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    path.write_text("M,T,P,A,stop\n1,00000000,00000000,5,1\n")
    with pytest.raises(CsvImportError, match="already exists"):
        import_csv(path, tmp_path / "full")


def test_cli_imports_and_the_dataset_trains_with_no_flag_beyond_the_path(groups, tmp_path):
    from graspprim.cli import _register
    from graspprim.cli import app as main_app

    csv_path = _write_csv(tmp_path / "hand.csv", groups)
    result = CliRunner().invoke(app, ["import-csv", str(csv_path), "--out", str(tmp_path / "ds")])
    assert result.exit_code == 0, result.output
    assert f"{N_EPISODES} execution(s), {len(groups)} data groups" in result.output
    if not main_app.registered_commands:
        _register()
    result = CliRunner().invoke(main_app, ["train", str(tmp_path / "ds"), "--model", "dt", "--out",
                                           str(tmp_path / "m")])
    assert result.exit_code == 0, (result.output, result.exception)
    assert json.loads((tmp_path / "m" / "model_card.json").read_text())["training"]["n_rows"] == len(groups)
    bad = tmp_path / "bad.csv"
    bad.write_text(BAD)
    result = CliRunner().invoke(app, ["import-csv", str(bad), "--out", str(tmp_path / "ds2")])
    assert result.exit_code == 2 and "line 3:" in result.output and not (tmp_path / "ds2").exists()


def test_one_record_per_execution_passes_the_writers_checks():
    """The record of a parsed execution carries every schema feature (checked by the writer on add)."""
    from graspprim.dataset.validation import check_episode_record

    ep = ParsedEpisode("x", lines=[2, 3], m=[3, 3], bits=[[0] * 16, [1] * 16], a_deg=[0.0, 179.9],
                       load_nm=[0.2, 0.9], stop=[0, 1], outcome=[-1, -1])
    record = episode_record(0, ep, {"stop": True, "outcome": False, "l": True}, "hand.csv",
                            CsvImportConfig())
    cols, meta = check_episode_record(record, fps=100)
    assert cols["observation.angle_bin"][:, 0].tolist() == [0, 35] and cols["label.outcome"][:, 0].tolist() == [0, 1]
    assert meta["primitive"] == "wrapping" and meta["source"] == {"csv": "hand.csv", "episode": "x", "lines": [2, 3]}
    assert synthetic_episode(0).frames.keys() == record.frames.keys()


def test_a_single_object_csv_reports_with_no_flag_beyond_the_path(groups, tmp_path):
    """Without an object column every execution is one object: the report skips leave-objects-out and says so."""
    from graspprim.cli import _register
    from graspprim.cli import app as main_app

    csv_path = _write_csv(tmp_path / "hand.csv", groups, episode=False)
    assert CliRunner().invoke(app, ["import-csv", str(csv_path), "--out", str(tmp_path / "ds")]).exit_code == 0
    if not main_app.registered_commands:
        _register()
    result = CliRunner().invoke(main_app, ["report", str(tmp_path / "ds"), "--out", str(tmp_path / "r"),
                                           "--models", "dt", "--folds", "3"])
    assert result.exit_code == 0, (result.output, result.exception)
    assert "leave-objects-out skipped" in result.output
    metrics = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert metrics["config"]["splits"] == ["grouped_kfold"]
