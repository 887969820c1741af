"""The compiled tree predictor agrees with sklearn on every row and refuses what it cannot compile."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import RandomForestClassifier
from sklearn.tree import DecisionTreeClassifier

from graspprim.models.compiled import CompiledTree
from graspprim.models.errors import ArtifactError, ModelsError
from graspprim.models.features import design_matrix
from graspprim.models.registry import make_estimator
from graspprim.models.synthetic import synthetic_groups


@pytest.fixture(scope="module")
def split():
    X, y, ep = design_matrix(synthetic_groups(n_episodes=40, n_frames=100, seed=1), history=8)
    train = ep % 4 != 0
    return X[train], y[train], X[~train], y[~train]


@pytest.fixture(scope="module")
def dt(split):
    X, y, _, _ = split
    return make_estimator("dt").set_params(clf__min_samples_leaf=1).fit(X, y)


def test_agrees_with_sklearn_on_every_test_row(dt, split) -> None:
    """Class and p_hold equal sklearn's predict / predict_proba[:, 1] on every held-out row."""
    _, _, X, _ = split
    compiled = CompiledTree.from_sklearn(dt)
    assert compiled.depth > 2 and compiled.source.startswith("def decide_row")
    sk_pred, sk_proba = dt.predict(X), dt.predict_proba(X)
    assert np.array_equal(compiled.predict(X), sk_pred)
    assert np.array_equal(compiled.predict_proba(X), sk_proba)
    for i, row in enumerate(X.tolist()):
        cls, p_hold = compiled.decide_row(row)
        assert cls == sk_pred[i] and p_hold == sk_proba[i, 1]
        assert compiled.walk(row) == (cls, p_hold)


def test_group_interface_matches_feature_rows(dt, split) -> None:
    """decide(M, T, P, A_bin) gives the same answer as the feature row it encodes."""
    _, _, X, _ = split
    compiled = CompiledTree.from_sklearn(dt)
    for row in X[:, :20].astype(int):
        m = int(np.argmax(row[:3])) + 1
        got = compiled.decide(m, tuple(row[3:11]), tuple(row[11:19]), int(row[19]))
        assert got == compiled.decide_row(row.tolist())


def test_bare_tree_and_deep_tree_fallback(split, monkeypatch) -> None:
    """A bare DecisionTreeClassifier compiles; a tree too deep for generated code falls back to the walk."""
    import graspprim.models.compiled as compiled_mod

    X, y, Xt, _ = split
    bare = DecisionTreeClassifier(random_state=0).fit(X[:, :20], y)
    compiled = CompiledTree.from_sklearn(bare)
    assert np.array_equal(compiled.predict(Xt[:, :20]), bare.predict(Xt[:, :20]))
    monkeypatch.setattr(compiled_mod, "_MAX_GENERATED_DEPTH", 2)
    walked = CompiledTree.from_sklearn(bare)
    assert walked.source == "" and bare.get_depth() > 2
    assert np.array_equal(walked.predict_proba(Xt[:, :20]), bare.predict_proba(Xt[:, :20]))
    row = Xt[0, :20].astype(int)
    assert walked.decide(int(np.argmax(row[:3])) + 1, row[3:11], row[11:19], row[19]) == compiled.decide_row(
        row.tolist())


def test_refuses_non_trees_and_tampered_trees(dt, split) -> None:
    """Forests are not compiled; a tampered node array is refused before any code is generated."""
    X, y, _, _ = split
    with pytest.raises(ModelsError, match="DecisionTreeClassifier"):
        CompiledTree.from_sklearn(RandomForestClassifier(n_estimators=2).fit(X[:, :20], y))
    tree = make_estimator("dt").fit(X, y)
    state = tree[-1].tree_.__getstate__()
    nodes = state["nodes"].copy()
    nodes["feature"][0] = 1000
    state["nodes"] = nodes
    tree[-1].tree_.__setstate__(state)
    with pytest.raises(ArtifactError, match="feature 1000"):
        CompiledTree.from_sklearn(tree)
