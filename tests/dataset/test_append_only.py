"""The append-only writer: closed files are never rewritten, bytes do not depend on the consolidation cadence or
on kills, staging is compacted, the merged statistics match a full recomputation, and LeRobot 0.4.4 loads a
dataset spanning several data files and several ``meta/episodes`` files bit-exactly."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import graspprim.dataset.atomic as atomic
from graspprim.dataset import FEATURES, DatasetError, DatasetWriter, load_frames
from graspprim.dataset.columns import array_from_column
from graspprim.dataset.staging import write_staged
from graspprim.dataset.stats import QUANTILES, feature_stats
from graspprim.dataset.synthetic import synthetic_episode
from graspprim.dataset.validation import check_episode_record
from tests.helpers import consolidated_bytes as _consolidated_bytes
from tests.helpers import die_at_rename, run_lerobot, write_episodes

FPS = 100
# 1 MB data files hold three of these 1500-frame episodes; 0.02 MB meta/episodes files hold about four rows.
# Row groups of 1000 frames and 2 meta/episodes rows: episodes straddle them, and an append copies several.
LENGTHS = (1500, 40, 1500, 900, 1500, 1500, 60, 1500, 1200, 1500, 30)
SMALL = {"data_files_size_in_mb": 1, "episodes_files_size_in_mb": 0.02, "chunk_size": 2,
         "row_group_rows": (1000, 2)}


@pytest.fixture(autouse=True)
def _no_fsync(monkeypatch):
    """These tests kill processes, not the power: skip fsync (half of the writer's time on a busy disk)."""
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: None)


@pytest.fixture(scope="module")
def straight_bytes(tmp_path_factory) -> dict[str, bytes]:
    """The files of the LENGTHS dataset consolidated once at the end."""
    root = tmp_path_factory.mktemp("straight")
    _write(root, None)
    return _consolidated_bytes(root)


def _write(root: Path, every: int | None, lengths=LENGTHS, **kw) -> DatasetWriter:
    """Stage ``lengths`` episodes, consolidating after every ``every`` of them (``None``: only at the end)."""
    return write_episodes(root, lengths, every, fps=FPS, **{**SMALL, **kw})


def _all_frames(root: Path) -> pa.Table:
    files = sorted((root / "data").glob("chunk-*/file-*.parquet"))
    table = pa.concat_tables([pq.read_table(p) for p in files])
    return table.take(pa.array(np.argsort(table.column("index").to_numpy())))


def test_several_files_of_each_kind_and_the_cadence_does_not_change_a_byte(tmp_path, straight_bytes):
    """Consolidating after every episode, every third one or once gives the same files, several of each kind."""
    files = straight_bytes
    data = [f for f in files if f.startswith("data/")]
    episodes = [f for f in files if f.startswith("meta/episodes/")]
    assert len(data) >= 3 and "data/chunk-001/file-000.parquet" in data
    assert len(episodes) >= 2 and "meta/episodes/chunk-001/file-000.parquet" in episodes
    _write(tmp_path / "every", 1)
    _write(tmp_path / "third", 3)
    assert _consolidated_bytes(tmp_path / "every") == files
    assert _consolidated_bytes(tmp_path / "third") == files
    frames = load_frames(tmp_path / "every")
    assert len(frames) == sum(LENGTHS) and sorted(frames["episode_index"].unique()) == list(range(len(LENGTHS)))


def test_closed_files_are_never_rewritten_and_staging_is_compacted(tmp_path):
    """Once a file is not the last of its kind, its inode and mtime stay; staging keeps only unconsolidated ones."""
    writer = DatasetWriter(tmp_path, fps=FPS, **SMALL)
    seen: dict[Path, tuple[int, int]] = {}
    for i, n in enumerate(LENGTHS):
        writer.add_episode(synthetic_episode(i, n_frames=n))
        writer.consolidate()
        for kind in ("data", "meta/episodes"):
            paths = sorted((tmp_path / kind).glob("chunk-*/file-*.parquet"))
            for path in paths[:-1]:  # closed
                stamp = (path.stat().st_ino, path.stat().st_mtime_ns)
                assert seen.setdefault(path, stamp) == stamp, f"{path} was rewritten after it was closed"
        staged = sorted(p.name for p in (tmp_path / "staging").glob("episode_*.parquet"))
        assert staged == [], staged  # everything staged so far is consolidated, and its staging file is gone
        assert writer.completed_episodes() == set(range(i + 1))
    assert len([p for p in seen if "data" in p.parts]) >= 2 and len([p for p in seen if "episodes" in p.parts]) >= 1


def test_stats_match_a_full_recomputation(tmp_path):
    """min/max/count exact, mean/std to float64 rounding, quantiles = the count-weighted per-episode mean."""
    lengths = (40, 300, 7, 150, 1, 90)
    _write(tmp_path, 2, lengths=lengths)
    stats = json.loads((tmp_path / "meta/stats.json").read_text())
    frames = _all_frames(tmp_path)
    bounds = np.cumsum((0, *lengths))
    for name, spec in FEATURES.items():
        values = array_from_column(frames.column(name), spec)
        exact = feature_stats(values, spec["dtype"])
        got = {k: np.asarray([np.nan if v is None else v for v in stats[name][k]], dtype=np.float64)
               for k in stats[name]}
        for key in ("min", "max", "count"):
            np.testing.assert_array_equal(got[key], exact[key].astype(np.float64), err_msg=f"{name}/{key}")
        np.testing.assert_allclose(got["mean"], exact["mean"], rtol=1e-9, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(got["std"], exact["std"], rtol=1e-9, atol=1e-12, err_msg=name)
        for q in QUANTILES:
            key = f"q{int(round(q * 100)):02d}"
            per, weight = [], []
            for a, b in zip(bounds[:-1], bounds[1:], strict=True):
                part = values[a:b].astype(np.float64)
                finite = ~np.isnan(part)
                per.append([np.quantile(part[finite[:, j], j], q) if finite[:, j].any() else 0.0
                            for j in range(part.shape[1])])
                weight.append(finite.sum(axis=0))
            per, weight = np.asarray(per), np.asarray(weight)
            want = (per * weight).sum(axis=0) / weight.sum(axis=0)
            np.testing.assert_allclose(got[key], want, rtol=1e-12, atol=1e-12, err_msg=f"{name}/{key}")


@pytest.mark.parametrize("fail_at", range(1, 12))
def test_a_kill_at_any_rename_leaves_a_loadable_dataset_and_resumes_byte_identical(tmp_path, monkeypatch, fail_at,
                                                                                    straight_bytes):
    """Die at the n-th file rename of a consolidation that closes files; a new writer finishes with the same bytes."""
    root = tmp_path / "killed"
    writer = DatasetWriter(root, fps=FPS, **SMALL)
    for i, n in enumerate(LENGTHS[:4]):
        writer.add_episode(synthetic_episode(i, n_frames=n))
    writer.consolidate()
    for i, n in enumerate(LENGTHS[4:], start=4):
        writer.add_episode(synthetic_episode(i, n_frames=n))
    real, calls = die_at_rename(monkeypatch, fail_at)
    try:
        writer.consolidate()
        finished = True
    except KeyboardInterrupt:
        finished = False
    monkeypatch.setattr(atomic.os, "replace", real)
    frames = load_frames(root)  # the old state (4 episodes) or, once info.json is in, the new one
    assert frames["episode_index"].nunique() in (4, len(LENGTHS))
    assert finished == (fail_at > len(calls))  # every rename up to info.json's is a possible death
    resumed = DatasetWriter(root, fps=FPS, **SMALL)  # a new process: the state comes from disk
    assert resumed.completed_episodes() == set(range(len(LENGTHS)))
    resumed.consolidate()
    assert _consolidated_bytes(root) == straight_bytes
    assert not list((root / "staging").glob("episode_*.parquet"))


def test_already_consolidated_episode_is_refused(tmp_path):
    writer = _write(tmp_path, None, lengths=(20, 20))
    with pytest.raises(DatasetError, match="episode 1 is already consolidated"):
        writer.add_episode(synthetic_episode(1, n_frames=20))
    with pytest.raises(DatasetError, match="episode 0 is already consolidated"):
        DatasetWriter(tmp_path, fps=FPS).add_episode(synthetic_episode(0, n_frames=20))


def test_missing_writer_state_is_named(tmp_path):
    _write(tmp_path, None, lengths=(20, 20))
    for path in (tmp_path / "staging").glob("writer_state_*.json"):
        path.unlink()
    writer = DatasetWriter(tmp_path, fps=FPS)
    writer.add_episode(synthetic_episode(2, n_frames=20))
    with pytest.raises(DatasetError, match="neither the writer state"):
        writer.consolidate()


def test_a_dataset_with_full_staging_but_no_state_is_rebuilt(tmp_path):
    """A dataset whose staging still holds every episode (as the previous writer left it) is re-consolidated."""
    _write(tmp_path / "ref", None, lengths=(20, 30, 25))
    root = tmp_path / "old"
    writer = DatasetWriter(root, fps=FPS, **SMALL)
    for i, n in enumerate((20, 30)):
        writer.add_episode(synthetic_episode(i, n_frames=n))
    writer.consolidate()
    for path in (root / "staging").glob("writer_state_*.json"):
        path.unlink()
    for i, n in enumerate((20, 30, 25)):  # staging files as the previous writer kept them, plus a new one
        rec = synthetic_episode(i, n_frames=n)
        columns, meta = check_episode_record(rec, FPS)
        write_staged(root, i, rec.task, meta, columns, FPS)
    assert DatasetWriter(root, fps=FPS, **SMALL).consolidate().episodes == 3
    assert _consolidated_bytes(root) == _consolidated_bytes(tmp_path / "ref")


LEROBOT_SCRIPT = r'''
import json, sys

repo_id, root, out = sys.argv[1:4]
ds = LeRobotDataset(repo_id, root=root)
columns = ds.hf_dataset.with_format("numpy")[:]
arrays = {k: np.asarray(columns[k]) for k in ds.features}
probe = sorted({0, len(ds) - 1, *[int(e["dataset_from_index"]) for e in ds.meta.episodes],
                *[int(e["dataset_to_index"]) - 1 for e in ds.meta.episodes]})
items = {f"item{i}/{k}": np.asarray(ds[i][k].numpy()) for i in probe for k in ds.features}
np.savez(out, **arrays, **items)
print(json.dumps({"num_episodes": ds.num_episodes, "num_frames": ds.num_frames, "len": len(ds), "probe": probe,
                  "tasks": [ds[i]["task"] for i in probe],
                  "episodes": [[int(e["episode_index"]), int(e["dataset_from_index"]), int(e["dataset_to_index"]),
                                int(e["meta/episodes/file_index"])] for e in ds.meta.episodes]}))
'''


def test_lerobot_loads_a_dataset_of_several_data_and_episodes_files_bit_exact(tmp_path):
    """LeRobot 0.4.4 (its own venv) reads every frame of an appended dataset of 3 data and 3 meta/episodes files."""
    from tests.dataset.test_lerobot import REPO_ID

    root = tmp_path / "ours"
    _write(root, 3)
    assert len(list((root / "data").rglob("*.parquet"))) >= 3
    assert len(list((root / "meta/episodes").rglob("*.parquet"))) >= 3
    proc = run_lerobot(LEROBOT_SCRIPT, [REPO_ID, str(root), str(tmp_path / "out.npz")], tmp_path)
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    n = sum(LENGTHS)
    assert (summary["num_episodes"], summary["num_frames"], summary["len"]) == (len(LENGTHS), n, n)
    bounds = np.cumsum((0, *LENGTHS))
    assert [e[:3] for e in summary["episodes"]] == [[i, int(a), int(b)] for i, (a, b) in
                                                    enumerate(zip(bounds[:-1], bounds[1:], strict=True))]
    assert len({e[3] for e in summary["episodes"]}) >= 2  # rows really come from several meta/episodes files
    got = dict(np.load(tmp_path / "out.npz"))
    ours = _all_frames(root)
    for name, spec in FEATURES.items():
        want = array_from_column(ours.column(name), spec)
        assert got[name].dtype == np.dtype(spec["dtype"]), name
        assert got[name].reshape(n, -1).tobytes() == want.tobytes(), name  # bit-exact, NaN included
        for i in summary["probe"]:  # LeRobot's own item access, at every episode boundary
            assert got[f"item{i}/{name}"].reshape(-1).tobytes() == want[i].tobytes(), (name, i)
    episode_of = np.searchsorted(bounds, summary["probe"], side="right") - 1
    assert summary["tasks"] == [synthetic_episode(int(e), n_frames=LENGTHS[e]).task for e in episode_of]


def test_min_growth_defers_small_appends_without_changing_a_byte(tmp_path, straight_bytes):
    """consolidate(min_growth) leaves small batches staged (durable, resumable) and appends them later, same bytes."""
    writer = DatasetWriter(tmp_path, fps=FPS, **SMALL)
    deferred = []
    for i, n in enumerate(LENGTHS):
        writer.add_episode(synthetic_episode(i, n_frames=n))
        deferred.append(writer.consolidate(min_growth=0.5).deferred)
    assert any(deferred) and not all(deferred)  # some calls appended, some left their episodes staged
    assert writer.completed_episodes() == set(range(len(LENGTHS)))
    assert DatasetWriter(tmp_path, fps=FPS, **SMALL).completed_episodes() == set(range(len(LENGTHS)))
    writer.consolidate()
    assert _consolidated_bytes(tmp_path) == straight_bytes


def test_open_files_are_streamed_in_fixed_row_groups_not_held_in_memory(tmp_path, straight_bytes):
    """Every row group but a file's last has exactly ``row_group_rows`` rows, and between consolidations the writer
    holds no Arrow memory for the open files, however many episodes they hold."""
    writer = DatasetWriter(tmp_path, fps=FPS, **SMALL)
    held = []
    for i, n in enumerate(LENGTHS):
        writer.add_episode(synthetic_episode(i, n_frames=n))
        writer.consolidate()
        held.append(pa.total_allocated_bytes())
    assert max(held) < 200_000, held  # one 1500-frame episode is ~340 kB of Arrow memory
    assert _consolidated_bytes(tmp_path) == straight_bytes
    for kind, rows in (("data", 1000), ("meta/episodes", 2)):
        for path in sorted((tmp_path / kind).glob("chunk-*/file-*.parquet")):
            meta = pq.ParquetFile(path).metadata
            sizes = [meta.row_group(i).num_rows for i in range(meta.num_row_groups)]
            assert all(size == rows for size in sizes[:-1]) and 0 < sizes[-1] <= rows, (path, sizes)
