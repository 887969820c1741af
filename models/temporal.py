"""A small GRU over the last k data groups (+ the current one), wrapped as an sklearn classifier.

The paper's tree sees one group at a time. This model reads the window that :func:`~graspprim.models.features.
design_matrix` already puts into each row (current group, then lags 1..k with validity flags), orders it oldest
first, runs a one-layer GRU over it and maps the last hidden state to ``p(stop)``.

Training is deterministic for a given ``random_state`` (``torch.manual_seed``, deterministic algorithms, one
thread; the global torch settings are restored afterwards) and runs on the CPU. Class imbalance (2-5 % positives)
is handled with ``pos_weight = n_neg / n_pos`` in the logistic loss (``class_weight="balanced"``), so the default
decision threshold 0.5 balances recall and specificity. Early stopping watches the weighted loss on a held-out
``val_fraction`` of the training *episodes*, which are recovered from the ``lag1_valid`` flag (0 at an episode's
first group, since rows come in episode then group order) unless ``groups`` is passed to :meth:`fit`. Patience
8 / at most 60 epochs: on a held-out fifth of ``default_510`` episodes this gave recall 0.93 / specificity 0.73,
against 0.76 / 0.79 with patience 4 / 30 epochs (the loss on ~80 positives is noisy).

Persistence: the fitted weights live in ``weights_`` as a dict of numpy arrays, and the torch module is rebuilt
from them on first use, so skops stores plain arrays and never a pickled torch object.
"""

from __future__ import annotations

import numpy as np
import torch
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_array, check_is_fitted, check_X_y

from graspprim.models.features import N_ANGLE_BINS, history_of, n_current_features
from graspprim.models.inputs import DEFAULT_INPUTS, check_inputs

__all__ = ["TemporalClassifier"]


class _GRUNet(torch.nn.Module):
    def __init__(self, n_inputs: int, hidden: int) -> None:
        super().__init__()
        self.gru = torch.nn.GRU(n_inputs, hidden, batch_first=True)
        self.head = torch.nn.Linear(hidden, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # x: (batch, time, n_inputs)
        _, h = self.gru(x)
        return self.head(h[-1]).squeeze(-1)


def windows_from_X(X: np.ndarray, history: int, inputs: str = DEFAULT_INPUTS) -> np.ndarray:
    """Reshape design-matrix rows into windows.

    Args:
        X: float32 (n, f + (f + 1) k) from :func:`design_matrix` (f = 20 for ``paper``, 21 for ``paper+load``).
        history: Number of lags to use (<= k of X).
        inputs: Input set of X.

    Returns:
        float32 (n, history + 1, f + 1): oldest lag first, current group last; the last input is the validity
        flag (1 for the current group); ``A_bin`` is scaled to [0, 1]; the raw load L (N·m, ``paper+load``)
        stays as it is (its range, ~0-2.5, is already that of the other inputs).
    """
    f = n_current_features(inputs)
    n = X.shape[0]
    out = np.zeros((n, history + 1, f + 1), np.float32)
    out[:, history, :f] = X[:, :f]
    out[:, history, f] = 1.0
    for j in range(1, history + 1):
        start = f + (f + 1) * (j - 1)
        out[:, history - j, :] = X[:, start:start + f + 1]
    out[:, :, 19] /= N_ANGLE_BINS - 1  # A_bin is column 19 in every input set
    return out


class TemporalClassifier(ClassifierMixin, BaseEstimator):
    """GRU stop classifier over the current group and up to ``history`` previous groups.

    Args:
        history: Lags read from X (``None``: all lags X carries).
        hidden: GRU hidden size.
        max_epochs: Upper bound on training epochs.
        patience: Epochs without validation improvement before stopping.
        batch_size: Minibatch size (rows).
        learning_rate: Adam learning rate.
        val_fraction: Fraction of training episodes held out for early stopping (0 disables it).
        class_weight: ``"balanced"`` (positive weight n_neg / n_pos) or ``None``.
        threshold: Decision threshold on ``p(stop)`` used by :meth:`predict`.
        random_state: Seed of initialisation, shuffling and the validation split.
        inputs: Input set of the X it reads (``paper`` or ``paper+load``; the slot width follows from it).
    """

    inputs = DEFAULT_INPUTS  # class default: estimators saved before input sets existed read ``paper``

    def __init__(self, history: int | None = None, hidden: int = 32, max_epochs: int = 60, patience: int = 8,
                 batch_size: int = 256, learning_rate: float = 3e-3, val_fraction: float = 0.2,
                 class_weight: str | None = "balanced", threshold: float = 0.5, random_state: int = 0,
                 inputs: str = DEFAULT_INPUTS) -> None:
        self.history = history
        self.hidden = hidden
        self.max_epochs = max_epochs
        self.patience = patience
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.val_fraction = val_fraction
        self.class_weight = class_weight
        self.threshold = threshold
        self.random_state = random_state
        self.inputs = inputs

    # -- helpers -------------------------------------------------------------------------------------------
    def _history_for(self, n_features: int) -> int:
        k = history_of(n_features, self.inputs)
        if self.history is None:
            return k
        if not 0 <= self.history <= k:
            raise ValueError(f"history={self.history} but X carries {k} lags")
        return int(self.history)

    def _episodes(self, X: np.ndarray, groups) -> np.ndarray:
        if groups is not None:
            return np.asarray(groups)
        f = n_current_features(self.inputs)
        if X.shape[1] > f:  # lag1_valid == 0 marks the first group of an episode
            return np.cumsum(X[:, 2 * f] < 0.5)
        return np.arange(X.shape[0]) // 50  # no history: contiguous blocks stand in for episodes

    def _build(self) -> _GRUNet:
        net = _GRUNet(n_current_features(self.inputs) + 1, self.hidden)
        net.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in self.weights_.items()})
        net.eval()
        return net

    # -- sklearn API ---------------------------------------------------------------------------------------
    def fit(self, X, y, groups=None):
        """Train on design-matrix rows.

        Args:
            X: float32 (n, 20 + 21 k).
            y: Binary labels (n,).
            groups: Optional episode id per row (n,) for the early-stopping split.

        Returns:
            self, with ``classes_``, ``n_features_in_``, ``history_``, ``weights_``, ``n_epochs_``,
            ``best_val_loss_``.
        """
        X, y = check_X_y(X, y, dtype=np.float32)
        check_inputs(self.inputs)
        check_classification_targets(y)
        self.classes_, y_idx = np.unique(y, return_inverse=True)
        if len(self.classes_) != 2:
            raise ValueError(f"TemporalClassifier needs two classes in y, got {self.classes_.tolist()}")
        if self.class_weight not in ("balanced", None):
            raise ValueError(f"class_weight must be 'balanced' or None, got {self.class_weight!r}")
        self.n_features_in_ = X.shape[1]
        self.history_ = self._history_for(X.shape[1])
        windows = windows_from_X(X, self.history_, self.inputs)
        target = y_idx.astype(np.float32)
        rng = np.random.default_rng(self.random_state)
        episodes = self._episodes(X, groups)
        uniq = np.unique(episodes)
        n_val = int(round(self.val_fraction * len(uniq))) if len(uniq) >= 5 else 0
        val_eps = rng.permutation(uniq)[:n_val]
        is_val = np.isin(episodes, val_eps)
        if n_val and (target[~is_val].sum() == 0 or target[is_val].sum() == 0):
            is_val[:] = False  # too few positives to split: train on everything, fixed epochs
        pos = max(float(target[~is_val].sum()), 1.0)
        pos_weight = (float((~is_val).sum()) - pos) / pos if self.class_weight == "balanced" else 1.0

        previous = (torch.get_num_threads(), torch.are_deterministic_algorithms_enabled())
        torch.set_num_threads(1)
        torch.use_deterministic_algorithms(True)
        try:
            torch.manual_seed(self.random_state)
            self._train(windows, target, is_val, pos_weight, rng)
        finally:
            torch.set_num_threads(previous[0])
            torch.use_deterministic_algorithms(previous[1])
        return self

    def _train(self, windows, target, is_val, pos_weight, rng) -> None:
        net = _GRUNet(windows.shape[2], self.hidden)
        opt = torch.optim.Adam(net.parameters(), lr=self.learning_rate)
        loss_fn = torch.nn.BCEWithLogitsLoss(pos_weight=torch.tensor(pos_weight, dtype=torch.float32))
        xt, yt = torch.from_numpy(windows), torch.from_numpy(target)
        train_idx = np.flatnonzero(~is_val)
        val_idx = torch.from_numpy(np.flatnonzero(is_val))
        best, best_state, stale, epochs = np.inf, None, 0, 0
        for _ in range(self.max_epochs):
            epochs += 1
            net.train()
            order = torch.from_numpy(rng.permutation(train_idx))
            for b in range(0, len(order), self.batch_size):
                idx = order[b:b + self.batch_size]
                opt.zero_grad()
                loss_fn(net(xt[idx]), yt[idx]).backward()
                opt.step()
            if len(val_idx) == 0:
                continue
            net.eval()
            with torch.no_grad():
                val = float(loss_fn(net(xt[val_idx]), yt[val_idx]))
            if val < best - 1e-4:
                best, stale = val, 0
                best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
            else:
                stale += 1
                if stale >= self.patience:
                    break
        if best_state is not None:
            net.load_state_dict(best_state)
        self.weights_ = {k: v.detach().cpu().numpy().copy() for k, v in net.state_dict().items()}
        self.n_epochs_ = epochs
        self.best_val_loss_ = float(best) if np.isfinite(best) else None
        self._net = None

    def predict_proba(self, X) -> np.ndarray:
        """Class probabilities, float64 (n, 2) in ``classes_`` order."""
        check_is_fitted(self, "weights_")
        X = check_array(X, dtype=np.float32)
        if X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {X.shape[1]} features, but TemporalClassifier was fitted with "
                             f"{self.n_features_in_}")
        if getattr(self, "_net", None) is None:
            self._net = self._build()
        with torch.no_grad():
            windows = torch.from_numpy(windows_from_X(X, self.history_, self.inputs))
            logits = self._net(windows).numpy().astype(np.float64)
        p = 1.0 / (1.0 + np.exp(-logits))
        return np.column_stack([1.0 - p, p])

    def predict(self, X) -> np.ndarray:
        """Labels (n,): ``classes_[1]`` where ``p(stop) >= threshold``."""
        return self.classes_[(self.predict_proba(X)[:, 1] >= self.threshold).astype(int)]

    def __getstate__(self) -> dict:
        state = dict(super().__getstate__())
        state.pop("_net", None)  # rebuilt from weights_; never persist a torch object
        return state
