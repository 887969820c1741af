"""Benchmark: a 100k-point cloud to ranked grasp candidates, ours vs a naive per-slice Python loop.

Usage:
    python bench/features_speed.py [--out bench/results] [--repeats 21]

Both variants share validation, plane removal, clustering and the box frame; they differ in the slicing and
the per-candidate descriptors: ours sorts the points once and reduces every bin with ``np.maximum.reduceat``
and fits all candidates' quadratics in one batched solve, the baseline masks the cloud once per slice and
fits each candidate with ``np.polyfit`` in a Python loop. The two must give the same widths. Runs on one core
(BLAS/OpenMP threads = 1, process pinned to one CPU where the OS allows). Prints a table and writes
``features_speed.json``. For scale: paper 003 reports ~1.5 s for its visual grasp pipeline.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from graspprim.features import synthetic as syn  # noqa: E402
from graspprim.features.cloud_io import check_points  # noqa: E402
from graspprim.features.config import SelectionConfig  # noqa: E402
from graspprim.features.descriptors import relative_position, smoothness  # noqa: E402
from graspprim.features.object_frame import object_frame  # noqa: E402
from graspprim.features.segmentation import segment_object  # noqa: E402
from graspprim.features.selection import rank_in_frame, select_grasps  # noqa: E402
from graspprim.features.width_profile import width_profiles  # noqa: E402

N_POINTS = 100_000
CAMERA = np.array([0.25, -0.45, 0.6])


def make_cloud(seed: int = 0) -> np.ndarray:
    """Table + single-view 80 x 50 x 160 mm box with 1 mm noise, exactly 100k points (m)."""
    rng = np.random.default_rng(seed)
    points, normals = syn.box_surface((0.08, 0.05, 0.16), 120_000, rng)
    visible = points[syn.visible_from(points, normals, CAMERA)][:45_000]
    scene = syn.with_table(visible, N_POINTS - visible.shape[0], rng)
    return scene + rng.normal(scale=0.001, size=scene.shape)


def shared_prefix(points: np.ndarray, config: SelectionConfig):
    """The stages both variants share: validation, plane removal, clustering, box frame."""
    points = check_points(points, min_points=config.min_points)
    up_world = np.asarray(config.up_world, dtype=float)
    seg = segment_object(points, up_world, config.segmentation, min_points=config.min_points)
    up = seg.plane.normal if seg.plane is not None else up_world
    frame = object_frame(seg.points_object, up, seg.plane.offset if seg.plane is not None else None)
    return seg, frame, up


def naive_select(points: np.ndarray, config: SelectionConfig) -> list[tuple[float, float, str]]:
    """Same result as select_grasps, with per-slice boolean masks and per-candidate fits in Python loops.

    Returns:
        ``(score, width, primitive)`` per feasible candidate, best first.
    """
    seg, frame, _ = shared_prefix(points, config)
    return naive_stage(seg, frame, config)


def naive_stage(seg, frame, config: SelectionConfig) -> list[tuple[float, float, str]]:
    """The baseline's slicing, descriptors and ranking (the counterpart of ``rank_in_frame``)."""
    p = frame.points_object_from_world(seg.points_object)
    hand, rule = config.hand, config.primitive_rule
    z_top = 0.5 * frame.extents[2]
    length = frame.extents[2]
    interval = config.slice_interval
    n_cand = max(1, int(np.floor(length / interval + 0.5)))
    per_slice = max(1, int(round(interval / config.fine_step)))
    per_slice = max(per_slice, int(np.ceil(config.min_profile_bins * interval / length - 1e-9)))
    step = interval / per_slice
    n_fine = max(int(np.floor(length / step + 0.5)), 1)
    depth = z_top - p[:, 2]
    out = []
    for k in (0, 1):
        fine_z, fine_w, fine_of = [], [], []
        for b in range(n_fine):  # one boolean mask over the whole cloud per slice
            lo, hi = b * step, (b + 1) * step
            mask = (depth >= lo) & (depth < hi) if b < n_fine - 1 else depth >= lo
            if b == 0:
                mask |= depth < 0
            centre = z_top - (b + 0.5) * step if b < n_fine - 1 else 0.5 * (z_top - b * step - z_top)
            fine_z.append(centre)
            fine_of.append(min(b // per_slice, n_cand - 1))
            if mask.any():
                values = np.sort(np.abs(p[mask, k]))
                rank = values.shape[0] - 1 - int(np.round(config.width_trim * values.shape[0]))
                fine_w.append(2 * values[rank])
            else:
                fine_w.append(np.nan)
        fine_z, fine_w, fine_of = np.array(fine_z), np.array(fine_w), np.array(fine_of)
        seen = np.isfinite(fine_w)
        measured = fine_w.copy()
        fine_w[~seen] = np.interp(-fine_z[~seen], -fine_z[seen], fine_w[seen])
        s, _, _ = smoothness(fine_z, fine_w, z_top, length, config.harmonics, config.smoothness_threshold,
                             config.smoothness_margin)  # fmt: skip
        for i in range(n_cand):  # one fit per candidate
            z_i = max(z_top - (i + 0.5) * interval, -z_top) if i == n_cand - 1 else z_top - (i + 0.5) * interval
            mine = (fine_of == i) & seen
            width = measured[mine].max() if mine.any() else np.interp(-z_i, -fine_z, fine_w)
            z_high = min(z_i + hand.finger_length, z_top)
            inside = (fine_z >= z_i - step / 2) & (fine_z <= z_high + step / 2)
            zs, ws = fine_z[inside], fine_w[inside]
            coeffs = np.polyfit(zs, ws, 2) if zs.shape[0] >= 3 else np.array([0.0, 0.0, ws.mean()])
            grid = np.array([z_i, z_high])
            vertex = -coeffs[1] / (2 * coeffs[0]) if coeffs[0] != 0 else np.inf
            if z_i < vertex < z_high:
                grid = np.append(grid, vertex)
            m = np.polyval(coeffs, grid).max()
            c = 1 - 4 * (m / hand.open_distance - 0.5) ** 2
            h = float(relative_position(np.array([z_i]), 0.0, z_top)[0])
            if width >= hand.open_distance - config.open_clearance:
                continue
            out.append((config.alpha * s + config.beta * c + config.gamma * h, float(width),
                        rule.classify(width, frame.extents[2])))  # fmt: skip
    out.sort(key=lambda t: (-t[0], t[1]))
    return out


def _median_ms(fn, repeats: int) -> tuple[float, list[float]]:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(1000 * (time.perf_counter() - start))
    return float(np.median(times)), times


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark, print the table, write the JSON; returns the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    parser.add_argument("--repeats", type=int, default=21)
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        except OSError:
            pass
    points, config = make_cloud(), SelectionConfig()
    ours = select_grasps(points, config)
    naive = naive_select(points, config)
    ours_widths = sorted(round(c.width, 9) for c in ours.candidates)
    assert ours_widths == sorted(round(w, 9) for _, w, _ in naive), "baseline and ours disagree on widths"
    ours_scores = np.sort([c.score for c in ours.candidates])
    assert np.allclose(ours_scores, np.sort([t[0] for t in naive]), atol=1e-4), "baseline and ours disagree on scores"

    ours_ms, ours_times = _median_ms(lambda: select_grasps(points, config), args.repeats)
    naive_ms, naive_times = _median_ms(lambda: naive_select(points, config), args.repeats)
    seg, frame, up = shared_prefix(points, config)
    p = frame.points_object_from_world(seg.points_object)
    stage_ours, _ = _median_ms(
        lambda: width_profiles(p, frame.extents, config.slice_interval, config.fine_step, config.min_profile_bins,
                               config.width_trim), args.repeats)  # fmt: skip
    prefix_ms, _ = _median_ms(lambda: shared_prefix(points, config), args.repeats)
    ours_after, _ = _median_ms(lambda: rank_in_frame(seg, frame, up, config), args.repeats)
    naive_after, _ = _median_ms(lambda: naive_stage(seg, frame, config), args.repeats)
    results = {
        "n_points": int(points.shape[0]),
        "n_object_points": int(seg.points_object.shape[0]),
        "n_candidates": len(ours.candidates),
        "repeats": args.repeats,
        "ours_median_ms": ours_ms,
        "naive_median_ms": naive_ms,
        "ratio_naive_over_ours": naive_ms / ours_ms,
        "ours_slicing_only_median_ms": stage_ours,
        "shared_prefix_median_ms": prefix_ms,
        "ours_slicing_descriptors_ranking_median_ms": ours_after,
        "naive_slicing_descriptors_ranking_median_ms": naive_after,
        "ratio_slicing_descriptors_ranking": naive_after / max(ours_after, 1e-9),
        "target_ms": 50.0,
        "meets_target": ours_ms <= 50.0,
        "paper_003_visual_pipeline_ms": 1500.0,
        "ours_times_ms": ours_times,
        "naive_times_ms": naive_times,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cpus_used": 1,
    }
    print(f"{N_POINTS} points -> {len(ours.candidates)} ranked candidates, median of {args.repeats}, one core")
    print(f"{'variant':24s} {'end to end ms':>14s} {'ratio':>7s} {'slicing+descriptors ms':>23s} {'ratio':>7s}")
    for name, total, after in [("ours (vectorised)", ours_ms, ours_after), ("naive per-slice loop", naive_ms,
                                                                             naive_after)]:  # fmt: skip
        print(f"{name:24s} {total:14.1f} {total / ours_ms:7.2f} {after:23.1f} {after / max(ours_after, 1e-9):7.2f}")
    print(f"(shared segmentation + frame: {prefix_ms:.1f} ms; ours' slicing alone {stage_ours:.1f} ms; "
          "target <= 50 ms end to end; paper 003 pipeline ~1500 ms)")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "features_speed.json").write_text(json.dumps(results, indent=2) + "\n")
    return results


if __name__ == "__main__":
    main()
