"""A NumPy forward pass of the temporal (GRU) stop model, for one-row decisions without torch's per-call cost.

:class:`graspprim.models.temporal.TemporalClassifier` keeps its fitted weights as plain arrays (``weights_``,
PyTorch ``state_dict`` names). One torch call on a single window costs ~0.5-1 ms here; the same GRU in NumPy
(hidden 32, a window of 9 groups) takes a few tens of microseconds. :meth:`NumpyGRU.from_estimator` checks
its output against the estimator's own ``predict_proba`` on random rows and refuses (returns ``None``) on any
difference above ``1e-5``, so the service falls back to the estimator rather than serve a different model.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

__all__ = ["NumpyGRU"]

log = logging.getLogger(__name__)
_KEYS = ("gru.weight_ih_l0", "gru.weight_hh_l0", "gru.bias_ih_l0", "gru.bias_hh_l0", "head.weight", "head.bias")


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-x))


class NumpyGRU:
    """``p(stop)`` of a fitted ``TemporalClassifier`` from design-matrix rows (n, n_features_in_)."""

    def __init__(self, weights: dict[str, np.ndarray], history: int, inputs: str = "paper") -> None:
        w = {k: np.asarray(weights[k], dtype=np.float64) for k in _KEYS}
        self.H = w["gru.weight_hh_l0"].shape[1]
        self.W_ih, self.W_hh = w["gru.weight_ih_l0"], w["gru.weight_hh_l0"]
        self.b_ih, self.b_hh = w["gru.bias_ih_l0"], w["gru.bias_hh_l0"]
        self.w_out, self.b_out = w["head.weight"][0], float(w["head.bias"][0])
        self.history = history
        self.inputs = inputs  # the input set of the rows (paper+load: one more column per slot)

    @classmethod
    def from_estimator(cls, est: Any, check_rows: int = 64, seed: int = 0) -> NumpyGRU | None:
        """Build from a fitted ``TemporalClassifier`` and verify against its ``predict_proba``; ``None`` if the
        weights are not the expected one-layer GRU + linear head or the outputs differ."""
        weights = getattr(est, "weights_", None)
        if not isinstance(weights, dict) or any(k not in weights for k in _KEYS) or len(weights) != len(_KEYS):
            return None
        try:
            fast = cls(weights, int(est.history_), getattr(est, "inputs", "paper"))
            rng = np.random.default_rng(seed)
            X = (rng.random((check_rows, int(est.n_features_in_))) < 0.5).astype(np.float32)
            X[:, 19] = rng.integers(0, 36, check_rows)  # A_bin of the current group
            diff = float(np.max(np.abs(fast.p_stop(X) - est.predict_proba(X)[:, 1])))
        except Exception as exc:  # noqa: BLE001 - any mismatch in shapes: keep using the estimator
            log.warning("NumPy GRU not usable: %s", exc)
            return None
        if diff > 1e-5:
            log.warning("NumPy GRU differs from predict_proba by %.2e; using the estimator", diff)
            return None
        return fast

    def p_stop(self, X: np.ndarray) -> np.ndarray:
        """``p(stop)`` for rows X (n, n_features_in_), float64 (n,)."""
        from graspprim.models.temporal import windows_from_X

        win = windows_from_X(np.asarray(X, dtype=np.float32), self.history, self.inputs).astype(np.float64)
        n, steps, _ = win.shape
        H = self.H
        gi_all = win @ self.W_ih.T + self.b_ih  # (n, steps, 3H)
        h = np.zeros((n, H))
        for t in range(steps):
            gi = gi_all[:, t]
            gh = h @ self.W_hh.T + self.b_hh
            r = _sigmoid(gi[:, :H] + gh[:, :H])
            z = _sigmoid(gi[:, H:2 * H] + gh[:, H:2 * H])
            c = np.tanh(gi[:, 2 * H:] + r * gh[:, 2 * H:])
            h = (1.0 - z) * c + z * h
        return _sigmoid(h @ self.w_out + self.b_out)
