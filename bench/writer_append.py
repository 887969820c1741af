"""The writer's cost per 1000 appended episodes on datasets of different sizes, measured side by side.

Appends ``--episodes`` synthetic 150-frame episodes to each dataset in turn (staging each, consolidating every
25 as ``graspprim collect`` does), for ``--rounds`` rounds, alternating the datasets so that the machine's load
falls on all of them alike. The datasets are modified: pass copies (e.g. of the ones ``bench/dataset_scale.py
--keep DIR`` kept). Prints each round and the medians, and writes ``bench/results/writer_append.json`` with the
ratio of every dataset's median to the first one's.

    cp -r KEPT/ds_1000 KEPT/ds_50000 /tmp/ab/
    python bench/writer_append.py /tmp/ab/ds_1000 /tmp/ab/ds_50000 [--rounds 5] [--episodes 500]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

from synthetic_episodes import full_synthetic_episode  # beside this script

from graspprim.dataset import DatasetWriter

EVERY = 25  # consolidate every 25 staged episodes, as `graspprim collect` does
MIN_GROWTH = 0.25  # ... once they are a quarter of the open data file (the collection loop's rule)


def append_round(root: Path, episodes: int) -> tuple[int, float]:
    """Append ``episodes`` to the dataset at ``root``; return its size before and the writer seconds per 1000."""
    writer = DatasetWriter(root, fps=100)
    start = json.loads((root / "meta" / "info.json").read_text())["total_episodes"]
    spent = 0.0
    for j in range(episodes):
        record = full_synthetic_episode(start + j)  # made outside the timed writer calls
        t0 = time.perf_counter()
        writer.add_episode(record)
        if j == episodes - 1:
            writer.consolidate()
        elif (j + 1) % EVERY == 0:
            writer.consolidate(min_growth=MIN_GROWTH)
        spent += time.perf_counter() - t0
    return start, spent / episodes * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("datasets", nargs="+", type=Path, help="Dataset folders to append to (modified).")
    parser.add_argument("--rounds", type=int, default=5, help="Rounds over all datasets (default 5).")
    parser.add_argument("--episodes", type=int, default=500, help="Episodes appended per dataset and round.")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "writer_append.json")
    args = parser.parse_args()
    for root in args.datasets:
        if not (root / "meta" / "info.json").is_file():
            parser.error(f"{root} is not a dataset (no meta/info.json)")
    costs: dict[str, list[float]] = {str(r): [] for r in args.datasets}
    sizes: dict[str, int] = {}
    for k in range(args.rounds):
        for root in args.datasets:
            start, per_1000 = append_round(root, args.episodes)
            sizes.setdefault(str(root), start)
            costs[str(root)].append(per_1000)
            print(f"round {k}: {root.name} from {start} episodes: {per_1000:.1f} s per 1000", flush=True)
    first = statistics.median(costs[str(args.datasets[0])])
    rows = [{"dataset": r, "episodes_before": sizes[r], "s_per_1000": v, "median_s_per_1000": statistics.median(v),
             "ratio_to_first": statistics.median(v) / first} for r, v in costs.items()]
    print(f"{'dataset':40s} {'from':>8s} {'median s/1000':>14s} {'ratio':>6s}")
    for row in rows:
        print(f"{row['dataset']:40s} {row['episodes_before']:8d} {row['median_s_per_1000']:14.1f} "
              f"{row['ratio_to_first']:6.2f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"benchmark": "writer_append", "rounds": args.rounds, "episodes": args.episodes,
                                    "cpus": os.cpu_count(), "rows": rows}, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
