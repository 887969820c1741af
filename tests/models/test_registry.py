"""The registry: every model follows the sklearn contract on the shared design matrix."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone

from graspprim.models.errors import ModelsError
from graspprim.models.features import design_matrix
from graspprim.models.registry import MEMORYLESS, MODEL_NAMES, make_estimator
from graspprim.models.synthetic import synthetic_groups


@pytest.fixture(scope="module")
def data():
    return design_matrix(synthetic_groups(n_episodes=24, n_frames=100), history=4)


def _fast(name: str, seed: int = 0):
    est = make_estimator(name, seed)
    if name == "temporal":
        est.set_params(max_epochs=3)
    if name == "rf":
        est.set_params(clf__n_estimators=20)
    return est


def test_model_names_are_the_interface() -> None:
    """The five names the CV/report code relies on, in order."""
    assert MODEL_NAMES == ("dt", "rf", "hgb", "logreg", "temporal")


def test_unknown_name_lists_valid_ones() -> None:
    """An unknown name raises ModelsError listing MODEL_NAMES."""
    with pytest.raises(ModelsError, match="'dt', 'rf', 'hgb', 'logreg', 'temporal'"):
        make_estimator("svm")


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_fit_predict_proba_clone(name: str, data) -> None:
    """fit returns self; predict gives 0/1; predict_proba rows sum to 1; clone and params round-trip."""
    X, y, _ = data
    est = _fast(name)
    assert est.fit(X, y) is est
    pred = est.predict(X)
    proba = est.predict_proba(X)
    assert pred.shape == y.shape and set(np.unique(pred)) <= {0, 1}
    assert proba.shape == (len(y), 2) and np.allclose(proba.sum(1), 1.0)
    balanced = 0.5 * ((pred[y == 1] == 1).mean() + (pred[y == 0] == 0).mean())
    assert balanced > 0.7, f"{name}: balanced accuracy {balanced:.2f} on its own training data"
    twin = clone(est)
    assert twin.get_params().keys() == est.get_params().keys()
    assert not hasattr(twin, "classes_") or twin is not est


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_seed_reaches_random_state(name: str) -> None:
    """make_estimator(seed=s) sets every random_state to s."""
    params = make_estimator(name, seed=7).get_params()
    states = [v for k, v in params.items() if k.endswith("random_state")]
    assert states and all(s == 7 for s in states)


@pytest.mark.parametrize("name", MEMORYLESS)
def test_memoryless_models_ignore_history(name: str, data) -> None:
    """Scrambling the history columns does not change a memoryless model's output."""
    X, y, _ = data
    est = _fast(name).fit(X, y)
    X2 = X.copy()
    X2[:, 20:] = np.random.default_rng(0).random(X2[:, 20:].shape)
    assert np.array_equal(est.predict_proba(X), est.predict_proba(X2))
