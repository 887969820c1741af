"""Stop-decision metrics, the paper-layout confusion table and stop-at-first-positive outcome rates."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from graspprim.models.evaluation.metrics import (
    METRIC_NAMES,
    PAPER_TABLE_III,
    ConfusionTable,
    binary_metrics,
    first_stop_outcomes,
    outcome_rates,
)


def _truncated_percent(x: float) -> float:
    return math.floor(10000 * x) / 100


def test_paper_table_iii_quoted_rates_are_ppv_and_npv():
    """537/42/55/2498: the quoted 92.74 % and 97.84 % are PPV and NPV; recall 90.7 %, specificity 98.3 %."""
    t = ConfusionTable(tp=537, fp=42, fn=55, tn=2498)
    assert t == PAPER_TABLE_III
    assert _truncated_percent(t.precision) == 92.74 and t.precision == pytest.approx(537 / 579)
    assert _truncated_percent(t.npv) == 97.84 and t.npv == pytest.approx(2498 / 2553)
    assert round(100 * t.recall, 1) == 90.7 and t.recall == pytest.approx(537 / 592)
    assert round(100 * t.specificity, 1) == 98.3 and t.specificity == pytest.approx(2498 / 2540)
    assert t.total == 3132


def test_paper_layout_rows_are_hypothesised_columns_true_with_totals():
    """The layout reproduces Table III cell by cell, margins included."""
    layout = PAPER_TABLE_III.paper_layout()
    assert list(layout.index) == ["Hypothesised positive", "Hypothesised negative", "Total"]
    assert list(layout.columns) == ["True positive", "True negative", "Total"]
    assert layout.to_numpy().tolist() == [[537, 42, 579], [55, 2498, 2553], [592, 2540, 3132]]


def test_counts_and_rates_from_predictions():
    """Cells are counted with positive = stop, and every rate follows from them."""
    y_true = [1, 1, 1, 0, 0, 0, 0, 0]
    y_pred = [1, 1, 0, 1, 0, 0, 0, 0]
    t = ConfusionTable.from_predictions(y_true, y_pred)
    assert t.to_dict() == {"tp": 2, "fp": 1, "fn": 1, "tn": 4}
    m = binary_metrics(y_true, y_pred, y_score=[0.9, 0.8, 0.3, 0.7, 0.2, 0.1, 0.4, 0.05])
    assert set(m) == set(METRIC_NAMES)
    assert m["recall"] == pytest.approx(2 / 3) and m["specificity"] == pytest.approx(4 / 5)
    assert m["precision"] == pytest.approx(2 / 3) and m["npv"] == pytest.approx(4 / 5)
    assert m["f1"] == pytest.approx(2 / 3) and m["balanced_accuracy"] == pytest.approx(0.5 * (2 / 3 + 4 / 5))
    assert m["roc_auc"] == pytest.approx(13 / 15)  # 0.3 beats only 3 of the 5 negatives


def test_undefined_rates_are_nan_not_errors():
    """No predicted positive: precision is NaN; no scores: ROC-AUC is NaN."""
    m = binary_metrics([1, 0, 0], [0, 0, 0])
    assert math.isnan(m["precision"]) and math.isnan(m["roc_auc"]) and m["recall"] == 0.0


def test_sums_of_tables_pool_folds():
    """Pooling two folds adds the cells."""
    assert ConfusionTable(1, 2, 3, 4) + ConfusionTable(10, 20, 30, 40) == ConfusionTable(11, 22, 33, 44)


@pytest.mark.parametrize(("y_true", "y_pred", "match"), [
    ([0, 1], [0, 1, 1], "shape"),
    ([0, 2], [0, 1], "y_true must hold only 0 and 1"),
    ([0, 1], [0.5, 1], "y_pred must hold only 0 and 1"),
])
def test_bad_inputs_name_the_problem(y_true, y_pred, match):
    """Mismatched shapes and non-binary values raise ValueError saying which."""
    with pytest.raises(ValueError, match=match):
        ConfusionTable.from_predictions(y_true, y_pred)


def test_negative_counts_are_rejected():
    """A table cannot hold a negative count."""
    with pytest.raises(ValueError, match="fp"):
        ConfusionTable(1, -1, 0, 0)


def _episodes() -> pd.DataFrame:
    rows = []
    # episode 0 (cup): drop, drop, hold, hold, crush ; episode 1 (cup): drop, hold, crush ; episode 2 (box): drop, drop
    for ep, cat, outcomes in ((0, "cup", [0, 0, 1, 1, 2]), (1, "cup", [0, 1, 2]), (2, "box", [0, 0])):
        rows += [{"episode_index": ep, "group_index": g, "outcome": o, "category": cat} for g, o in enumerate(outcomes)]
    return pd.DataFrame(rows)


def test_first_positive_decides_and_no_positive_closes_fully():
    """The first positive in time order gives the result; an execution without one ends in its last group."""
    groups = _episodes()
    pred = np.array([0, 0, 1, 1, 1,  # ep 0 stops at group 2 (hold), later positives ignored
                     0, 0, 0,        # ep 1 never fires: closes fully -> crush
                     1, 0])          # ep 2 stops at group 0 (drop)
    per_ep = first_stop_outcomes(groups, pred)
    assert per_ep["result"].tolist() == ["hold", "crush", "drop"]
    assert per_ep["stop_group"].tolist() == [2, 2, 0]
    assert per_ep["stopped"].tolist() == [True, False, True]
    shuffled = groups.sample(frac=1.0, random_state=3)
    again = first_stop_outcomes(shuffled, pred[shuffled.index.to_numpy()])
    assert again["result"].tolist() == per_ep["result"].tolist()


def test_outcome_rates_overall_and_per_category():
    """Rates are fractions of executions, overall and per category, with the no-stop share."""
    groups = _episodes()
    rates = outcome_rates(first_stop_outcomes(groups, np.array([0, 0, 1, 1, 1, 0, 0, 0, 1, 0])))
    overall = rates["overall"]
    assert overall["n_episodes"] == 3
    assert overall["hold"] == pytest.approx(1 / 3) and overall["crush"] == pytest.approx(1 / 3)
    assert overall["hold"] + overall["drop"] + overall["crush"] == pytest.approx(1.0)
    assert overall["no_stop"] == pytest.approx(1 / 3)
    assert rates["by_category"]["cup"]["hold"] == 0.5 and rates["by_category"]["box"]["drop"] == 1.0


def test_oracle_first_hold_always_holds_when_a_hold_exists():
    """Stopping at the first hold group holds in every execution that has one."""
    groups = _episodes()
    rates = outcome_rates(first_stop_outcomes(groups, (groups["outcome"] == 1).to_numpy()))
    assert rates["by_category"]["cup"]["hold"] == 1.0 and rates["by_category"]["box"]["drop"] == 1.0


def test_outcomes_need_one_prediction_per_group():
    """A prediction vector of the wrong length is refused."""
    with pytest.raises(ValueError, match="10 groups"):
        first_stop_outcomes(_episodes(), np.zeros(4))
