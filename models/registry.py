"""The stop classifiers by name: the paper's decision tree first, the others beside it.

Every estimator takes the full X of :func:`~graspprim.models.features.design_matrix`; the memoryless ones
(``dt``, ``rf``, ``hgb``, ``logreg``) start with :class:`~graspprim.models.features.CurrentGroup`, which keeps
the current group's 20 columns (21 with the ``paper+load`` input set), so cross-validation treats all models
alike. Class imbalance (2-5 % of groups
are ``stop = 1``) is handled by class weighting, so the default 0.5 threshold balances recall and specificity:

* ``dt``: ``DecisionTreeClassifier(criterion="entropy")`` as in ID3/C4.5 (the paper's tree), with
  ``min_samples_leaf=5`` against single-group leaves and ``class_weight="balanced"``;
* ``rf``: 200 entropy trees, ``min_samples_leaf=2``, ``class_weight="balanced_subsample"``;
* ``hgb``: histogram gradient boosting, ``class_weight="balanced"``, internal early stopping;
* ``logreg``: standardised inputs, L2 logistic regression, ``class_weight="balanced"``;
* ``temporal``: :class:`~graspprim.models.temporal.TemporalClassifier`, a GRU over the current group and the
  previous groups X carries (positive class weighted n_neg / n_pos).
"""

from __future__ import annotations

from sklearn.base import BaseEstimator
from sklearn.ensemble import HistGradientBoostingClassifier, RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.tree import DecisionTreeClassifier

from graspprim.models.errors import ModelsError
from graspprim.models.features import CurrentGroup, n_current_features
from graspprim.models.inputs import DEFAULT_INPUTS, check_inputs
from graspprim.models.temporal import TemporalClassifier

__all__ = ["MEMORYLESS", "MODEL_NAMES", "make_estimator"]

MODEL_NAMES = ("dt", "rf", "hgb", "logreg", "temporal")
#: Models that read only the current group (the first ``n_current_features()`` columns).
MEMORYLESS = ("dt", "rf", "hgb", "logreg")


def make_estimator(name: str, seed: int = 0, inputs: str = DEFAULT_INPUTS) -> BaseEstimator:
    """A fresh, unfitted stop classifier.

    Args:
        name: One of :data:`MODEL_NAMES`.
        seed: ``random_state`` of every randomised step.
        inputs: Input set of the X it will be fitted on (:mod:`graspprim.models.inputs`): the memoryless models
            keep the current group's 20 (``paper``) or 21 (``paper+load``) columns; the GRU reads slots of that
            width. X itself comes from ``design_matrix(groups, history, inputs, binned_load_for(name))``.

    Returns:
        An sklearn estimator with ``fit(X, y)``, ``predict``, ``predict_proba``; memoryless models are a
        ``Pipeline`` whose first step is ``("current", CurrentGroup())`` and last step is ``"clf"``.

    Raises:
        ModelsError: for an unknown name, listing :data:`MODEL_NAMES`, or an unknown input set.
    """
    current = CurrentGroup(n_current_features(check_inputs(inputs)))
    if name == "dt":
        clf = DecisionTreeClassifier(criterion="entropy", min_samples_leaf=5, class_weight="balanced",
                                     random_state=seed)
        return Pipeline([("current", current), ("clf", clf)])
    if name == "rf":
        clf = RandomForestClassifier(n_estimators=200, criterion="entropy", min_samples_leaf=2,
                                     class_weight="balanced_subsample", random_state=seed)
        return Pipeline([("current", current), ("clf", clf)])
    if name == "hgb":
        clf = HistGradientBoostingClassifier(max_iter=100, learning_rate=0.1, class_weight="balanced",
                                             early_stopping=True, random_state=seed)
        return Pipeline([("current", current), ("clf", clf)])
    if name == "logreg":
        clf = LogisticRegression(C=1.0, class_weight="balanced", max_iter=2000, random_state=seed)
        return Pipeline([("current", current), ("scale", StandardScaler()), ("clf", clf)])
    if name == "temporal":
        return TemporalClassifier(random_state=seed, inputs=inputs)
    raise ModelsError(f"unknown model {name!r}; expected one of {list(MODEL_NAMES)}")
