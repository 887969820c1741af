"""The hold-ability stop policy: learn P(hold) per group, stop at the first group with P(hold) >= tau.

The paper's label ``stop`` marks one group per execution (the first whose outcome is hold) against ~50
near-identical negatives; on continuously logged data a classifier of that label fires long before the
marked group, so "stop at the first positive" holds in few executions. This module trains the same
estimators on the *hold-ability* target ``y_hold = (outcome == 1)`` instead -- "would stopping now hold?",
a property of every group rather than of one moment -- and stops at the first group whose predicted
P(hold) reaches a threshold tau of its primitive.

One tau per primitive, because the cost of a late stop differs: a fingertip or palm grasp rarely crushes
(its best tau sits near the top of the grid), while wrapping closes round paper cups and gas pouches whose
hold window ends in a crush. On the 510-execution default dataset one tau per primitive instead of one for
all raised the tree's episode-grouped hold rate from 77.8 % to 82.9 % and cut crushes from 9.4 % to 1.4 %.

tau is never chosen on a test fold: :func:`tune_tau` splits the training rows it is given into inner
episode-grouped folds (:func:`graspprim.models.cv.inner_scores`), scores them out-of-fold, and picks for each
primitive the candidate of :data:`TAU_GRID` with the highest inner stop-at-first-positive hold rate over that
primitive's executions (:func:`graspprim.models.cv.best_hold_threshold`). :func:`cross_val_hold` runs the
outer folds through :func:`graspprim.models.cv.cross_val_predict` with that tuning, and
:func:`hold_policy_scores` turns the out-of-fold P(hold) and per-fold tau into outcome rates
(:func:`graspprim.models.metrics.outcome_rates`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd
from sklearn.metrics import roc_auc_score

from graspprim.models.cv import (
    PRIMITIVES,
    Fold,
    OutOfFold,
    Threshold,
    best_hold_threshold,
    cross_val_predict,
    inner_scores,
    thresholds_of_rows,
)
from graspprim.models.metrics import first_stop_outcomes, outcome_rates

__all__ = ["DEFAULT_TAU", "POLICY", "TAU_GRID", "cross_val_hold", "format_tau", "hold_policy_scores", "hold_target",
           "policy_outcomes", "tune_tau"]

TAU_GRID = (*(round(0.5 + 0.05 * i, 2) for i in range(10)), 0.97, 0.99)
"""Candidate thresholds on P(hold): 0.50, 0.55, ..., 0.95, 0.97, 0.99 (palm grasps want the top of the range)."""
DEFAULT_TAU = 0.5
"""tau used when a training set is too small for inner folds."""
POLICY = ("stop at the first group whose P(hold) >= the tau of its primitive (one tau per primitive, tuned on "
          "inner episode folds of the training set)")


def format_tau(tau: Threshold, digits: int = 2) -> str:
    """``fingertip 0.95 / palm 0.99 / wrapping 0.70`` for a per-primitive tau (a single number as itself)."""
    if isinstance(tau, dict):
        return " / ".join(f"{name} {float(tau[name]):.{digits}f}" for name in PRIMITIVES if name in tau)
    return f"{float(tau):.{digits}f}"


def hold_target(groups: pd.DataFrame) -> np.ndarray:
    """``1`` where stopping at the group's start holds (``outcome == 1``), else ``0``; int64, shape (n,)."""
    return (groups["outcome"].to_numpy() == 1).astype(np.int64)


def policy_outcomes(groups: pd.DataFrame, p_hold: npt.ArrayLike, tau: Threshold | npt.ArrayLike) -> dict[str, Any]:
    """Outcome rates of stopping at the first group with ``p_hold >= tau``.

    Args:
        groups: One row per group with ``episode_index, group_index, outcome`` (and ``category``; ``M`` when
            ``tau`` is per primitive).
        p_hold: P(hold) per row of ``groups``, shape (n,) (out-of-fold when measuring a model).
        tau: One threshold, one per primitive name, or one per row (each row's fold's threshold), shape (n,).

    Returns:
        :func:`~graspprim.models.metrics.outcome_rates` of the policy: overall and per category.
    """
    p = np.asarray(p_hold, dtype=np.float64).ravel()
    if isinstance(tau, dict):
        tau = thresholds_of_rows(tau, groups["M"].to_numpy())
    return outcome_rates(first_stop_outcomes(groups, p >= np.asarray(tau, dtype=np.float64)))


def tune_tau(make: Callable[[], Any], X: Any, groups: pd.DataFrame, train: np.ndarray, seed: int = 0,
             inner_folds: int = 2, grid: Sequence[float] = TAU_GRID) -> dict[str, float]:
    """tau per primitive maximising the inner stop-at-first-positive hold rate, from the training rows only.

    Args:
        make: Estimator factory with ``predict_proba``.
        X: Design matrix of all groups, row-aligned with ``groups`` (episode/group order).
        groups: The checked groups table (``episode_index, outcome, M``).
        train: Indices of the training rows; no other row of ``X`` or ``groups`` is read.
        seed: Seed of the inner folds.
        inner_folds: Number of inner episode-grouped folds.
        grid: Candidate thresholds (ties go to the lowest).

    Returns:
        ``{primitive: tau}`` for every name of :data:`~graspprim.models.cv.PRIMITIVES`; a primitive without
        training executions gets the tau of all executions pooled (:data:`DEFAULT_TAU` everywhere when fewer
        than two inner folds are possible).
    """
    train = np.sort(np.asarray(train))
    y_hold = hold_target(groups)
    score = inner_scores(make, X, y_hold, groups, train, seed, inner_folds)
    if score is None:
        return dict.fromkeys(PRIMITIVES, DEFAULT_TAU)
    grid = np.sort(np.asarray(grid, float))
    outcome = groups["outcome"].to_numpy()[train]
    episode = groups["episode_index"].to_numpy()[train]
    mode = groups["M"].to_numpy()[train]
    pooled = best_hold_threshold(score, outcome, episode, grid)
    return {name: (best_hold_threshold(score[mode == m], outcome[mode == m], episode[mode == m], grid)
                   if (mode == m).any() else pooled) for m, name in enumerate(PRIMITIVES, start=1)}


def cross_val_hold(model: str, make: Callable[[], Any], X: Any, groups: pd.DataFrame, folds: Sequence[Fold],
                   split: str, seed: int = 0, inner_folds: int = 2, grid: Sequence[float] = TAU_GRID,
                   on_fold: Callable[[], None] | None = None) -> OutOfFold:
    """Out-of-fold P(hold) and per-fold tau of one model on one split.

    Each outer fold fits a fresh estimator on its training rows with target :func:`hold_target`, scores its
    test rows, and gets its tau per primitive from :func:`tune_tau` on its training rows only.

    Args:
        model, make, X, folds, split, on_fold: As :func:`~graspprim.models.cv.cross_val_predict`.
        groups: The checked groups table, row-aligned with ``X``.
        seed, inner_folds, grid: As :func:`tune_tau`.

    Returns:
        An :class:`~graspprim.models.cv.OutOfFold` whose ``y_true`` is ``y_hold``, ``y_score`` P(hold),
        ``thresholds`` the ``{primitive: tau}`` of each fold and ``y_pred_tuned`` the decisions
        ``P(hold) >= tau of the row's primitive``.

    Raises:
        ModelsError: if the estimator has no ``predict_proba``.
    """
    from graspprim.models.errors import ModelsError

    def tune(train: np.ndarray) -> dict[str, float]:
        return tune_tau(make, X, groups, train, seed, inner_folds, grid)

    oof = cross_val_predict(model, make, X, hold_target(groups), folds, split, on_fold=on_fold, tune=tune,
                            modes=groups["M"].to_numpy())
    if oof.y_score is None or oof.y_pred_tuned is None:
        raise ModelsError(f"model {model!r} has no predict_proba; the hold-ability policy needs P(hold)")
    return oof


def hold_policy_scores(oof: OutOfFold, groups: pd.DataFrame, grid: Sequence[float] = TAU_GRID) -> dict[str, Any]:
    """The report entry of a hold-ability run (:func:`cross_val_hold`).

    Returns:
        ``{"target", "policy", "outcome_rates", "tau" ({primitive: mean over folds}), "tau_per_fold" (one
        ``{primitive: tau}`` per fold), "tau_grid", "roc_auc" (pooled out-of-fold P(hold) vs outcome == hold),
        "n_folds", "fit_seconds"}``.
    """
    if oof.y_score is None or oof.y_pred_tuned is None:
        raise ValueError("hold_policy_scores needs scores and tuned decisions (cross_val_hold)")
    y = oof.y_true
    auc = float(roc_auc_score(y, oof.y_score)) if 0 < y.sum() < len(y) else float("nan")
    return {"target": "hold-ability: outcome == 1", "policy": POLICY,
            "outcome_rates": outcome_rates(first_stop_outcomes(groups, oof.y_pred_tuned)),
            "tau": {name: float(np.mean([t[name] for t in oof.thresholds])) for name in PRIMITIVES},
            "tau_per_fold": [{name: float(t[name]) for name in PRIMITIVES} for t in oof.thresholds],
            "tau_grid": [float(t) for t in grid], "roc_auc": auc, "n_folds": len(oof.thresholds),
            "fit_seconds": float(sum(oof.fit_seconds))}
