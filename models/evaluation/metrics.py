"""Binary stop-decision metrics and the confusion table in the paper's layout (Wu et al., Table III).

The paper lays its confusion table out with the *hypothesised* class as rows and the *true* class as columns,
with totals on both margins::

                      true +   true -   total
    hypothesised +      TP       FP      TP+FP
    hypothesised -      FN       TN      FN+TN
    total             TP+FN    FP+TN       N

Its Table III reads 537 / 42 / 55 / 2498. The rates it quotes as "true positive rate and true negative rate",
92.74 % and 97.84 %, are 537/579 and 2498/2553: the row-wise ratios, i.e. the precision (PPV) and the negative
predictive value (NPV). Its recall (TPR) and specificity (TNR) are 537/592 = 90.7 % and 2498/2540 = 98.3 %.
:data:`PAPER_TABLE_III` carries the table so every report can show it as a reference row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pandas as pd
from sklearn.metrics import roc_auc_score

from graspprim.dataset.schema import OUTCOME_NAMES

__all__ = ["METRIC_NAMES", "OUTCOME_NAMES", "PAPER_TABLE_III", "REPORT_TARGETS", "ConfusionTable", "binary_metrics",
           "confirm_decisions", "first_stop_outcomes", "outcome_rates"]

METRIC_NAMES = ("recall", "specificity", "precision", "npv", "f1", "balanced_accuracy", "roc_auc")


def _ratio(num: int, den: int) -> float:
    return float(num) / float(den) if den else float("nan")


@dataclass(frozen=True)
class ConfusionTable:
    """Counts of a binary decision (positive = "stop closing now").

    Attributes:
        tp: Hypothesised positive, truly positive.
        fp: Hypothesised positive, truly negative.
        fn: Hypothesised negative, truly positive.
        tn: Hypothesised negative, truly negative.
    """

    tp: int
    fp: int
    fn: int
    tn: int

    def __post_init__(self) -> None:
        for name in ("tp", "fp", "fn", "tn"):
            value = getattr(self, name)
            if int(value) != value or value < 0:
                raise ValueError(f"ConfusionTable.{name} must be a non-negative integer, got {value!r}")

    @classmethod
    def from_predictions(cls, y_true: npt.ArrayLike, y_pred: npt.ArrayLike) -> ConfusionTable:
        """Count the four cells from 0/1 labels and 0/1 predictions.

        Args:
            y_true: True labels, shape (n,), values in {0, 1}.
            y_pred: Predicted labels, shape (n,), values in {0, 1}.

        Returns:
            The table.

        Raises:
            ValueError: if the shapes differ or a value is not 0 or 1.
        """
        t = np.asarray(y_true).ravel()
        p = np.asarray(y_pred).ravel()
        if t.shape != p.shape:
            raise ValueError(f"y_true has shape {t.shape} but y_pred has shape {p.shape}")
        for name, a in (("y_true", t), ("y_pred", p)):
            bad = ~np.isin(a, (0, 1))
            if bad.any():
                raise ValueError(f"{name} must hold only 0 and 1, got {a[bad][0]!r}")
        t, p = t.astype(bool), p.astype(bool)
        return cls(tp=int(np.sum(t & p)), fp=int(np.sum(~t & p)), fn=int(np.sum(t & ~p)), tn=int(np.sum(~t & ~p)))

    @property
    def total(self) -> int:
        """Number of decisions counted."""
        return self.tp + self.fp + self.fn + self.tn

    @property
    def recall(self) -> float:
        """True-positive rate TP / (TP + FN)."""
        return _ratio(self.tp, self.tp + self.fn)

    @property
    def specificity(self) -> float:
        """True-negative rate TN / (TN + FP)."""
        return _ratio(self.tn, self.tn + self.fp)

    @property
    def precision(self) -> float:
        """Positive predictive value TP / (TP + FP)."""
        return _ratio(self.tp, self.tp + self.fp)

    @property
    def npv(self) -> float:
        """Negative predictive value TN / (TN + FN)."""
        return _ratio(self.tn, self.tn + self.fn)

    @property
    def f1(self) -> float:
        """Harmonic mean of precision and recall, 2TP / (2TP + FP + FN)."""
        return _ratio(2 * self.tp, 2 * self.tp + self.fp + self.fn)

    @property
    def balanced_accuracy(self) -> float:
        """Mean of recall and specificity."""
        return 0.5 * (self.recall + self.specificity)

    def __add__(self, other: ConfusionTable) -> ConfusionTable:
        return ConfusionTable(self.tp + other.tp, self.fp + other.fp, self.fn + other.fn, self.tn + other.tn)

    def rates(self) -> dict[str, float]:
        """The six count-based rates, keyed as in :data:`METRIC_NAMES` (no ``roc_auc``)."""
        return {name: getattr(self, name) for name in METRIC_NAMES if name != "roc_auc"}

    def to_dict(self) -> dict[str, int]:
        """The four counts as ``{"tp", "fp", "fn", "tn"}``."""
        return {"tp": self.tp, "fp": self.fp, "fn": self.fn, "tn": self.tn}

    def paper_layout(self) -> pd.DataFrame:
        """The table as the paper prints it: rows = hypothesised class, columns = true class, with totals.

        Returns:
            A 3 x 3 frame indexed ``Hypothesised positive / negative / Total`` with columns
            ``True positive / True negative / Total``.
        """
        cells = [[self.tp, self.fp, self.tp + self.fp],
                 [self.fn, self.tn, self.fn + self.tn],
                 [self.tp + self.fn, self.fp + self.tn, self.total]]
        return pd.DataFrame(cells, index=["Hypothesised positive", "Hypothesised negative", "Total"],
                            columns=["True positive", "True negative", "Total"])


PAPER_TABLE_III = ConfusionTable(tp=537, fp=42, fn=55, tn=2498)
"""Wu et al., Table III (mean over their ten folds, rounded), in the same cell naming as ours."""

REPORT_TARGETS = {"dt_recall": PAPER_TABLE_III.recall, "dt_specificity": PAPER_TABLE_III.specificity,
           "best_recall": 0.97, "best_specificity": 0.99, "best_hold": 0.95}
"""The issue's targets on the episode-grouped split: the tree matches the paper; the best model goes beyond."""


def binary_metrics(y_true: npt.ArrayLike, y_pred: npt.ArrayLike,
                   y_score: npt.ArrayLike | None = None) -> dict[str, float]:
    """All metrics of :data:`METRIC_NAMES` for one set of decisions.

    Args:
        y_true: True labels, shape (n,), in {0, 1}.
        y_pred: Hard decisions, shape (n,), in {0, 1}.
        y_score: Probability (or any score) of the positive class, shape (n,); ``None`` when the model gives
            none, which leaves ``roc_auc`` as NaN.

    Returns:
        ``{"recall", "specificity", "precision", "npv", "f1", "balanced_accuracy", "roc_auc"}``; a rate whose
        denominator is zero, and ``roc_auc`` when only one class is present, are NaN.

    Raises:
        ValueError: on mismatched shapes or labels other than 0/1.
    """
    table = ConfusionTable.from_predictions(y_true, y_pred)
    out = table.rates()
    out["roc_auc"] = float("nan")
    if y_score is not None:
        score = np.asarray(y_score, dtype=np.float64).ravel()
        t = np.asarray(y_true).ravel()
        if score.shape != t.shape:
            raise ValueError(f"y_score has shape {score.shape} but y_true has shape {t.shape}")
        if not np.isfinite(score).all():
            raise ValueError("y_score holds NaN or infinite values")
        if 0 < t.sum() < t.size:
            out["roc_auc"] = float(roc_auc_score(t, score))
    return {k: (float(v) if not math.isnan(v) else float("nan")) for k, v in out.items()}





def confirm_decisions(groups: pd.DataFrame, positive: npt.ArrayLike, frames: int) -> np.ndarray:
    """Decisions that stay positive for ``frames`` consecutive frames: what a policy that waits for a
    confirmation acts on.

    A group is a run of ``n_frames`` frames with one state, so a positive decision on it repeats every frame; a
    run of positive groups of one episode confirms in the group where its frame count reaches ``frames``, and a
    negative group starts the count again. (For ``paper+load`` groups the decision is the first frame's, as in
    training.)

    Args:
        groups: One row per group, in episode/group order, with ``episode_index`` and ``n_frames`` (a table
            without ``n_frames`` counts one frame per group).
        positive: 0/1 decision per row, shape (n,).
        frames: Consecutive positive frames needed, >= 1 (1 returns ``positive`` itself).

    Returns:
        bool (n,): True where the policy's confirmation completes or has completed within the current run.
    """
    pos = np.asarray(positive).ravel().astype(bool)
    if frames <= 1:
        return pos
    episode = groups["episode_index"].to_numpy()
    n_frames = (groups["n_frames"].to_numpy(np.int64) if "n_frames" in groups else np.ones(len(pos), np.int64))
    run_start = np.r_[True, (episode[1:] != episode[:-1]) | ~pos[:-1]] if len(pos) else np.zeros(0, bool)
    positive_frames = np.where(pos, n_frames, 0)
    counted = np.cumsum(positive_frames)
    # frames counted before each run began, spread over the run's rows
    base = (counted - positive_frames)[np.maximum.accumulate(np.where(run_start, np.arange(len(pos)), 0))]
    return pos & (counted - base >= frames)


def first_stop_outcomes(groups: pd.DataFrame, stop_pred: npt.ArrayLike) -> pd.DataFrame:
    """What each execution ends in if the hand stops at the policy's first positive decision.

    Groups are taken in time order per episode; the first group predicted positive is where the hand stops and
    its ``outcome`` is the execution's result. An execution with no positive at all closes fully, so it ends in
    its last group's outcome.

    Args:
        groups: One row per group with ``episode_index, group_index, outcome`` and optionally ``category``.
        stop_pred: 0/1 decision per row of ``groups`` (same order), shape (len(groups),).

    Returns:
        One row per episode: ``episode_index, category, stop_group`` (group_index stopped at), ``stopped``
        (whether any positive fired), ``outcome`` (code) and ``result`` (``drop``/``hold``/``crush``).

    Raises:
        ValueError: if ``stop_pred`` does not have one value per group.
    """
    pred = np.asarray(stop_pred).ravel()
    if pred.shape[0] != len(groups):
        raise ValueError(f"stop_pred has {pred.shape[0]} values for {len(groups)} groups")
    df = pd.DataFrame({"episode_index": groups["episode_index"].to_numpy(),
                       "group_index": groups["group_index"].to_numpy(),
                       "outcome": groups["outcome"].to_numpy(np.int64),
                       "category": groups["category"].to_numpy() if "category" in groups else "all",
                       "pred": pred.astype(bool)})
    df = df.sort_values(["episode_index", "group_index"], kind="stable").reset_index(drop=True)
    ep = df["episode_index"].to_numpy()
    last = np.r_[ep[1:] != ep[:-1], True]
    first_pos = df[df["pred"]].groupby("episode_index", sort=True).head(1).set_index("episode_index")
    ends = df[last].set_index("episode_index")
    chosen = ends.copy()
    chosen.loc[first_pos.index] = first_pos
    chosen["stopped"] = chosen.index.isin(first_pos.index)
    chosen = chosen.reset_index()
    return pd.DataFrame({"episode_index": chosen["episode_index"].to_numpy(),
                         "category": chosen["category"].to_numpy(),
                         "stop_group": chosen["group_index"].to_numpy(np.int64),
                         "stopped": chosen["stopped"].to_numpy(bool),
                         "outcome": chosen["outcome"].to_numpy(np.int64),
                         "result": chosen["outcome"].map(OUTCOME_NAMES).to_numpy()})


def _rates(outcome: np.ndarray, stopped: np.ndarray) -> dict[str, float]:
    n = len(outcome)
    out = {name: _ratio(int(np.sum(outcome == code)), n) for code, name in OUTCOME_NAMES.items()}
    out["no_stop"] = _ratio(int(np.sum(~stopped)), n)
    out["n_episodes"] = n
    return out


def outcome_rates(per_episode: pd.DataFrame) -> dict[str, object]:
    """Hold / drop / crush rates overall and per object category.

    Args:
        per_episode: The frame :func:`first_stop_outcomes` returns.

    Returns:
        ``{"overall": {...}, "by_category": {category: {...}}}``, each inner dict holding ``hold, drop, crush``
        (fractions of executions), ``no_stop`` (fraction that never fired and closed fully) and
        ``n_episodes``.
    """
    outcome = per_episode["outcome"].to_numpy(np.int64)
    stopped = per_episode["stopped"].to_numpy(bool)
    by_category = {}
    for category, part in per_episode.groupby("category", sort=True):
        by_category[str(category)] = _rates(part["outcome"].to_numpy(np.int64), part["stopped"].to_numpy(bool))
    return {"overall": _rates(outcome, stopped), "by_category": by_category}
