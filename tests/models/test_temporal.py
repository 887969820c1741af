"""The GRU stop classifier: determinism, use of history, sklearn behaviour, persistence without torch pickles."""

from __future__ import annotations

import numpy as np
import pytest
import skops.io as sio
import torch
from sklearn.base import clone

from graspprim.models.features import design_matrix
from graspprim.models.synthetic import synthetic_groups
from graspprim.models.temporal import TemporalClassifier, windows_from_X


@pytest.fixture(scope="module")
def data():
    return design_matrix(synthetic_groups(n_episodes=24, n_frames=100), history=4)


def test_same_seed_same_model(data) -> None:
    """Two fits with one seed give bit-identical probabilities; torch's global settings are restored."""
    X, y, _ = data
    threads = torch.get_num_threads()
    a = TemporalClassifier(max_epochs=3, random_state=3).fit(X, y).predict_proba(X)
    b = TemporalClassifier(max_epochs=3, random_state=3).fit(X, y).predict_proba(X)
    assert np.array_equal(a, b)
    assert torch.get_num_threads() == threads and not torch.are_deterministic_algorithms_enabled()


def test_windows_order_oldest_first(data) -> None:
    """The last time step is the current group (valid = 1); earlier steps are lags, oldest first."""
    X, _, _ = data
    w = windows_from_X(X, 4)
    assert w.shape == (len(X), 5, 21)
    assert np.all(w[:, -1, 20] == 1.0)
    assert np.array_equal(w[:, -1, :19], X[:, :19]) and np.array_equal(w[:, -2, :19], X[:, 20:39])


def test_learns_a_history_rule() -> None:
    """A label that depends only on the previous group is learnt (a memoryless model could not)."""
    rng = np.random.default_rng(0)
    n = 3000
    X = np.zeros((n, 20 + 21), np.float32)
    X[:, 0] = 1.0
    X[:, 3] = rng.integers(0, 2, n)  # current T0: noise
    X[:, 20 + 3] = rng.integers(0, 2, n)  # previous T0: the signal
    X[:, 40] = 1.0
    X[::20, 40] = 0.0  # episode starts
    y = (X[:, 23] > 0).astype(int)
    clf = TemporalClassifier(max_epochs=15, hidden=8, learning_rate=1e-2, random_state=0).fit(X, y)
    assert (clf.predict(X) == y).mean() > 0.95
    assert clf.n_epochs_ >= 1 and clf.best_val_loss_ is not None


def test_errors_and_clone(data) -> None:
    """One-class y and a wrong width are refused; clone copies only parameters."""
    X, y, _ = data
    with pytest.raises(ValueError, match="two classes"):
        TemporalClassifier(max_epochs=1).fit(X, np.zeros_like(y))
    clf = TemporalClassifier(max_epochs=1).fit(X, y)
    with pytest.raises(ValueError, match="features"):
        clf.predict(X[:, :41])
    assert not hasattr(clone(clf), "weights_")


def test_skops_round_trip_holds_only_arrays(data) -> None:
    """Persisted state has numpy weights and no torch object; predictions survive the round trip."""
    X, y, _ = data
    clf = TemporalClassifier(max_epochs=2).fit(X, y)
    clf.predict(X)  # builds the cached torch module
    state = clf.__getstate__()
    assert "_net" not in state and all(isinstance(v, np.ndarray) for v in state["weights_"].values())
    blob = sio.dumps(clf)
    assert sio.get_untrusted_types(data=blob) == ["graspprim.models.temporal.TemporalClassifier"]
    back = sio.loads(blob, trusted=["graspprim.models.temporal.TemporalClassifier"])
    assert np.array_equal(back.predict_proba(X), clf.predict_proba(X))
