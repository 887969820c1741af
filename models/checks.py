"""Structural checks of fitted estimators loaded from disk: tree node arrays, boosting predictors, GRU weights.

skops rebuilds ``sklearn.tree._tree.Tree`` and the boosting ``TreePredictor`` from arrays without bounds checks,
so a tampered file could make prediction read out of bounds or loop. :func:`validate_estimator` walks a loaded
estimator (pipelines, forests, boosting, our own classes) and checks every tree: children in range and after
their parent (so every walk ends), each non-root node with exactly one parent, split features below the number
of input features, finite thresholds, value arrays of the declared shape, finite and non-negative.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.ensemble._hist_gradient_boosting.predictor import TreePredictor
from sklearn.tree._tree import Tree

from graspprim.models.errors import ArtifactError

__all__ = ["check_hgb_predictor", "check_tree", "validate_estimator"]


def _check_links(left: np.ndarray, right: np.ndarray, internal: np.ndarray, where: str) -> None:
    n = len(left)
    idx = np.arange(n)
    for name, child in (("children_left", left), ("children_right", right)):
        bad = internal & ((child <= idx) | (child >= n))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ArtifactError(f"{where}: node {i} has {name} {int(child[i])}, expected in ({i}, {n})")
    parents = np.bincount(np.concatenate([left[internal], right[internal]]).astype(np.int64), minlength=n)
    if n and (parents[0] != 0 or (parents[1:] != 1).any()):
        i = int(np.flatnonzero(parents[1:] != 1)[0]) + 1 if (parents[1:] != 1).any() else 0
        raise ArtifactError(f"{where}: node {i} has {int(parents[i])} parents, expected exactly one (root: none)")


def check_tree(tree: Tree, n_features: int | None, where: str = "tree") -> None:
    """Validate one sklearn ``Tree``.

    Args:
        tree: The ``tree_`` of a fitted decision tree.
        n_features: Input features the owning estimator was fitted with (``None``: use ``tree.n_features``).
        where: Name used in the error message.

    Raises:
        ArtifactError: naming the node and the array that fails.
    """
    n = int(tree.node_count)
    left, right = np.asarray(tree.children_left), np.asarray(tree.children_right)
    feature, threshold = np.asarray(tree.feature), np.asarray(tree.threshold)
    value = np.asarray(tree.value)
    if n < 1 or any(len(a) != n for a in (left, right, feature, threshold)):
        raise ArtifactError(f"{where}: node arrays do not all have node_count = {n} entries")
    if n_features is not None and int(tree.n_features) != int(n_features):
        raise ArtifactError(f"{where}: tree has n_features {tree.n_features}, estimator {n_features}")
    leaf = (left == -1) & (right == -1)
    internal = ~leaf
    _check_links(left, right, internal, where)
    bad = internal & ((feature < 0) | (feature >= int(tree.n_features)))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ArtifactError(f"{where}: node {i} splits on feature {int(feature[i])}, expected 0..{tree.n_features - 1}")
    if not np.isfinite(threshold[internal]).all():
        raise ArtifactError(f"{where}: a split threshold is not finite")
    expected = (n, int(tree.n_outputs), int(tree.max_n_classes))
    if value.shape != expected:
        raise ArtifactError(f"{where}: value array has shape {value.shape}, expected {expected}")
    if not np.isfinite(value).all() or (value < 0).any():
        raise ArtifactError(f"{where}: value array has non-finite or negative entries")


def check_hgb_predictor(pred: TreePredictor, n_features: int | None, where: str = "predictor") -> None:
    """Validate one gradient-boosting ``TreePredictor`` (same rules as :func:`check_tree`)."""
    nodes = pred.nodes
    n = len(nodes)
    if n < 1:
        raise ArtifactError(f"{where}: has no nodes")
    leaf = nodes["is_leaf"].astype(bool)
    internal = ~leaf
    left, right = nodes["left"].astype(np.int64), nodes["right"].astype(np.int64)
    _check_links(left, right, internal, where)
    feat = nodes["feature_idx"].astype(np.int64)
    if n_features is not None and (internal & ((feat < 0) | (feat >= n_features))).any():
        raise ArtifactError(f"{where}: a node splits on a feature outside 0..{n_features - 1}")
    numeric = internal & ~nodes["is_categorical"].astype(bool)
    if not np.isfinite(nodes["num_threshold"][numeric]).all() or not np.isfinite(nodes["value"]).all():
        raise ArtifactError(f"{where}: a threshold or leaf value is not finite")
    categorical = internal & nodes["is_categorical"].astype(bool)
    if categorical.any():
        n_sets = len(pred.raw_left_cat_bitsets)
        if (nodes["bitset_idx"][categorical] >= n_sets).any():
            raise ArtifactError(f"{where}: a categorical node points past the {n_sets} bitsets")


def _check_temporal(est: Any) -> None:
    from graspprim.models.temporal import _GRUNet

    weights = getattr(est, "weights_", None)
    if weights is None:
        return
    from graspprim.models.features import n_current_features
    from graspprim.models.inputs import INPUT_SETS

    inputs = getattr(est, "inputs", "paper")
    if inputs not in INPUT_SETS:
        raise ArtifactError(f"TemporalClassifier has input set {inputs!r}; expected one of {list(INPUT_SETS)}")
    n_inputs = n_current_features(inputs) + 1
    expected = {k: tuple(v.shape) for k, v in _GRUNet(n_inputs, int(est.hidden)).state_dict().items()}
    got = {k: tuple(np.shape(v)) for k, v in weights.items()}
    if got != expected:
        raise ArtifactError(f"TemporalClassifier weights have shapes {got}, expected {expected}")
    for k, v in weights.items():
        if not isinstance(v, np.ndarray) or v.dtype != np.float32 or not np.isfinite(v).all():
            raise ArtifactError(f"TemporalClassifier weight {k!r} is not a finite float32 array")


def validate_estimator(est: Any, n_features: int | None = None, _seen: set[int] | None = None) -> int:
    """Walk a fitted estimator and validate every tree and weight array it holds.

    Args:
        est: A loaded estimator (or a list/tuple/dict of them).
        n_features: Input width inherited from the owner (overridden by ``est.n_features_in_``).

    Returns:
        Number of trees and predictors checked.

    Raises:
        ArtifactError: on the first structural defect.
    """
    seen = _seen if _seen is not None else set()
    if id(est) in seen or est is None or isinstance(est, str | bytes | int | float | np.ndarray | np.generic):
        return 0
    seen.add(id(est))
    if isinstance(est, Tree):
        check_tree(est, n_features)
        return 1
    if isinstance(est, TreePredictor):
        check_hgb_predictor(est, n_features)
        return 1
    if isinstance(est, list | tuple):
        return sum(validate_estimator(e, n_features, seen) for e in est)
    if isinstance(est, dict):
        return sum(validate_estimator(e, n_features, seen) for e in est.values())
    if not hasattr(est, "__dict__") or not type(est).__module__.startswith(("sklearn", "graspprim")):
        return 0
    if type(est).__name__ == "TemporalClassifier":
        _check_temporal(est)
    width = getattr(est, "n_features_in_", n_features)
    if type(est).__name__ == "Pipeline":  # each step has its own input width
        return sum(validate_estimator(step, None, seen) for _, step in est.steps)
    return sum(validate_estimator(v, width, seen) for v in vars(est).values())
