"""Grouped cross-validation of the stop decision: out-of-fold predictions per model and split.

Two splits, both by whole executions (frames of one execution never straddle train and test):

* ``grouped_kfold`` -- the paper's protocol (ten folds, each training set holding ~90 % of the positive and of
  the negative groups) done with :class:`~sklearn.model_selection.StratifiedGroupKFold` over episodes,
  shuffled by the seed;
* ``leave_objects_out`` -- :class:`~sklearn.model_selection.GroupKFold` over object names (five folds of
  objects by default), which measures generalisation to objects never seen in training;
* ``leave_dataset_out`` -- with groups from two or more datasets (the ``dataset`` column of
  :func:`graspprim.models.sources.load_groups`), one fold per dataset: train on the others, test on it (e.g.
  simulation -> a real hand's recordings). :func:`splits_for` adds it when the table has several datasets.

Each model is fitted once per fold on the training rows and predicts the held-out rows; the pooled
out-of-fold decisions feed :mod:`graspprim.models.evaluation.metrics`. No threshold or hyper-parameter is chosen on a
test fold.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from sklearn.model_selection import GroupKFold, StratifiedGroupKFold

__all__ = ["DATASET_SPLIT", "REQUIRED_COLUMNS", "SPLIT_NAMES", "Fold", "OutOfFold", "best_hold_threshold",
           "first_stop_codes", "first_stop_hold_rate",
           "check_groups", "cross_val_predict", "dataset_folds", "episode_folds", "hold_rate_threshold",
           "inner_scores", "n_datasets", "object_folds", "split_folds", "splits_for"]

SPLIT_NAMES = ("grouped_kfold", "leave_objects_out")
DATASET_SPLIT = "leave_dataset_out"
"""The split of several datasets: each dataset in turn is the test fold."""
REQUIRED_COLUMNS = {"episode_index": "integer", "group_index": "integer", "stop": "integer",
                    "outcome": "integer", "object": "string", "category": "string"}
"""Columns cross-validation needs beside the model inputs, with the kind of dtype each must have."""

Fold = tuple[np.ndarray, np.ndarray]
"""(train row indices, test row indices) into the groups table."""


def _errors() -> Any:
    from graspprim.models import errors  # the classifiers package owns the error classes

    return errors


def check_groups(groups: pd.DataFrame) -> pd.DataFrame:
    """Validate a groups table for cross-validation and return it in episode/group order.

    Args:
        groups: One row per paper-style group (:func:`graspprim.dataset.groups.groups_view`).

    Returns:
        The table sorted by ``episode_index, group_index`` with a fresh index.

    Raises:
        DatasetColumnsError: a needed column is missing or has the wrong dtype, naming it; ``stop`` or
            ``outcome`` holds values outside {0, 1} / {0, 1, 2}.
            Also when there is no positive (``stop == 1``) or no negative group.
        ModelsError: the table is empty or has fewer than two episodes.
    """
    errors = _errors()
    if not isinstance(groups, pd.DataFrame):
        raise errors.ModelsError(f"expected a pandas DataFrame of groups, got {type(groups).__name__}")
    missing = [c for c in REQUIRED_COLUMNS if c not in groups.columns]
    if missing:
        raise errors.DatasetColumnsError(f"groups table lacks column(s) {missing}; cross-validation needs "
                                         f"{list(REQUIRED_COLUMNS)}")
    for name, kind in REQUIRED_COLUMNS.items():
        dtype = groups[name].dtype
        ok = (pd.api.types.is_integer_dtype(dtype) if kind == "integer"
              else pd.api.types.is_string_dtype(dtype) or pd.api.types.is_object_dtype(dtype))
        if not ok:
            raise errors.DatasetColumnsError(f"column '{name}' must be {kind}, got dtype {dtype}")
    if len(groups) == 0:
        raise errors.ModelsError("groups table is empty")
    for name, allowed in (("stop", (0, 1)), ("outcome", (0, 1, 2))):
        bad = ~groups[name].isin(allowed)
        if bad.any():
            raise errors.DatasetColumnsError(f"column '{name}' must hold only {allowed}, got "
                                             f"{groups.loc[bad, name].iloc[0]!r}")
    n_pos = int(groups["stop"].sum())
    if n_pos == 0:
        raise errors.DatasetColumnsError("no positives: column 'stop' is 0 in every group, so there is nothing "
                                         "to learn")
    if n_pos == len(groups):
        raise errors.DatasetColumnsError("no negatives: column 'stop' is 1 in every group")
    if groups["episode_index"].nunique() < 2:
        raise errors.ModelsError("cross-validation needs at least two episodes")
    return groups.sort_values(["episode_index", "group_index"], kind="stable").reset_index(drop=True)


def episode_folds(groups: pd.DataFrame, n_splits: int = 10, seed: int = 0) -> list[Fold]:
    """The paper's stratified k-fold, grouped by episode.

    Args:
        groups: A checked groups table (:func:`check_groups`).
        n_splits: Number of folds; at most the number of episodes.
        seed: Shuffling seed.

    Returns:
        ``n_splits`` (train, test) index pairs; every episode is in exactly one test fold.

    Raises:
        ModelsError: if there are fewer episodes (or positive groups) than folds.
    """
    n_episodes = groups["episode_index"].nunique()
    n_pos = int(groups["stop"].sum())
    if n_splits < 2 or n_splits > n_episodes or n_splits > n_pos:
        raise _errors().ModelsError(f"{n_splits} folds need between 2 and min(episodes, positives) = "
                                    f"{min(n_episodes, n_pos)}")
    cv = StratifiedGroupKFold(n_splits=n_splits, shuffle=True, random_state=seed)
    return list(cv.split(np.zeros(len(groups)), groups["stop"].to_numpy(), groups["episode_index"].to_numpy()))


def object_folds(groups: pd.DataFrame, n_splits: int = 5, seed: int = 0) -> list[Fold]:
    """Leave-objects-out folds: each object's executions are all in one test fold.

    Args:
        groups: A checked groups table.
        n_splits: Folds of objects; capped at the number of distinct objects.
        seed: Seed of the assignment of objects to folds.

    Returns:
        (train, test) index pairs.

    Raises:
        ModelsError: if there are fewer than two objects.
    """
    objects = groups["object"].astype(str).to_numpy()
    n_objects = len(np.unique(objects))
    if n_objects < 2:
        raise _errors().ModelsError(f"leave-objects-out needs at least two objects, got {n_objects}")
    cv = GroupKFold(n_splits=min(n_splits, n_objects), shuffle=True, random_state=seed)
    return list(cv.split(np.zeros(len(groups)), groups["stop"].to_numpy(), objects))


def n_datasets(groups: pd.DataFrame) -> int:
    """Number of distinct datasets of a groups table (1 without a ``dataset`` column)."""
    return int(groups["dataset"].nunique()) if "dataset" in groups.columns else 1


def splits_for(groups: pd.DataFrame) -> tuple[str, ...]:
    """The report's splits for a table: :data:`SPLIT_NAMES` (leave-objects-out only with >= 2 objects, e.g. not for
    a real hand's recording of one object), plus :data:`DATASET_SPLIT` with >= 2 datasets."""
    splits = tuple(s for s in SPLIT_NAMES if s != "leave_objects_out" or groups["object"].nunique() >= 2)
    return splits + ((DATASET_SPLIT,) if n_datasets(groups) >= 2 else ())


def dataset_folds(groups: pd.DataFrame) -> list[Fold]:
    """Leave-one-dataset-out: one (train, test) pair per dataset, in order of first appearance.

    Raises:
        ModelsError: without a ``dataset`` column or with fewer than two datasets.
    """
    if n_datasets(groups) < 2:
        raise _errors().ModelsError("leave-one-dataset-out needs groups from at least two datasets (the 'dataset' "
                                    "column of models.sources.load_groups)")
    names = groups["dataset"].astype(str).to_numpy()
    idx = np.arange(len(groups))
    return [(idx[names != d], idx[names == d]) for d in pd.unique(names)]


def split_folds(groups: pd.DataFrame, split: str, n_splits: int, seed: int) -> list[Fold]:
    """Folds of the named split (one of :data:`SPLIT_NAMES` or :data:`DATASET_SPLIT`)."""
    if split == "grouped_kfold":
        return episode_folds(groups, n_splits, seed)
    if split == "leave_objects_out":
        return object_folds(groups, min(n_splits, 5), seed)
    if split == DATASET_SPLIT:
        return dataset_folds(groups)
    raise _errors().ModelsError(f"unknown split {split!r}; valid: {[*SPLIT_NAMES, DATASET_SPLIT]}")


@dataclass
class OutOfFold:
    """Pooled out-of-fold decisions of one model on one split.

    Attributes:
        model: Registry name of the model.
        split: One of :data:`SPLIT_NAMES`.
        y_true: True ``stop`` per group, shape (n,).
        y_pred: Decision per group, shape (n,).
        y_score: Probability of ``stop`` per group, shape (n,), or ``None`` if the model gives none.
        fold: Test-fold number of each group, shape (n,).
        fit_seconds: Wall time of fitting and predicting, per fold.
        thresholds: Per fold, the decision threshold tuned inside that fold's training rows (``tune``), else
            empty.
        y_pred_tuned: Decisions ``y_score >= threshold of the row's fold``, or ``None`` without tuning.
    """

    model: str
    split: str
    y_true: np.ndarray
    y_pred: np.ndarray
    y_score: np.ndarray | None
    fold: np.ndarray
    fit_seconds: list[float]
    thresholds: list[float] = field(default_factory=list)
    y_pred_tuned: np.ndarray | None = None


def _rows(X: Any, idx: np.ndarray) -> Any:
    return X.iloc[idx] if hasattr(X, "iloc") else X[idx]


def cross_val_predict(model: str, make: Callable[[], Any], X: Any, y: np.ndarray, folds: Sequence[Fold],
                      split: str, on_fold: Callable[[], None] | None = None,
                      tune: Callable[[np.ndarray], float] | None = None) -> OutOfFold:
    """Fit a fresh estimator per fold and collect its held-out decisions.

    Args:
        model: Name recorded in the result.
        make: Zero-argument factory of an unfitted estimator (``fit``, ``predict``, optionally
            ``predict_proba``).
        X: Design matrix, one row per group (array or DataFrame), shape (n, d).
        y: ``stop`` per group, shape (n,).
        folds: (train, test) index pairs covering every row exactly once as test.
        split: Split name recorded in the result.
        on_fold: Called after each fold (progress bars).
        tune: Given a fold's training row indices, returns a decision threshold chosen from those rows only
            (e.g. :func:`hold_rate_threshold`); applied to the fold's test scores as ``y_pred_tuned``.

    Returns:
        The pooled out-of-fold decisions.
    """
    y = np.asarray(y).astype(np.int64)
    pred = np.full(len(y), -1, np.int64)
    score = np.full(len(y), np.nan)
    fold_of = np.full(len(y), -1, np.int64)
    has_score = True
    seconds: list[float] = []
    thresholds: list[float] = []
    tuned = np.full(len(y), -1, np.int64)
    for k, (train, test) in enumerate(folds):
        start = time.perf_counter()
        est = make()
        est.fit(_rows(X, train), y[train])
        pred[test] = np.asarray(est.predict(_rows(X, test))).astype(np.int64)
        if has_score and hasattr(est, "predict_proba"):
            proba = np.asarray(est.predict_proba(_rows(X, test)))
            classes = list(getattr(est, "classes_", [0, 1]))
            score[test] = proba[:, classes.index(1)] if 1 in classes else 0.0
            if tune is not None:
                thresholds.append(float(tune(np.asarray(train))))
                tuned[test] = (score[test] >= thresholds[-1]).astype(np.int64)
        else:
            has_score = False
        fold_of[test] = k
        seconds.append(time.perf_counter() - start)
        if on_fold is not None:
            on_fold()
    if (fold_of < 0).any():
        raise _errors().ModelsError(f"{int((fold_of < 0).sum())} groups were never in a test fold")
    with_tuning = has_score and tune is not None
    return OutOfFold(model=model, split=split, y_true=y, y_pred=pred, y_score=score if has_score else None,
                     fold=fold_of, fit_seconds=seconds, thresholds=thresholds if with_tuning else [],
                     y_pred_tuned=tuned if with_tuning else None)


def _episode_spans(episode: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last row of each episode; rows must be in episode order."""
    starts = np.flatnonzero(np.r_[True, episode[1:] != episode[:-1]])
    return starts, np.r_[starts[1:], len(episode)] - 1


def _first_stop_codes(stop: np.ndarray, outcome: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Outcome of each episode at its first ``stop`` row (its last row's without one), shape (n_episodes,)."""
    n = len(stop)
    first = np.minimum.reduceat(np.where(stop, np.arange(n), n), starts)
    return outcome[np.where(first < n, first, ends)]


def _first_stop_hold_rate(stop: np.ndarray, outcome: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> float:
    """Share of episodes whose first ``stop`` row (the last row without one) holds."""
    return float(np.mean(_first_stop_codes(stop, outcome, starts, ends) == 1))


def first_stop_codes(stop: np.ndarray, outcome: np.ndarray, episode: np.ndarray) -> np.ndarray:
    """Outcome code (0 drop, 1 hold, 2 crush) of each episode stopped at its first ``stop`` row (its last row's
    without one): the ``outcome`` column of :func:`~graspprim.models.evaluation.metrics.first_stop_outcomes`,
    vectorised for tuning loops; rows must be in episode/group order. Shape (n_episodes,)."""
    return _first_stop_codes(np.asarray(stop, bool), np.asarray(outcome), *_episode_spans(np.asarray(episode)))


def first_stop_hold_rate(stop: np.ndarray, outcome: np.ndarray, episode: np.ndarray) -> float:
    """Hold rate of stopping at each episode's first ``stop`` row (its last row's outcome without one): the
    overall hold rate of :func:`~graspprim.models.evaluation.metrics.first_stop_outcomes`, vectorised for
    tuning loops; rows must be in episode/group order."""
    return float(np.mean(first_stop_codes(stop, outcome, episode) == 1))


def _hold_rates(score: np.ndarray, outcome: np.ndarray, episode: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """Stop-at-first-positive hold rate for each threshold; rows must be in episode/group order."""
    starts, ends = _episode_spans(episode)
    prefix_max = np.empty_like(score)
    for a, b in zip(starts, ends + 1, strict=True):  # one pass per episode; episodes are few
        prefix_max[a:b] = np.maximum.accumulate(score[a:b])
    return np.array([_first_stop_hold_rate(prefix_max >= th, outcome, starts, ends) for th in thresholds])


def inner_scores(make: Callable[[], Any], X: Any, y: np.ndarray, groups: pd.DataFrame, train: np.ndarray,
                 seed: int = 0, inner_folds: int = 2) -> np.ndarray | None:
    """Inner out-of-fold probabilities of class 1 for the rows of one training set (no other row is read).

    The training rows are split again by episode (``inner_folds`` :class:`StratifiedGroupKFold` folds on
    ``y``); a fresh estimator per inner fold scores the inner held-out rows.

    Args:
        make: Estimator factory with ``predict_proba``.
        X: Design matrix of all groups, shape (n, d).
        y: Binary target of all groups, shape (n,) (``stop``, or hold-ability for
            :mod:`graspprim.models.evaluation.hold_policy`).
        groups: The checked groups table (``episode_index``), row-aligned with ``X``.
        train: Indices of the training rows.
        seed: Seed of the inner folds.
        inner_folds: Number of inner folds.

    Returns:
        Scores aligned with ``np.sort(train)``, or ``None`` when fewer than two inner folds are possible
        (too few episodes or positives).
    """
    train = np.sort(np.asarray(train))
    episode = groups["episode_index"].to_numpy()[train]
    y_train = np.asarray(y)[train]
    n_inner = min(inner_folds, len(np.unique(episode)), int(y_train.sum()))
    if n_inner < 2:
        return None
    inner = StratifiedGroupKFold(n_splits=n_inner, shuffle=True, random_state=seed)
    score = np.zeros(len(train))
    for fit_rows, held in inner.split(np.zeros(len(train)), y_train, episode):
        est = make().fit(_rows(X, train[fit_rows]), y_train[fit_rows])
        proba = np.asarray(est.predict_proba(_rows(X, train[held])))
        score[held] = proba[:, list(est.classes_).index(1)] if 1 in est.classes_ else 0.0
    return score


def best_hold_threshold(score: np.ndarray, outcome: np.ndarray, episode: np.ndarray,
                        candidates: np.ndarray) -> float:
    """The candidate threshold with the highest stop-at-first-positive hold rate; ties go to the lowest.

    Args:
        score: Score per row, rows in episode/group order, shape (n,).
        outcome: ``outcome`` per row, shape (n,).
        episode: ``episode_index`` per row, shape (n,).
        candidates: Thresholds to try, ascending.

    Returns:
        The winning threshold.
    """
    candidates = np.asarray(candidates, dtype=np.float64)
    rates = _hold_rates(np.asarray(score, dtype=np.float64), np.asarray(outcome), np.asarray(episode), candidates)
    return float(candidates[int(np.argmax(rates))])


def hold_rate_threshold(make: Callable[[], Any], X: Any, y: np.ndarray, groups: pd.DataFrame, train: np.ndarray,
                        seed: int = 0, inner_folds: int = 2, n_candidates: int = 64) -> float:
    """The threshold that maximises the stop-at-first-positive hold rate, chosen inside one training set.

    The training rows are split again by episode (``inner_folds`` stratified group folds); fresh estimators
    give inner out-of-fold scores (:func:`inner_scores`), and the threshold (among score quantiles, plus one
    above every score, i.e. "never stop") with the highest inner hold rate wins (:func:`best_hold_threshold`);
    ties go to the lowest threshold. No test row is read.

    Args:
        make: Estimator factory with ``predict_proba``.
        X: Design matrix of all groups, shape (n, d).
        y: ``stop`` of all groups, shape (n,).
        groups: The checked groups table (``episode_index, outcome``), row-aligned with ``X``.
        train: Indices of the training rows, in episode/group order.
        seed: Seed of the inner folds.
        inner_folds: Number of inner folds.
        n_candidates: Number of candidate thresholds.

    Returns:
        The threshold in [0, 1] (a value above 1 means the policy never stops).
    """
    train = np.sort(np.asarray(train))
    score = inner_scores(make, X, y, groups, train, seed, inner_folds)
    if score is None:
        return 0.5
    episode = groups["episode_index"].to_numpy()[train]
    levels = 1.0 - np.geomspace(0.5, 0.5 / len(score), n_candidates)  # dense near the top, where positives sit
    candidates = np.unique(np.r_[np.quantile(score, levels), 0.5, 1.0 + 1e-9])
    return best_hold_threshold(score, groups["outcome"].to_numpy()[train], episode, candidates)
