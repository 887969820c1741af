"""Cost growth of the dataset writer with the dataset's size: synthetic episodes through the real writer.

For each N, one fresh subprocess stages N synthetic 150-frame episodes through :class:`DatasetWriter` and
consolidates every 25 of them with ``min_growth=0.25``, as ``graspprim collect`` does, then reads the result
back. It reports:

* ``stage_s`` / ``consolidate_s``: wall time in ``add_episode`` / ``consolidate`` over the whole run;
* ``s_per_1000_first`` / ``s_per_1000_last``: writer seconds (stage + consolidate) per 1000 episodes over the
  first and the last 10 % of the run — the marginal cost, which stays flat when the total grows linearly;
* ``info_s`` (``graspprim dataset info``'s numbers), ``groups_view_s``: reading the dataset back;
* ``writer_peak_rss_mb`` / ``peak_rss_mb``: the subprocess's peak resident memory (``ru_maxrss``) after
  writing, and after reading back as well.

``--writer FILE`` measures another ``DatasetWriter`` (e.g. the previous revision's) for a side-by-side baseline.

Synthetic episode generation is timed apart (``make_s``) and excluded from the writer's numbers.

    python bench/dataset_scale.py [--sizes 1000 10000] [--frames 150] [--every 25] [--label after]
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
from graspprim.dataset.schema import EPISODE_FEATURES
from graspprim.dataset.synthetic import synthetic_episode as _synthetic


def synthetic_episode(i, n_frames):
    # Features the synthetic maker does not fill yet get a deterministic ramp of their declared dtype and shape.
    rec = _synthetic(i, n_frames=n_frames)
    for name, spec in EPISODE_FEATURES.items():
        if name not in rec.frames:
            ramp = np.linspace(0.0, 1.0, n_frames * spec["shape"][0]).reshape(n_frames, spec["shape"][0])
            rec.frames[name] = ramp.astype(spec["dtype"])
    return rec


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
info_s = groups_s = n_groups = None
if "--no-read" not in sys.argv:
    from graspprim.dataset.cli import summarize
    from graspprim.dataset.reader import groups_view, load_frames
    t0 = time.perf_counter(); summary = summarize(root); info_s = time.perf_counter() - t0
    t0 = time.perf_counter(); n_groups = len(groups_view(load_frames(root))); groups_s = time.perf_counter() - t0
files = [p for p in root.rglob("*") if p.is_file()]
print(json.dumps({"episodes": n, "frames_per_episode": frames, "consolidate_every": every, "make_s": make,
                  "stage_s": stage, "consolidate_s": cons, "writer_s": stage + cons,
                  "s_per_1000_first": per_first, "s_per_1000_last": per_last, "info_s": info_s,
                  "groups_view_s": groups_s, "groups": n_groups, "files": len(files),
                  "staging_files": sum(1 for p in files if p.parent.name == "staging"),
                  "disk_mb": sum(p.stat().st_size for p in files) / 2**20,
                  "writer_peak_rss_mb": writer_rss,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def run_size(n: int, frames: int, every: int, read: bool = True, writer: str = "", min_growth: float = 0.25) -> dict:
    """Stage and consolidate ``n`` episodes in a fresh subprocess; its JSON line plus the wall time."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        argv = [str(Path(tmp) / "ds"), str(n), str(frames), str(every), writer, str(min_growth),
                *([] if read else ["--no-read"])]
        proc = subprocess.run([sys.executable, "-c", _CHILD, *argv],
                              capture_output=True, text=True, check=False, env={**os.environ, "PYTHONHASHSEED": "0"})
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"N={n} failed:\n{proc.stderr[-3000:]}")
    return {**json.loads(proc.stdout.strip().splitlines()[-1]), "wall_s": wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--frames", type=int, default=150)
    parser.add_argument("--every", type=int, default=25)
    parser.add_argument("--no-read", action="store_true", help="Skip reading the dataset back (writer only).")
    parser.add_argument("--min-growth", type=float, default=0.25,
                        help="consolidate(min_growth=...) between appends, as collect (0: append every time).")
    parser.add_argument("--writer", default="", help="File of a baseline DatasetWriter module to measure instead, "
                        "e.g. from `git show a64df43:dataset/writer.py > /tmp/writer_head.py`.")
    parser.add_argument("--label", default="after", help="Name of this run in the JSON (e.g. before/after).")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    args = parser.parse_args()
    rows = []
    header = (f"{'N':>7} {'stage s':>8} {'consol. s':>9} {'s/1000 first':>12} {'s/1000 last':>11} "
              f"{'info s':>7} {'groups s':>8} {'files':>6} {'writer RSS MB':>13} {'peak RSS MB':>11}")
    print(header, flush=True)
    for n in args.sizes:
        row = run_size(n, args.frames, args.every, read=not args.no_read, writer=args.writer,
                       min_growth=args.min_growth)
        rows.append(row)
        print(f"{n:>7} {row['stage_s']:>8.1f} {row['consolidate_s']:>9.1f} {row['s_per_1000_first']:>12.1f} "
              f"{row['s_per_1000_last']:>11.1f} {_fmt(row['info_s'], '>7.1f')} {_fmt(row['groups_view_s'], '>8.1f')} "
              f"{row['files']:>6} {row['writer_peak_rss_mb']:>13.0f} {row['peak_rss_mb']:>11.0f}", flush=True)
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
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
