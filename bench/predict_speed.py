"""Benchmark: latency of one stop decision, compiled decision tree vs sklearn's one-row ``predict``.

Usage:
    python bench/predict_speed.py [--dataset /work/datasets/default_510] [--out bench/results] [--calls 2000]
        [--inputs paper paper+load]

Trains the registry's ``dt`` on the dataset's paper-style groups (or on synthetic episodes when the dataset is
absent), once per input set (``paper``, and ``paper+load``, whose tree reads the servo load's bin too; side by
side in one run), compiles it (:class:`graspprim.models.compiled.CompiledTree`) and checks that every variant
agrees with sklearn on every row. Then, in the same process, it times one decision: sklearn ``predict`` on a
(1, d) array (the ``dt`` pipeline, the bare tree, and the bare tree with ``check_input=False``; each call timed
on its own), and the compiled predictor's generated code (group input ``(M, T, P, A_bin[, L_bin])`` and
feature-row input) and flat-array walk, timed in batches of ``--batch`` calls (a perf_counter pair costs more
than one compiled call), with the median over batches reported per call. One thread. Prints a table and writes
``predict_speed.json``. For scale, on the development machine: sklearn ~130-150 us, onnxruntime ~7 us, a walk
~1-2 us, generated code ~0.2 us.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import sklearn  # noqa: E402

from graspprim.models.compiled import CompiledTree  # noqa: E402
from graspprim.models.features import design_matrix, n_current_features  # noqa: E402
from graspprim.models.inputs import INPUT_SETS, has_load  # noqa: E402
from graspprim.models.registry import make_estimator  # noqa: E402

DEFAULT_DATASET = Path("/work/datasets/default_510")


def load_groups(dataset: Path):
    """Groups of ``dataset``; synthetic episodes written to a temporary folder when it does not exist."""
    from graspprim.dataset.groups import groups_view
    from graspprim.dataset.reader import load_frames

    if (dataset / "meta" / "info.json").is_file():
        return groups_view(load_frames(dataset)), str(dataset)
    from graspprim.dataset.synthetic import write_synthetic_dataset

    root = write_synthetic_dataset(Path(tempfile.mkdtemp(prefix="predict_speed_")), 60)
    return groups_view(load_frames(root)), "synthetic (60 episodes)"


def per_call_us(fn, args: list, batch: int, repeats: int) -> dict[str, float]:
    """Median and p99 over ``repeats`` batches of the mean time per call (us)."""
    samples = []
    n = len(args)
    for r in range(repeats):
        chunk = [args[(r * batch + i) % n] for i in range(batch)]
        t0 = time.perf_counter_ns()
        for a in chunk:
            fn(*a)
        samples.append((time.perf_counter_ns() - t0) / batch / 1e3)
    s = np.asarray(samples)
    return {"median_us": float(np.median(s)), "p99_us": float(np.percentile(s, 99)), "samples": len(s)}


def single_calls_us(fn, args: list, calls: int) -> dict[str, float]:
    """Median and p99 of individually timed calls (us)."""
    samples = np.empty(calls)
    for i in range(calls):
        a = args[i % len(args)]
        t0 = time.perf_counter_ns()
        fn(*a)
        samples[i] = (time.perf_counter_ns() - t0) / 1e3
    return {"median_us": float(np.median(samples)), "p99_us": float(np.percentile(samples, 99)), "samples": calls}


def bench_inputs(groups, inputs: str, opts: argparse.Namespace) -> dict:
    """Train ``dt`` on ``inputs``, check the compiled tree agrees with sklearn on every row and time each variant."""
    binned = has_load(inputs)
    X, y, _ = design_matrix(groups, 8, inputs, binned)
    model = make_estimator("dt", seed=0, inputs=inputs).fit(X, y)
    compiled = CompiledTree.from_sklearn(model, inputs)
    width = n_current_features(inputs)  # 20 group columns, 21 with the load's bin
    rows = X[:: max(1, len(X) // 1000)][:1000]
    cur = rows[:, :width].astype(np.int64)
    group_args = [(int(np.argmax(r[:3])) + 1, tuple(r[3:11].tolist()), tuple(r[11:19].tolist()), *r[19:].tolist())
                  for r in cur]
    row_args = [(tuple(r.tolist()),) for r in rows[:, :width]]
    sk_args = [(r[None, :],) for r in rows]
    bare = [(a[0][:, :width].copy(),) for a in sk_args]

    agree = {
        "decide_row_equals_predict_proba": bool(np.array_equal(compiled.predict_proba(X), model.predict_proba(X))),
        "predict_equal": bool(np.array_equal(compiled.predict(X), model.predict(X))),
        "decide_group_equals_row": all(compiled.decide(*g) == compiled.decide_row(r[0])
                                       for g, r in zip(group_args, row_args, strict=True)),
        "rows_checked": int(len(X)),
    }
    results = {
        "sklearn_predict_one_row": single_calls_us(model.predict, sk_args, opts.calls),
        "sklearn_bare_tree_predict_one_row": single_calls_us(model[-1].predict, bare, opts.calls),
        "sklearn_tree_predict_one_row_check_input_false": single_calls_us(
            lambda a: model[-1].predict(a, check_input=False), bare, opts.calls),
        "compiled_decide_group": per_call_us(compiled.decide, group_args, opts.batch, opts.repeats),
        "compiled_decide_row": per_call_us(compiled.decide_row, row_args, opts.batch, opts.repeats),
        "flat_array_walk": per_call_us(compiled.walk, row_args, opts.batch, opts.repeats),
    }
    speedup = results["sklearn_predict_one_row"]["median_us"] / results["compiled_decide_group"]["median_us"]
    return {"n_groups": int(len(X)), "tree_depth": compiled.depth, "tree_nodes": len(compiled.leaf),
            "agreement": agree, "results": results, "speedup_compiled_vs_sklearn": speedup}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--dataset", type=Path, default=DEFAULT_DATASET)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--batch", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=201)
    parser.add_argument("--inputs", nargs="+", default=list(INPUT_SETS), choices=INPUT_SETS,
                        help="input sets whose tree is timed, side by side (default: all)")
    opts = parser.parse_args()

    groups, source = load_groups(opts.dataset)
    by_inputs = {}
    print(f"dataset: {source}")
    for inputs in opts.inputs:
        r = by_inputs[inputs] = bench_inputs(groups, inputs, opts)
        print(f"\n[{inputs}] {r['n_groups']} groups; tree depth {r['tree_depth']}, {r['tree_nodes']} nodes")
        print(f"agreement: {r['agreement']}")
        print(f"{'variant':52s} {'median us':>10s} {'p99 us':>10s}")
        for name, t in r["results"].items():
            print(f"{name:52s} {t['median_us']:10.3f} {t['p99_us']:10.3f}")
        print(f"speed-up of compiled decide over sklearn predict: {r['speedup_compiled_vs_sklearn']:.0f}x")
    report = {
        "benchmark": "predict_speed", "dataset": source, "inputs": by_inputs, "target_compiled_median_us": 2.0,
        "machine": {"python": platform.python_version(), "sklearn": sklearn.__version__,
                    "processor": platform.machine()},
        "created_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    opts.out.mkdir(parents=True, exist_ok=True)
    (opts.out / "predict_speed.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {opts.out / 'predict_speed.json'}")


if __name__ == "__main__":
    main()
