"""A compiled predictor for the decision tree: one stop decision in well under a microsecond, in-process.

sklearn's one-row ``predict`` spends ~130 us in input validation. :class:`CompiledTree` takes a validated
fitted tree (:func:`~graspprim.models.checks.check_tree`) and generates plain Python ``if``/``else`` source from
its node arrays -- only integers and ``repr`` of finite floats enter the source, never a string read from a
file -- compiles it with :func:`compile`, and keeps the flat node arrays as a fallback walk. Leaves return the
same class and probability as ``predict``/``predict_proba`` (the leaf value normalised the same way).

Two entry points: :meth:`CompiledTree.decide` takes one group as the sensors give it ``(M, T, P, A_bin)`` --
plus ``L_bin``, the servo load's 0.05 N·m bin, for a tree of the ``paper+load`` input set
(:mod:`graspprim.models.inputs`; :attr:`CompiledTree.inputs` says which) -- and :meth:`CompiledTree.decide_row`
takes a feature row (the tree's input columns, or a full design-matrix row).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from sklearn.pipeline import Pipeline
from sklearn.tree import DecisionTreeClassifier

from graspprim.models.checks import check_tree
from graspprim.models.errors import ModelsError
from graspprim.models.features import CurrentGroup, n_current_features
from graspprim.models.inputs import DEFAULT_INPUTS, INPUT_SETS, check_inputs, has_load

__all__ = ["CompiledTree"]

_MAX_GENERATED_DEPTH = 80  # CPython's tokenizer allows at most 100 indentation levels


def _group_expr(j: int, thr: float) -> str:
    """Condition ``x[j] <= thr`` written against ``(M, T, P, A[, L])`` (L: the load bin of ``paper+load``)."""
    binary = 0.0 <= thr < 1.0
    if j < 3:
        return f"M != {j + 1}" if binary else f"(1.0 if M == {j + 1} else 0.0) <= {thr!r}"
    if j < 19:
        ref = f"T[{j - 3}]" if j < 11 else f"P[{j - 11}]"
        return f"not {ref}" if binary else f"{ref} <= {thr!r}"
    return f"A <= {thr!r}" if j == 19 else f"L <= {thr!r}"


def _inputs_of_width(n_features: int) -> str:
    """Input set of a tree reading ``n_features`` group columns (20: ``paper``, 21: ``paper+load``)."""
    for name in INPUT_SETS:
        if n_current_features(name) == n_features:
            return name
    return DEFAULT_INPUTS


class CompiledTree:
    """Flat-array and generated-code evaluation of one fitted binary decision tree.

    Attributes:
        classes: The classifier's ``classes_`` (length 2).
        n_features: Input columns of the tree.
        depth: Depth of the tree.
        source: The generated Python source (for inspection).
        inputs: Input set the tree reads (``paper`` or ``paper+load``; a ``paper+load`` tree's
            :meth:`decide` needs ``L_bin``).
    """

    def __init__(self, tree: Any, classes: np.ndarray, *, group_input: bool, inputs: str = DEFAULT_INPUTS) -> None:
        check_tree(tree, None, where="CompiledTree")
        if len(classes) != 2 or int(tree.n_outputs) != 1:
            raise ModelsError(f"CompiledTree needs a single-output binary tree, got classes {list(classes)}")
        self.classes = np.asarray(classes)
        self.n_features = int(tree.n_features)
        self.left = [int(v) for v in tree.children_left]
        self.right = [int(v) for v in tree.children_right]
        self.feature = [int(v) for v in tree.feature]
        self.threshold = [float(v) for v in tree.threshold]
        # sklearn >= 1.4 stores each node's class fractions in value; predict_proba returns them as they are.
        proba = np.asarray(tree.value, dtype=np.float64)[:, 0, :]
        self._leaf_proba = proba
        labels = self.classes[np.argmax(proba, axis=1)]
        self.leaf = [(lab.item(), float(p)) for lab, p in zip(labels, proba[:, 1], strict=True)]
        self.depth = int(tree.max_depth)
        self.inputs = check_inputs(inputs)
        self._needs_load = has_load(inputs)
        self._group_input = group_input and self.n_features <= n_current_features(inputs)
        self.source = self._generate() if self.depth <= _MAX_GENERATED_DEPTH else ""
        namespace: dict[str, Any] = {"__builtins__": {}, "LEAF": tuple(self.leaf)}
        if self.source:
            exec(compile(self.source, "<graspprim-compiled-tree>", "exec"), namespace)  # noqa: S102 - own source
            self._decide_row = namespace["decide_row"]
            self._decide_group = namespace.get("decide_group")
        else:
            self._decide_row, self._decide_group = self.walk, None

    @classmethod
    def from_sklearn(cls, model: Pipeline | DecisionTreeClassifier, inputs: str | None = None) -> CompiledTree:
        """Compile a fitted ``dt`` pipeline (``CurrentGroup`` + tree) or a bare fitted ``DecisionTreeClassifier``.

        ``inputs`` (the card's input set) defaults to the one of the tree's width: 20 group columns ``paper``,
        21 ``paper+load``.

        Raises:
            ModelsError: if the model is not a fitted decision tree (optionally behind ``CurrentGroup``).
            ArtifactError: if the tree's node arrays fail validation.
        """
        steps = model.steps if isinstance(model, Pipeline) else [("clf", model)]
        tree_est = steps[-1][1]
        if not isinstance(tree_est, DecisionTreeClassifier) or not hasattr(tree_est, "tree_"):
            raise ModelsError(f"CompiledTree needs a fitted DecisionTreeClassifier, got {type(tree_est).__name__}")
        first = steps[0][1]
        if len(steps) > 2 or (len(steps) == 2 and not isinstance(first, CurrentGroup)):
            raise ModelsError("CompiledTree supports only CurrentGroup followed by a DecisionTreeClassifier")
        width = first.n_features if len(steps) == 2 else int(tree_est.n_features_in_)
        inputs = check_inputs(inputs) if inputs is not None else _inputs_of_width(width)
        if len(steps) == 2 and width != n_current_features(inputs):
            raise ModelsError(f"the tree reads {width} group columns but input set {inputs!r} has "
                              f"{n_current_features(inputs)}")
        group_input = len(steps) == 2 or tree_est.n_features_in_ == n_current_features(inputs)
        return cls(tree_est.tree_, tree_est.classes_, group_input=group_input, inputs=inputs)

    def _generate(self) -> str:
        row_lines = ["def decide_row(x):"]
        group_lines = ["def decide_group(M, T, P, A, L):" if self._needs_load else "def decide_group(M, T, P, A):"]

        def emit(node: int, indent: int) -> None:
            pad = "    " * indent
            if self.left[node] == -1:
                row_lines.append(f"{pad}return LEAF[{node}]")
                group_lines.append(f"{pad}return LEAF[{node}]")
                return
            j, thr = self.feature[node], self.threshold[node]
            row_lines.append(f"{pad}if x[{j}] <= {thr!r}:")
            group_lines.append(f"{pad}if {_group_expr(j, thr)}:")
            emit(self.left[node], indent + 1)
            row_lines.append(f"{pad}else:")
            group_lines.append(f"{pad}else:")
            emit(self.right[node], indent + 1)

        emit(0, 1)
        lines = row_lines + ([""] + group_lines if self._group_input else [])
        return "\n".join(lines) + "\n"

    def walk(self, x: Sequence[float]) -> tuple[Any, float]:
        """Flat-array walk over a feature row (no generated code); returns ``(class, p_hold)``."""
        node = 0
        left, right, feature, threshold = self.left, self.right, self.feature, self.threshold
        while left[node] != -1:
            node = left[node] if x[feature[node]] <= threshold[node] else right[node]
        return self.leaf[node]

    def decide_row(self, x: Sequence[float]) -> tuple[Any, float]:
        """Decision for one feature row.

        Args:
            x: The tree's input columns (length ``n_features``) or a longer design-matrix row whose leading
                columns they are (a list/tuple is fastest).

        Returns:
            ``(class, p_hold)``: the predicted ``stop`` label and the probability of ``stop = 1`` (stopping now
            gives a firm, delicate hold), equal to sklearn's ``predict`` / ``predict_proba[:, 1]``.
        """
        return self._decide_row(x)

    def decide(self, M: int, T: Sequence[int], P: Sequence[int], A_bin: int,
               L_bin: int | None = None) -> tuple[Any, float]:
        """Decision for one group as the sensors give it.

        Args:
            M: Primitive 1 (fingertip), 2 (palm) or 3 (wrapping).
            T: 8 tactile bits; P: 8 suction bits (0/1).
            A_bin: Motor-angle bin 0..35 (5 degree bins).
            L_bin: Servo-load bin 0..49 (:func:`graspprim.models.inputs.load_bin`); required by a ``paper+load``
                tree, ignored by a ``paper`` one.

        Returns:
            ``(class, p_hold)`` as :meth:`decide_row`.

        Raises:
            ModelsError: a ``paper+load`` tree called without ``L_bin``.
        """
        if self._needs_load:
            if L_bin is None:
                raise ModelsError("this tree reads the servo load (input set 'paper+load'); pass L_bin")
            if self._decide_group is None:
                return self.walk([float(M == 1), float(M == 2), float(M == 3), *T, *P, A_bin, L_bin])
            return self._decide_group(M, T, P, A_bin, L_bin)
        if self._decide_group is None:
            return self.walk([float(M == 1), float(M == 2), float(M == 3), *T, *P, A_bin])
        return self._decide_group(M, T, P, A_bin)

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Labels for many rows (n,), via :meth:`decide_row` (for checks, not speed)."""
        return np.asarray([self._decide_row(row)[0] for row in np.asarray(X).tolist()])

    def apply_row(self, x: Sequence[float]) -> int:
        """Index of the leaf a feature row reaches (flat-array walk)."""
        node = 0
        while self.left[node] != -1:
            node = self.left[node] if x[self.feature[node]] <= self.threshold[node] else self.right[node]
        return node

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Probabilities (n, 2) in ``classes`` order, exactly sklearn's leaf fractions (for checks, not speed)."""
        leaves = [self.apply_row(row) for row in np.asarray(X).tolist()]
        return self._leaf_proba[np.asarray(leaves, dtype=np.int64)].reshape(len(leaves), 2)
