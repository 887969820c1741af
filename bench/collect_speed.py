"""Collection speed: a paper-scale dataset on the default catalog, 1 vs 2 workers, oracle cost.

Measures, in one run:
* a paper-scale collection (default 510 executions = 15 passes over the 34-object catalog, paper cups
  included) with 2 worker processes: wall time (target <= 180 s), frames, paper-style groups;
* the whole run against the time of its own ``mj_step`` calls (target <= 1.3x);
* 1 worker vs 2 workers on the same first episodes (target speed-up >= 1.8x);
* the oracle's cost: physics steps of the lift-and-hold trials over those of the plain rollouts.

    python bench/collect_speed.py [--episodes 510] [--scaling-episodes 68] [--out bench/results]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from graspprim.dataset.cli import summarize
from graspprim.sim_collect.collect.loop import CollectConfig, collect


def _run(out: Path, episodes: int, workers: int) -> dict:
    t0 = time.perf_counter()
    stats = collect(CollectConfig(out=out, episodes=episodes, seed=0, workers=workers))
    wall = time.perf_counter() - t0
    physics = sum(r.physics_s for r in stats.results)
    episode_wall = sum(r.wall_s for r in stats.results)
    trial = sum(r.labels.trial_steps for r in stats.results)
    rollout = sum(r.rollout_steps for r in stats.results)
    return {"episodes": episodes, "workers": workers, "wall_s": wall, "physics_s": physics,
            "episode_wall_s": episode_wall, "wall_over_physics": wall * workers / physics,
            "oracle_trial_steps": trial, "rollout_steps": rollout, "oracle_cost_ratio": trial / rollout,
            "trials_per_episode": sum(r.labels.n_trials for r in stats.results) / episodes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=510)
    parser.add_argument("--scaling-episodes", type=int, default=68)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        one = _run(tmp / "one", args.scaling_episodes, 1)
        two = _run(tmp / "two", args.scaling_episodes, 2)
        full = _run(tmp / "full", args.episodes, 2)
        summary = summarize(tmp / "full")
        identical = all((tmp / "one" / p.relative_to(tmp / "one")).read_bytes() ==
                        (tmp / "two" / p.relative_to(tmp / "one")).read_bytes()
                        for p in (tmp / "one").rglob("*.parquet") if "staging" not in p.parts)
    result = {
        "benchmark": "collect_speed",
        "paper_scale": {**full, "frames": summary["frames"], "groups": summary["groups"],
                        "positive_groups": summary["positives"]["groups"],
                        "positive_share_groups": summary["positives"]["group_share"],
                        "episodes_with_hold": summary["episodes_with_hold"]},
        "scaling": {"one_worker": one, "two_workers": two, "speedup": one["wall_s"] / two["wall_s"],
                    "byte_identical_1_vs_2_workers": identical},
        "targets": {"paper_scale_wall_s_max": 180, "wall_over_physics_max": 1.3, "speedup_min": 1.8},
    }
    rows = [("paper-scale run, 2 workers", f"{full['episodes']} episodes in {full['wall_s']:.1f} s",
             f"{summary['frames']} frames, {summary['groups']} groups"),
            ("whole run / its mj_step time", f"{full['wall_over_physics']:.2f}x", "target <= 1.3x"),
            ("1 -> 2 workers", f"{one['wall_s']:.1f} s -> {two['wall_s']:.1f} s",
             f"speed-up {result['scaling']['speedup']:.2f}x (target >= 1.8x), identical bytes: {identical}"),
            ("oracle cost", f"{full['oracle_cost_ratio']:.2f}x the rollout's physics steps",
             f"{full['trials_per_episode']:.1f} trials per execution")]
    for row in rows:
        print(f"{row[0]:<30} {row[1]:<36} {row[2]}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "collect_speed.json").write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out / 'collect_speed.json'}")


if __name__ == "__main__":
    main()
