"""Primitive choice from geometry: table construction, the rule comparison, and bad inputs."""

from __future__ import annotations

import numpy as np
import pytest

from graspprim.models.errors import DatasetColumnsError
from graspprim.models.primitive import (
    GEOMETRY_FEATURES,
    compare_with_rule,
    make_primitive_estimator,
    primitive_table,
    training_rows,
)
from graspprim.models.synthetic import synthetic_episodes_table


@pytest.fixture(scope="module")
def tables():
    return synthetic_episodes_table(n_objects=15, draws=4, seed=0)


def test_table_marks_success_per_episode(tables) -> None:
    """success is True exactly where the episode has a stop = 1."""
    episodes, stops = tables
    table = primitive_table(episodes, stops)
    assert len(table) == len(episodes)
    assert np.array_equal(table["success"].to_numpy(), stops["stop"].to_numpy() == 1)
    X, y, objects = training_rows(table)
    assert X.shape == (int(stops["stop"].sum()), 6) and set(y) <= {"fingertip", "palm", "wrapping"}
    assert len(objects) == len(y)


def test_classifier_learns_the_size_rule(tables) -> None:
    """On rule-generated outcomes the tree, fitted on successful episodes, mostly picks the rule's primitive."""
    from graspprim.features.primitive_rule import PrimitiveRule

    episodes, stops = tables
    X, y, _ = training_rows(primitive_table(episodes, stops))
    clf = make_primitive_estimator(0).fit(X, y)
    rule = PrimitiveRule.from_hand()
    expected = [rule.classify(w, t) for w, t in X[:, :2]]
    assert (clf.predict(X) == np.asarray(expected)).mean() > 0.8


def test_compare_with_rule_on_held_out_objects(tables) -> None:
    """The comparison covers every object once, and the rule is (near) the oracle on rule-made data."""
    episodes, stops = tables
    result = compare_with_rule(primitive_table(episodes, stops), seed=0, n_splits=5)
    assert result["n_objects"] == 15 and len(result["per_object"]) == 15
    assert result["rule_hold_rate"] >= 0.8 and result["oracle_hold_rate"] >= result["rule_hold_rate"]
    assert 0.0 <= result["classifier_hold_rate"] <= result["oracle_hold_rate"]
    assert 0.0 <= result["classifier_picks_best"] <= 1.0


def test_no_geometry_needs_a_newer_dataset(tables) -> None:
    """All-NaN geometry raises DatasetColumnsError saying geometry is needed."""
    episodes, stops = tables
    blank = episodes.assign(**{c: np.nan for c in GEOMETRY_FEATURES})
    with pytest.raises(DatasetColumnsError, match="geometry"):
        primitive_table(blank, stops)


@pytest.mark.parametrize(("mutate", "match"), [
    (lambda e, s: (e.drop(columns=["geometry_height"]), s), "geometry_height"),
    (lambda e, s: (e.assign(geometry_width="wide"), s), "geometry_width"),
    (lambda e, s: (e.assign(primitive="pinch"), s), "primitive"),
    (lambda e, s: (e, s.drop(columns=["stop"])), "stop"),
])
def test_bad_tables_name_the_problem(tables, mutate, match: str) -> None:
    """Missing columns, wrong dtypes and unknown primitives name the column."""
    episodes, stops = mutate(*tables)
    with pytest.raises(DatasetColumnsError, match=match):
        primitive_table(episodes, stops)


def test_no_success_is_refused(tables) -> None:
    """Without any successful episode there is nothing to learn."""
    episodes, stops = tables
    table = primitive_table(episodes, stops.assign(stop=0))
    with pytest.raises(DatasetColumnsError, match="no positives"):
        training_rows(table)
    with pytest.raises(DatasetColumnsError, match="no positives"):
        compare_with_rule(table)
