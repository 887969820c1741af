"""The cross-validation report: every model on both splits, outcome rates, learning curve, metrics.json.

:func:`build_report` runs the models of the registry through :mod:`graspprim.models.evaluation.cv` and scores them with
:mod:`graspprim.models.evaluation.metrics`; :func:`write_report` writes ``metrics.json``, the PNGs
(:mod:`graspprim.models.evaluation.plots`) and one self-contained HTML page (:mod:`graspprim.models.evaluation.html`).
The paper's Table III is a reference row throughout.

Beside the paper-label (``stop``) metrics, which are unchanged, every model also gets a *hold-ability policy*
row per split (:mod:`graspprim.models.evaluation.hold_policy`): the same estimator trained on ``outcome == 1``, stopping
at the first group with P(hold) >= tau, tau tuned inside each training set; stored as
``metrics["models"][model][split]["hold_policy"]``.

Input sets (:mod:`graspprim.models.inputs`): the report runs every model once per input set of
``ReportConfig.inputs`` (default: every set the groups support -- ``paper``, and ``paper+load`` when the table
has ``L_Nm``), each with its own design matrix, ceiling and hold-ability policy, so the page shows them side by
side. ``metrics["by_inputs"][inputs]`` holds each set's ``models`` and ``ceiling``; the top-level ``models`` and
``ceiling`` are those of the first set (``paper`` by default), exactly as before input sets existed.

Several datasets (a ``dataset`` column, :func:`graspprim.models.sources.load_groups`): every pooled out-of-fold
result is also scored per dataset (``per_dataset`` beside each entry), the oracle bounds are given per dataset,
and ``leave_dataset_out`` (train on the other datasets, test on one) joins the splits.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from graspprim.models.evaluation.ceiling import memoryless_ceiling
from graspprim.models.evaluation.cv import (
    DATASET_SPLIT,
    OutOfFold,
    check_groups,
    cross_val_predict,
    hold_rate_threshold,
    n_datasets,
    split_folds,
    splits_for,
)
from graspprim.models.evaluation.hold_policy import CONFIRM_FRAMES, TAU_GRID, cross_val_hold, hold_policy_scores
from graspprim.models.evaluation.metrics import (
    PAPER_TABLE_III,
    REPORT_TARGETS,
    ConfusionTable,
    binary_metrics,
    confirm_decisions,
    first_stop_outcomes,
    outcome_rates,
)
from graspprim.models.inputs import available_inputs, binned_load_for, check_inputs, describe

__all__ = ["InputSetRun", "ReportConfig", "ReportResult", "build_report", "paper_reference", "planned_steps",
           "write_report"]

Progress = Callable[[str], None]
"""Called with a short description after each fitted fold."""


@dataclass(frozen=True)
class ReportConfig:
    """What the report runs.

    Attributes:
        models: Registry names, in report order.
        seed: Seed of fold shuffling and of every model.
        folds: Folds of the episode-grouped split (the paper's 10).
        object_folds: Folds of objects in the leave-objects-out split.
        history: Previous groups appended to each row of X.
        temporal_epochs: ``max_epochs`` given to models that have that parameter (the GRU), to bound runtime.
        learning_fractions: Fractions of the training episodes of the learning curve.
        learning_folds: Folds of the grouped split the learning curve averages over (the first ones).
        tune_models: Models that also get a decision threshold tuned for the stop-at-first-positive hold rate,
            inside each training set (:func:`~graspprim.models.evaluation.cv.hold_rate_threshold`).
        inner_folds: Inner folds of that tuning (and of the hold-ability policy's tau).
        hold_policy: Also run every model on the hold-ability target (:mod:`graspprim.models.evaluation.hold_policy`).
        tau_grid: Candidate tau of the hold-ability policy.
        inputs: Input sets to run, first one primary (``None``: every set the groups support,
            :func:`graspprim.models.inputs.available_inputs`).
    """

    models: tuple[str, ...] = ("dt", "rf", "hgb", "logreg", "temporal")
    seed: int = 0
    folds: int = 10
    object_folds: int = 5
    history: int = 8
    temporal_epochs: int = 8
    learning_fractions: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0)
    learning_folds: int = 3
    tune_models: tuple[str, ...] = ("dt", "rf", "hgb", "logreg")
    inner_folds: int = 2
    hold_policy: bool = True
    tau_grid: tuple[float, ...] = TAU_GRID
    inputs: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if not self.models:
            raise ValueError("ReportConfig.models is empty")
        if self.inputs is not None:
            if not self.inputs:
                raise ValueError("ReportConfig.inputs is empty; use None for every set the dataset supports")
            for name in self.inputs:
                check_inputs(name)
        if self.folds < 2 or self.object_folds < 2:
            raise ValueError(f"folds and object_folds must be >= 2, got {self.folds} and {self.object_folds}")
        if any(not 0 < f <= 1 for f in self.learning_fractions):
            raise ValueError(f"learning_fractions must lie in (0, 1], got {self.learning_fractions}")

    def inputs_for(self, groups: pd.DataFrame) -> tuple[str, ...]:
        """The input sets run on ``groups`` (``inputs``, or every set the table supports)."""
        return tuple(self.inputs) if self.inputs is not None else available_inputs(groups)


@dataclass
class InputSetRun:
    """The cross-validation of one input set.

    Attributes:
        inputs: The input set.
        oof: Out-of-fold paper-label decisions keyed ``(model, split)``.
        hold_oof: Out-of-fold P(hold) of the hold-ability policy keyed ``(model, split)``.
        tree: The decision tree fitted on all groups with this set's inputs, or ``None`` without ``dt``.
        feature_names: Names of that tree's input columns.
    """

    inputs: str
    oof: dict[tuple[str, str], OutOfFold] = field(default_factory=dict)
    hold_oof: dict[tuple[str, str], OutOfFold] = field(default_factory=dict)
    tree: Any = None
    feature_names: list[str] = field(default_factory=list)


@dataclass
class ReportResult:
    """Everything the writers need.

    Attributes:
        config: The configuration run.
        groups: The checked groups table (episode/group order).
        oof: Out-of-fold decisions keyed ``(model, split)``.
        metrics: The JSON-ready dictionary (see :func:`build_report`).
        learning: Learning-curve rows (model, fraction, n_train_episodes, metrics...).
        tree: The decision tree fitted on all groups (for drawing), or ``None`` without ``dt``.
        feature_names: Names of the tree's input columns.
        hold_oof: Out-of-fold P(hold) of the hold-ability policy keyed ``(model, split)`` (empty without it).
        inputs: The input sets run; ``oof``, ``hold_oof``, ``tree`` and ``metrics["models"]`` are the first's.
        splits: The splits run (``leave_dataset_out`` added with several datasets).
        by_inputs: Each input set's run, keyed by its name.
    """

    config: ReportConfig
    groups: pd.DataFrame
    oof: dict[tuple[str, str], OutOfFold]
    metrics: dict[str, Any]
    learning: pd.DataFrame
    tree: Any = None
    feature_names: list[str] = field(default_factory=list)
    hold_oof: dict[tuple[str, str], OutOfFold] = field(default_factory=dict)
    inputs: tuple[str, ...] = ("paper",)
    splits: tuple[str, ...] = ("grouped_kfold", "leave_objects_out")
    by_inputs: dict[str, InputSetRun] = field(default_factory=dict)


def paper_reference() -> dict[str, Any]:
    """The paper's Table III and what it implies (its quoted 92.74 / 97.84 % are PPV and NPV)."""
    t = PAPER_TABLE_III
    return {"confusion": t.to_dict(), **t.rates(), "roc_auc": None,
            "quoted_tpr_tnr_percent": [92.74, 97.84],
            "note": ("The paper's quoted 'true positive rate' 92.74 % = 537/579 and 'true negative rate' "
                     "97.84 % = 2498/2553 are row ratios of its table, i.e. precision (PPV) and NPV; its recall "
                     f"(TPR) is 537/592 = {100 * t.recall:.1f} % and its specificity (TNR) 2498/2540 = "
                     f"{100 * t.specificity:.1f} %.")}


def planned_steps(config: ReportConfig, groups: pd.DataFrame) -> int:
    """Number of ``progress`` calls :func:`build_report` makes (folds of every split and input set, twice with
    the hold-ability policy, + learning-curve fits of the first input set)."""
    n_objects = int(groups["object"].nunique()) if "object" in groups else 0
    n_folds = config.folds + (min(config.object_folds, n_objects) if n_objects >= 2 else 0)
    if n_datasets(groups) >= 2:
        n_folds += n_datasets(groups)
    per_model = n_folds * (2 if config.hold_policy else 1) * len(config.inputs_for(groups))
    learners = [m for m in config.models if m != "temporal"]
    return len(config.models) * per_model + len(learners) * len(config.learning_fractions) * config.learning_folds


def _default_factory(name: str, config: ReportConfig, inputs: str = "paper") -> Callable[[], Any]:
    from graspprim.models.registry import make_estimator

    def make() -> Any:
        est = make_estimator(name, seed=config.seed, inputs=inputs)
        if "max_epochs" in est.get_params():
            est.set_params(max_epochs=config.temporal_epochs)
        return est

    return make


def _scores(oof: OutOfFold, groups: pd.DataFrame) -> dict[str, Any]:
    table = ConfusionTable.from_predictions(oof.y_true, oof.y_pred)
    out: dict[str, Any] = binary_metrics(oof.y_true, oof.y_pred, oof.y_score)
    out["confusion"] = table.to_dict()
    per_fold = []
    for k in np.unique(oof.fold):
        m = oof.fold == k
        per_fold.append(ConfusionTable.from_predictions(oof.y_true[m], oof.y_pred[m]).rates())
    out["per_fold_std"] = {name: float(np.nanstd([f[name] for f in per_fold])) for name in ("recall", "specificity")}
    out["n_folds"] = len(per_fold)
    out["fit_seconds"] = float(sum(oof.fit_seconds))
    out["outcome_rates"] = outcome_rates(first_stop_outcomes(groups, oof.y_pred))
    if oof.y_pred_tuned is not None:
        tuned: dict[str, Any] = binary_metrics(oof.y_true, oof.y_pred_tuned, oof.y_score)
        tuned["thresholds"] = list(oof.thresholds)
        tuned["confusion"] = ConfusionTable.from_predictions(oof.y_true, oof.y_pred_tuned).to_dict()
        tuned["outcome_rates"] = outcome_rates(first_stop_outcomes(groups, oof.y_pred_tuned))
        tuned["objective"] = "stop-at-first-positive hold rate, inner episode folds of each training set"
        out["tuned"] = tuned
    return out


def _learning_curve(groups: pd.DataFrame, X_of: Callable[[str], np.ndarray], y: np.ndarray, config: ReportConfig,
                    factories: dict[str, Callable[[], Any]], progress: Progress | None) -> pd.DataFrame:
    folds = split_folds(groups, "grouped_kfold", config.folds, config.seed)[: config.learning_folds]
    episode = groups["episode_index"].to_numpy()
    rng = np.random.default_rng(config.seed)
    rows = []
    for name, make in factories.items():
        X = X_of(name)
        for frac in config.learning_fractions:
            pooled, n_train = ConfusionTable(0, 0, 0, 0), []
            for train, test in folds:
                eps = np.unique(episode[train])
                keep = rng.permutation(eps)[: max(2, int(round(frac * len(eps))))]
                sub = train[np.isin(episode[train], keep)]
                if y[sub].sum() == 0:
                    continue
                est = make().fit(X[sub], y[sub])
                pooled = pooled + ConfusionTable.from_predictions(y[test], est.predict(X[test]))
                n_train.append(len(keep))
                if progress is not None:
                    progress(f"learning curve {name} {frac:.0%}")
            rows.append({"model": name, "fraction": frac, "n_train_episodes": float(np.mean(n_train or [0])),
                         **pooled.rates()})
    return pd.DataFrame(rows)


def _subset_scores(entry: dict[str, Any], oof: OutOfFold, groups: pd.DataFrame, rows: np.ndarray) -> dict[str, Any]:
    """Paper-label rates and stop-at-first-positive outcomes of ``oof`` restricted to ``rows`` (one dataset)."""
    table = ConfusionTable.from_predictions(oof.y_true[rows], oof.y_pred[rows])
    sub = groups.iloc[rows]
    out: dict[str, Any] = {**table.rates(), "confusion": table.to_dict(), "n_groups": int(len(rows)),
                           "outcome_rates": outcome_rates(first_stop_outcomes(sub, oof.y_pred[rows]))}
    if "hold_policy" in entry and oof.y_pred_tuned is not None:
        out["hold_policy"] = {"outcome_rates": outcome_rates(first_stop_outcomes(sub, oof.y_pred_tuned[rows]))}
    return out


def _oracle(groups: pd.DataFrame) -> dict[str, Any]:
    return {"first_hold": outcome_rates(first_stop_outcomes(groups, (groups["outcome"] == 1).to_numpy())),
            "stop_label": outcome_rates(first_stop_outcomes(groups, groups["stop"].to_numpy())),
            "close_fully": outcome_rates(first_stop_outcomes(groups, np.zeros(len(groups), np.int64)))}


def _run_inputs(groups: pd.DataFrame, config: ReportConfig, inputs: str, splits: tuple[str, ...],
                folds: dict[str, list], factories: dict[str, Callable[[], Any]] | None, progress: Progress | None,
                learning_models: Sequence[str] | None, primary: bool) -> tuple[InputSetRun, dict[str, Any], Any]:
    """Every model of ``config`` on every split with one input set; returns (run, models metrics, learning)."""
    from graspprim.models.features import design_matrix, feature_names

    matrices: dict[bool, np.ndarray] = {}

    def X_of(name: str) -> np.ndarray:
        binned = binned_load_for(name) if inputs != "paper" else False
        if binned not in matrices:
            X, _, episode = design_matrix(groups, history=config.history, inputs=inputs, binned_load=binned)
            if len(X) != len(groups) or not np.array_equal(episode, groups["episode_index"].to_numpy()):
                raise RuntimeError("design_matrix rows are not in the groups table's episode/group order")
            matrices[binned] = X
        return matrices[binned]

    y = groups["stop"].to_numpy(np.int64)
    makers = factories or {name: _default_factory(name, config, inputs) for name in config.models}
    missing = [m for m in config.models if m not in makers]
    if missing:
        raise KeyError(f"no estimator factory for {missing}")
    tag = "" if inputs == "paper" else f" [{inputs}]"
    run = InputSetRun(inputs=inputs)
    models: dict[str, dict[str, Any]] = {}
    several = n_datasets(groups) >= 2
    names = groups["dataset"].astype(str).to_numpy() if several else None
    for name in config.models:
        X = X_of(name)
        for split in splits:
            tick = (lambda n=name, s=split: progress(f"{n}{tag} {s}")) if progress else None
            tune = None
            if name in config.tune_models:
                def tune(train: np.ndarray, make: Callable[[], Any] = makers[name], X: np.ndarray = X) -> float:
                    return hold_rate_threshold(make, X, y, groups, train, config.seed, config.inner_folds)
            oof = cross_val_predict(name, makers[name], X, y, folds[split], split, on_fold=tick, tune=tune)
            run.oof[name, split] = oof
            entry = _scores(oof, groups)
            entry["inputs"] = inputs
            models.setdefault(name, {})[split] = entry
            hold_oof = None
            if config.hold_policy:
                hold_oof = cross_val_hold(name, makers[name], X, groups, folds[split], split, config.seed,
                                          config.inner_folds, config.tau_grid,
                                          on_fold=(lambda n=name, s=split: progress(f"{n}{tag} {s} hold"))
                                          if progress else None)
                run.hold_oof[name, split] = hold_oof
                entry["hold_policy"] = hold_policy_scores(hold_oof, groups, config.tau_grid)
                entry["hold_policy"]["inputs"] = inputs
            if several:
                per = {}
                for d in pd.unique(names):
                    rows = np.flatnonzero(names == d)
                    per[str(d)] = _subset_scores(entry, oof, groups, rows)
                    if hold_oof is not None:
                        sub = groups.iloc[rows]
                        per[str(d)]["hold_policy"] = {"outcome_rates": outcome_rates(first_stop_outcomes(
                            sub, confirm_decisions(sub, hold_oof.y_pred_tuned[rows], CONFIRM_FRAMES)))}
                entry["per_dataset"] = per
    learning = pd.DataFrame()
    if primary:
        learn_names = [m for m in (learning_models if learning_models is not None else config.models)
                       if m != "temporal" and m in makers]
        learning = _learning_curve(groups, X_of, y, config, {m: makers[m] for m in learn_names}, progress)
    if "dt" in makers:
        fitted = makers["dt"]().fit(X_of("dt"), y)
        run.tree = fitted.steps[-1][1] if hasattr(fitted, "steps") else fitted
        width = getattr(run.tree, "n_features_in_", X_of("dt").shape[1])
        run.feature_names = feature_names(config.history, inputs, binned_load_for("dt"))[:width]
    return run, models, learning


def build_report(groups: pd.DataFrame, config: ReportConfig | None = None,
                 factories: dict[str, Callable[[], Any]] | None = None, progress: Progress | None = None,
                 learning_models: Sequence[str] | None = None) -> ReportResult:
    """Cross-validate every model on every split and input set and gather the report's numbers.

    Args:
        groups: Paper-style groups (:func:`graspprim.dataset.groups.groups_view`), optionally from several
            datasets (a ``dataset`` column, :func:`graspprim.models.sources.load_groups`) and with the servo
            load ``L_Nm`` (for the ``paper+load`` input set).
        config: What to run (defaults to :class:`ReportConfig`).
        factories: Zero-argument estimator factories by model name, used for every input set; default: the
            registry's ``make_estimator(name, seed, inputs)``.
        progress: Called after each fitted fold.
        learning_models: Models of the learning curve (default: every memoryless model, i.e. all but
            ``temporal``); the curve uses the first input set.

    Returns:
        The result; ``metrics`` holds ``{"dataset": {...}, "config": {...}, "paper_table_iii": {...},
        "oracle": {...}, "inputs": [...], "by_inputs": {inputs: {"description", "ceiling", "models"}},
        "models": {model: {split: {recall, specificity, precision, npv, f1, balanced_accuracy, roc_auc,
        confusion, outcome_rates, inputs, ..., hold_policy: {outcome_rates, tau, tau_per_fold, roc_auc, ...},
        per_dataset (several datasets)}}}, "ceiling": {...}}`` (``models`` and ``ceiling`` of the first input
        set), and with several datasets ``"datasets": {name: {n_groups, n_episodes, n_objects, oracle}}``.

    Raises:
        DatasetColumnsError: a needed column is missing (``L_Nm`` for ``paper+load``), mistyped, or there are
            no positives.
    """
    config = config or ReportConfig()
    groups = check_groups(groups)
    sets = config.inputs_for(groups)
    splits = splits_for(groups)
    folds = {split: split_folds(groups, split, config.folds if split == "grouped_kfold" else config.object_folds,
                                config.seed) for split in splits}
    y = groups["stop"].to_numpy(np.int64)
    runs: dict[str, InputSetRun] = {}
    by_inputs: dict[str, dict[str, Any]] = {}
    learning = pd.DataFrame()
    recalls = (REPORT_TARGETS["dt_recall"], REPORT_TARGETS["best_recall"])
    for k, inputs in enumerate(sets):
        run, models, learn = _run_inputs(groups, config, inputs, splits, folds, factories, progress,
                                         learning_models, primary=k == 0)
        runs[inputs] = run
        if k == 0:
            learning = learn
        by_inputs[inputs] = {"description": describe(inputs),
                             "ceiling": memoryless_ceiling(groups, recalls, inputs=inputs), "models": models}
    primary = runs[sets[0]]
    metrics = {
        "dataset": {"n_groups": len(groups), "n_episodes": int(groups["episode_index"].nunique()),
                    "n_objects": int(groups["object"].nunique()), "n_positive": int(y.sum()),
                    "episodes_without_positive": int((groups.groupby("episode_index")["stop"].max() == 0).sum())},
        "config": {"models": list(config.models), "seed": config.seed, "folds": config.folds,
                   "object_folds": len(folds.get("leave_objects_out", [])), "history": config.history,
                   "temporal_epochs": config.temporal_epochs, "tune_models": list(config.tune_models),
                   "inner_folds": config.inner_folds, "hold_policy": config.hold_policy,
                   "tau_grid": list(config.tau_grid), "inputs": list(sets), "splits": list(splits)},
        "paper_table_iii": paper_reference(),
        "ceiling": by_inputs[sets[0]]["ceiling"],
        "oracle": _oracle(groups),
        "inputs": list(sets),
        "by_inputs": by_inputs,
        "models": by_inputs[sets[0]]["models"],
    }
    if DATASET_SPLIT in splits:
        names = groups["dataset"].astype(str)
        metrics["datasets"] = {
            str(d): {"n_groups": int((names == d).sum()), "n_episodes": int(part["episode_index"].nunique()),
                     "n_objects": int(part["object"].nunique()), "n_positive": int(part["stop"].sum()),
                     "oracle": _oracle(part)}
            for d, part in ((d, groups[names.to_numpy() == d]) for d in pd.unique(names.to_numpy()))}
    return ReportResult(config=config, groups=groups, oof=primary.oof, metrics=metrics, learning=learning,
                        tree=primary.tree, feature_names=list(primary.feature_names), hold_oof=primary.hold_oof,
                        inputs=tuple(sets), splits=tuple(splits), by_inputs=runs)


def _json_ready(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_report(result: ReportResult, out: Path, runtime_s: float | None = None) -> dict[str, Path]:
    """Write ``metrics.json``, the PNGs and ``index.html`` into ``out``.

    Args:
        result: What :func:`build_report` returned.
        out: Output folder (created).
        runtime_s: Wall time to record in the JSON and page.

    Returns:
        Paths by name: ``metrics``, ``html`` and one per PNG.
    """
    from graspprim.models.evaluation.html import render_html
    from graspprim.models.evaluation.plots import write_plots

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if runtime_s is not None:
        result.metrics["runtime_s"] = float(runtime_s)
    result.metrics["created_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    pngs = write_plots(result, out)
    metrics_path = out / "metrics.json"
    metrics_path.write_text(json.dumps(_json_ready(result.metrics), indent=2, allow_nan=False))
    html_path = out / "index.html"
    html_path.write_text(render_html(result, pngs), encoding="utf-8")
    return {"metrics": metrics_path, "html": html_path, **pngs}
