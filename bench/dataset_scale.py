"""Cost growth of the dataset writer and of reading back with the dataset's size: synthetic episodes.

For each N, one fresh subprocess stages N synthetic 150-frame episodes through :class:`DatasetWriter` and
consolidates every 25 of them with ``min_growth=0.25``, as ``graspprim collect`` does. Then, each in its own
fresh process (wall time and peak RSS from ``os.wait4`` of that process alone), it runs ``graspprim dataset
info``, ``load_frames`` + ``groups_view`` and ``graspprim train --model dt`` on the result. It reports:

* ``stage_s`` / ``consolidate_s``: wall time in ``add_episode`` / ``consolidate`` over the whole run;
* ``s_per_1000_first`` / ``s_per_1000_last``: writer seconds (stage + consolidate) per 1000 episodes over the
  first and the last 10 % of the run — the marginal cost, which stays flat when the total grows linearly;
* ``writer_peak_rss_mb``: the writer subprocess's peak resident memory (``ru_maxrss``, MB);
* ``info_s`` / ``info_rss_mb``, ``groups_view_s`` / ``groups_rss_mb`` (``load_frames(root,
  columns=FRAME_INPUTS, categorical=True)`` + ``groups_view``, the column-pruned read ``train`` makes; ``groups`` is the
  paper-style group count), ``full_read_s`` / ``full_read_rss_mb`` (``load_frames`` of every column, the
  privileged ground truth included), ``train_dt_s`` / ``train_dt_rss_mb``, ``train_hgb_s`` / ``train_hgb_rss_mb``
  and ``report_s`` / ``report_rss_mb`` (``graspprim report --models dt --inputs paper --folds 10``): reading the
  dataset back (``--no-read`` skips them).

``--writer FILE`` measures another ``DatasetWriter`` (e.g. the previous revision's) for a side-by-side baseline.
``--keep DIR`` writes each dataset to ``DIR/ds_<N>`` and keeps it, with the writer's row in ``DIR/ds_<N>.json``;
``--keep DIR --reuse`` then skips the writer and only re-measures the read-back on those kept datasets (the
writer columns are that earlier run's), e.g. to measure a reader change at N = 50k without 20 minutes of writing.
Synthetic episode generation is timed apart (``make_s``) and excluded from the writer's numbers. The table is
printed, written as JSON and plotted (``dataset_scale.png``: s per 1000 episodes and peak RSS against N).

    python bench/dataset_scale.py [--sizes 1000 10000 50000] [--frames 150] [--every 25] [--label after]
    python bench/dataset_scale.py --sizes 1000 10000 50000 --keep /tmp/ds --no-read --label writer
    python bench/dataset_scale.py --sizes 1000 10000 50000 --keep /tmp/ds --reuse --label after
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_CHILD = r"""
import json, resource, sys, time
import numpy as np
from pathlib import Path
from graspprim.dataset import DatasetWriter
if sys.argv[5]:  # a baseline writer module (e.g. the previous revision's), loaded from its file
    import importlib.util
    spec = importlib.util.spec_from_file_location("baseline_writer", sys.argv[5])
    module = importlib.util.module_from_spec(spec)
    sys.modules["baseline_writer"] = module
    spec.loader.exec_module(module)
    DatasetWriter = module.DatasetWriter
sys.path.insert(0, sys.argv[7])  # this folder, bench/
from synthetic_episodes import full_synthetic_episode as synthetic_episode


root, n, frames, every = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
min_growth = float(sys.argv[6])
writer = DatasetWriter(root, fps=100)
import inspect
kw = {"min_growth": min_growth} if "min_growth" in inspect.signature(writer.consolidate).parameters else {}
stage = cons = make = 0.0
marks = []  # writer seconds after each episode, for the marginal cost
for i in range(n):
    t0 = time.perf_counter()
    rec = synthetic_episode(i, n_frames=frames)
    t1 = time.perf_counter()
    writer.add_episode(rec)
    t2 = time.perf_counter()
    if i == n - 1:
        writer.consolidate()
    elif (i + 1) % every == 0:
        writer.consolidate(**kw)
    t3 = time.perf_counter()
    make += t1 - t0; stage += t2 - t1; cons += t3 - t2
    marks.append(stage + cons)
writer_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
tail = max(1, n // 10)
per_first = marks[tail - 1] / tail * 1000
per_last = (marks[-1] - marks[-1 - tail]) / tail * 1000
files = [p for p in root.rglob("*") if p.is_file()]
print(json.dumps({"episodes": n, "frames_per_episode": frames, "consolidate_every": every, "make_s": make,
                  "stage_s": stage, "consolidate_s": cons, "writer_s": stage + cons,
                  "s_per_1000_first": per_first, "s_per_1000_last": per_last, "files": len(files),
                  "staging_files": sum(1 for p in files if p.parent.name == "staging"),
                  "disk_mb": sum(p.stat().st_size for p in files) / 2**20,
                  "writer_peak_rss_mb": writer_rss}))
"""


_GROUPS = r"""
import json, sys
from graspprim.dataset.groups import FRAME_INPUTS, groups_view
from graspprim.dataset.reader import load_frames
frames = load_frames(sys.argv[1], columns=FRAME_INPUTS, categorical=True)  # the read train's load_groups makes
print(json.dumps({"groups": len(groups_view(frames))}))
"""

_FULL = r"""
import json, sys
from graspprim.dataset.reader import load_frames
print(json.dumps({"columns": load_frames(sys.argv[1]).shape[1]}))
"""


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def _measured(argv: list[str]) -> tuple[str, float, float]:
    """Run ``argv`` to its end; its stdout, wall time (s) and peak RSS (MB, from ``os.wait4`` of it alone)."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=out, stderr=err, text=True, env={**os.environ, "PYTHONHASHSEED": "0"})
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        if proc.returncode != 0:
            raise RuntimeError(f"{argv[:4]} failed ({proc.returncode}):\n{err.read()[-3000:]}")
        return out.read(), wall, usage.ru_maxrss / 1024


def _read_back(root: Path, tmp: Path) -> dict:
    """``dataset info``, ``load_frames`` + ``groups_view`` and ``train --model dt`` on ``root``, each in its own
    process: wall time (s) and peak RSS (MB) of each."""
    cli = [sys.executable, "-m", "graspprim.cli"]
    _, info_s, info_rss = _measured([*cli, "dataset", "info", str(root), "--json"])
    out, groups_s, groups_rss = _measured([sys.executable, "-c", _GROUPS, str(root)])
    _, full_s, full_rss = _measured([sys.executable, "-c", _FULL, str(root)])
    _, train_s, train_rss = _measured([*cli, "train", str(root), "--model", "dt", "--out", str(tmp / "dt"),
                                       "--cv-folds", "0"])
    _, hgb_s, hgb_rss = _measured([*cli, "train", str(root), "--model", "hgb", "--out", str(tmp / "hgb"),
                                   "--cv-folds", "0"])
    _, report_s, report_rss = _measured([*cli, "report", str(root), "--out", str(tmp / "report"), "--models", "dt",
                                         "--inputs", "paper", "--folds", "10"])
    return {"info_s": info_s, "info_rss_mb": info_rss, "groups_view_s": groups_s, "groups_rss_mb": groups_rss,
            "groups": json.loads(out.strip().splitlines()[-1])["groups"], "full_read_s": full_s,
            "full_read_rss_mb": full_rss, "train_dt_s": train_s, "train_dt_rss_mb": train_rss,
            "train_hgb_s": hgb_s, "train_hgb_rss_mb": hgb_rss, "report_s": report_s, "report_rss_mb": report_rss}


def run_size(n: int, frames: int, every: int, read: bool = True, writer: str = "", min_growth: float = 0.25,
             keep: Path | None = None, reuse: bool = False) -> dict:
    """Stage and consolidate ``n`` episodes in a fresh subprocess, then (``read``) read the result back in others;
    the writer's JSON line, its wall time and the read-back numbers (``None`` when not ``read``). The dataset is
    written to ``keep/ds_<n>`` and kept there when ``keep`` is given, the writer's row beside it in
    ``keep/ds_<n>.json``; with ``reuse`` that kept dataset is read back and the writer's row is that file's."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(keep) / f"ds_{n}" if keep else Path(tmp) / "ds"
        row_file = root.with_name(root.name + ".json")
        if reuse:
            if not keep or not (root / "meta" / "info.json").is_file() or not row_file.is_file():
                raise FileNotFoundError(f"--reuse needs {root} and {row_file} from an earlier --keep run")
            row = json.loads(row_file.read_text())
            if (row["episodes"], row["frames_per_episode"], row["consolidate_every"]) != (n, frames, every):
                raise ValueError(f"{row_file} was written with other --sizes/--frames/--every: {row}")
            row["reused"] = str(root)
        else:
            if root.exists():
                raise FileExistsError(f"{root} exists; the writer needs a fresh folder (or pass --reuse)")
            argv = [str(root), str(n), str(frames), str(every), writer, str(min_growth),
                    str(Path(__file__).resolve().parent)]
            out, wall, _ = _measured([sys.executable, "-c", _CHILD, *argv])
            row = {**json.loads(out.strip().splitlines()[-1]), "wall_s": wall}
            if keep:
                row_file.write_text(json.dumps(row, indent=2) + "\n")
        none = dict.fromkeys(("info_s", "info_rss_mb", "groups_view_s", "groups_rss_mb", "groups", "full_read_s",
                              "full_read_rss_mb", "train_dt_s", "train_dt_rss_mb", "train_hgb_s", "train_hgb_rss_mb",
                              "report_s", "report_rss_mb"))
        return {**row, **(_read_back(root, Path(tmp)) if read else none)}


_COLUMNS = [  # title, key, width, decimals of the printed table
    ("N", "episodes", 7, 0), ("stage s", "stage_s", 8, 1), ("consol. s", "consolidate_s", 9, 1),
    ("s/1000 first", "s_per_1000_first", 12, 1), ("s/1000 last", "s_per_1000_last", 11, 1),
    ("writer MB", "writer_peak_rss_mb", 9, 0), ("files", "files", 5, 0), ("info s", "info_s", 7, 1),
    ("info MB", "info_rss_mb", 7, 0), ("groups", "groups", 8, 0), ("groups s", "groups_view_s", 8, 1),
    ("groups MB", "groups_rss_mb", 9, 0), ("full s", "full_read_s", 6, 1), ("full MB", "full_read_rss_mb", 7, 0),
    ("dt s", "train_dt_s", 6, 1), ("dt MB", "train_dt_rss_mb", 6, 0), ("hgb s", "train_hgb_s", 6, 1),
    ("hgb MB", "train_hgb_rss_mb", 6, 0), ("report s", "report_s", 8, 1), ("report MB", "report_rss_mb", 9, 0),
]


def _plot(rows: list[dict], path: Path) -> None:
    """Seconds per 1000 episodes (writer, read-backs) and peak RSS of each step against N, log-log."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = [r["episodes"] for r in rows]
    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(10, 4))
    steps = [("writer", "writer_s", "writer_peak_rss_mb"), ("dataset info", "info_s", "info_rss_mb"),
             ("load_frames(columns=FRAME_INPUTS) + groups_view", "groups_view_s", "groups_rss_mb"),
             ("load_frames (every column)", "full_read_s", "full_read_rss_mb"),
             ("train --model dt", "train_dt_s", "train_dt_rss_mb"),
             ("train --model hgb", "train_hgb_s", "train_hgb_rss_mb"),
             ("report --models dt --folds 10", "report_s", "report_rss_mb")]
    for label, t_key, m_key in steps:
        if all(r.get(t_key) is not None for r in rows):
            ax_t.plot(n, [r[t_key] / r["episodes"] * 1000 for r in rows], "o-", label=label)
            ax_m.plot(n, [r[m_key] for r in rows], "o-", label=label)
    for ax, ylabel in ((ax_t, "seconds per 1000 episodes"), (ax_m, "peak RSS (MB)")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("episodes N (150 frames each)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    ax_t.legend(fontsize=8)
    fig.suptitle("bench/dataset_scale.py: cost growth with the dataset's size")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 50000])
    parser.add_argument("--frames", type=int, default=150)
    parser.add_argument("--every", type=int, default=25)
    parser.add_argument("--no-read", action="store_true", help="Skip reading the dataset back (writer only).")
    parser.add_argument("--min-growth", type=float, default=0.25,
                        help="consolidate(min_growth=...) between appends, as collect (0: append every time).")
    parser.add_argument("--writer", default="", help="File of a baseline DatasetWriter module to measure instead, "
                        "e.g. from `git show a64df43:dataset/writer.py > /tmp/writer_head.py`.")
    parser.add_argument("--label", default="after", help="Name of this run in the JSON (e.g. before/after).")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    parser.add_argument("--keep", type=Path, default=None, help="Write each dataset to KEEP/ds_<N> and keep it "
                        "(the writer's row in KEEP/ds_<N>.json).")
    parser.add_argument("--reuse", action="store_true", help="With --keep: read back the kept KEEP/ds_<N> of an "
                        "earlier --keep run instead of writing it again (writer columns from KEEP/ds_<N>.json).")
    args = parser.parse_args()
    if args.reuse and not args.keep:
        parser.error("--reuse needs --keep DIR")
    rows = []
    print(" ".join(f"{title:>{width}}" for title, _, width, _ in _COLUMNS), flush=True)
    for n in args.sizes:
        row = run_size(n, args.frames, args.every, read=not args.no_read, writer=args.writer,
                       min_growth=args.min_growth, keep=args.keep, reuse=args.reuse)
        rows.append(row)
        print(" ".join(_fmt(row[key], f">{width}.{digits}f") for _, key, width, digits in _COLUMNS), flush=True)
    base, top = rows[0], rows[-1]
    ratios = {"s_per_1000_last_over_first_size": top["s_per_1000_last"] / base["s_per_1000_last"],
              "writer_s_per_1000_over_first_size": (top["writer_s"] / top["episodes"]) / (base["writer_s"] /
                                                                                         base["episodes"]),
              "writer_peak_rss_over_first_size": top["writer_peak_rss_mb"] / base["writer_peak_rss_mb"]}
    print(json.dumps(ratios, indent=2))
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"dataset_scale_{args.label}.json"
    path.write_text(json.dumps({"benchmark": "dataset_scale", "label": args.label, "sizes": rows,
                                "ratios": ratios, "cpus": os.cpu_count()}, indent=2) + "\n")
    _plot(rows, args.out / "dataset_scale.png")
    print(f"wrote {path} and {args.out / 'dataset_scale.png'}")


if __name__ == "__main__":
    main()
