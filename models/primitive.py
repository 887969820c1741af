"""Primitive choice: which grasp primitive to use for an object, learnt from what succeeded in simulation.

Data: a dataset collected with ``--primitive-mix all`` executes every object with each primitive in turn and
records the grasp position's geometry per episode (``geometry_width, thickness, smoothness, curvature,
relative_position, height`` from :func:`~graspprim.dataset.reader.load_episodes`). An episode *succeeded* if
any of its frames has ``stop = 1`` (some moment of closing gives a firm, delicate hold).

Construction of the training set (:func:`primitive_table`, :func:`training_rows`): one row per *successful*
episode, features its six geometry values, target its primitive. An object that several primitives can hold
contributes rows for each, so for a given geometry the classifier learns the primitive that succeeds most often
there, i.e. the per-object highest-hold-rate primitive in the limit of many draws.

Evaluation (:func:`compare_with_rule`): ``GroupKFold`` over objects (held-out objects are never seen in
training). For each held-out object, the classifier's choice is the majority of its predictions over the
object's held-out episodes, and the paper's rule (:class:`~graspprim.features.primitive_rule.PrimitiveRule`,
``classify(width, thickness)`` in metres) is applied the same way. A choice scores the object's observed hold
rate with that primitive; the *oracle* is the primitive with the highest hold rate. Reported: mean hold rate
of each chooser and how often it picks a primitive as good as the oracle's.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator
from sklearn.model_selection import GroupKFold
from sklearn.tree import DecisionTreeClassifier

from graspprim.models.errors import DatasetColumnsError

__all__ = ["GEOMETRY_FEATURES", "PRIMITIVE_NAMES", "annotate_candidates", "candidate_geometry", "compare_with_rule",
           "make_primitive_estimator", "primitive_table", "training_rows"]

GEOMETRY_FEATURES = ["geometry_width", "geometry_thickness", "geometry_smoothness", "geometry_curvature",
                     "geometry_relative_position", "geometry_height"]
PRIMITIVE_NAMES = ("fingertip", "palm", "wrapping")


def make_primitive_estimator(seed: int = 0) -> BaseEstimator:
    """Entropy decision tree with ``min_samples_leaf=5`` over the six geometry values.

    No class weighting: the class frequencies among successful episodes are themselves the signal (a primitive
    that holds more objects should be chosen more often). On the 204-episode mix-all dataset this setting beat
    ``min_samples_leaf=3``, depth-4 and balanced variants in held-out hold rate (seeds 0-2).
    """
    return DecisionTreeClassifier(criterion="entropy", min_samples_leaf=5, random_state=seed)


def primitive_table(episodes: pd.DataFrame, frames: pd.DataFrame) -> pd.DataFrame:
    """One row per episode with geometry: ``episode_index, object, primitive, success`` and the geometry columns.

    Args:
        episodes: :func:`~graspprim.dataset.reader.load_episodes` output.
        frames: Frames or groups with ``episode_index, stop``.

    Returns:
        Episodes whose six geometry values are all finite, with ``success`` (bool: any ``stop = 1``).

    Raises:
        DatasetColumnsError: a column is missing or not numeric; geometry is missing (all NaN); a primitive
            outside fingertip/palm/wrapping.
    """
    for table, name, cols in ((episodes, "episodes", ["episode_index", "object", "primitive", *GEOMETRY_FEATURES]),
                              (frames, "frames", ["episode_index", "stop"])):
        missing = [c for c in cols if c not in table.columns]
        if missing:
            raise DatasetColumnsError(f"{name} table lacks column(s) {missing}")
    for col in GEOMETRY_FEATURES:
        if not pd.api.types.is_numeric_dtype(episodes[col]):
            raise DatasetColumnsError(f"column '{col}' has dtype {episodes[col].dtype}; expected float")
    geometry = episodes[GEOMETRY_FEATURES].to_numpy(np.float64)
    finite = np.isfinite(geometry).all(axis=1)
    if not finite.any():
        raise DatasetColumnsError("the dataset has no geometry (geometry_* columns are all NaN); primitive choice "
                                  "needs it: collect with a graspprim version that stores the episode geometry, "
                                  "with --primitive-mix all")
    bad = ~episodes["primitive"].isin(PRIMITIVE_NAMES)
    if bad.any():
        raise DatasetColumnsError(f"column 'primitive' must be one of {list(PRIMITIVE_NAMES)}, got "
                                  f"{episodes.loc[bad, 'primitive'].iloc[0]!r}")
    success = frames.groupby("episode_index")["stop"].max() > 0
    out = episodes.loc[finite, ["episode_index", "object", "primitive", *GEOMETRY_FEATURES]].reset_index(drop=True)
    out["success"] = success.reindex(out["episode_index"]).fillna(False).to_numpy(bool)
    return out


def training_rows(table: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X, y, objects)`` of the successful episodes: X float64 (n, 6), y primitive names (n,), objects (n,).

    Raises:
        DatasetColumnsError: if no episode succeeded.
    """
    ok = table[table["success"]]
    if ok.empty:
        raise DatasetColumnsError("no positives: no episode has a frame with stop = 1, so no primitive succeeded")
    return ok[GEOMETRY_FEATURES].to_numpy(np.float64), ok["primitive"].to_numpy(str), ok["object"].to_numpy(str)


def candidate_geometry(candidates: list[dict[str, Any]], object_height_m: float) -> np.ndarray:
    """The chooser's design matrix of grasp candidates as ``POST /v1/grasp`` returns them.

    Args:
        candidates: dicts with ``width`` and ``thickness`` (m), ``smoothness``, ``curvature`` and
            ``relative_position`` (dimensionless); ``None`` (JSON null) reads as NaN.
        object_height_m: height of the object's box frame (m), the dataset's ``geometry_height``.

    Returns:
        float64 (n, 6) in :data:`GEOMETRY_FEATURES` order: the same values a ``--primitive-mix all`` collection
        stores per episode from the best candidate of its view.
    """
    keys = [name.removeprefix("geometry_") for name in GEOMETRY_FEATURES[:-1]]
    rows = [[np.nan if c.get(k) is None else float(c[k]) for k in keys] + [float(object_height_m)]
            for c in candidates]
    return np.asarray(rows, dtype=np.float64).reshape(len(candidates), len(GEOMETRY_FEATURES))


def annotate_candidates(estimator: Any, candidates: list[dict[str, Any]],
                        object_height_m: float) -> list[dict[str, Any]]:
    """Copies of ``candidates`` with the learned chooser's choice from each one's geometry.

    Adds ``primitive_learned`` (the most probable primitive name; ``None`` where a geometry value is missing)
    and ``primitive_learned_proba`` (``{fingertip, palm, wrapping}`` -> probability, 0 for a class the model
    never saw; ``None`` with ``primitive_learned``). The rule's ``primitive`` is left as it is.

    Args:
        estimator: fitted classifier over :data:`GEOMETRY_FEATURES` (``predict_proba``, ``classes_``), e.g. the
            estimator of a ``graspprim train --model primitive`` artifact.
        candidates: as :func:`candidate_geometry` takes them.
        object_height_m: height of the object's box frame (m).

    Raises:
        DatasetColumnsError: the estimator does not take the six geometry values, or predicts a class outside
            fingertip/palm/wrapping.
    """
    n_in = getattr(estimator, "n_features_in_", len(GEOMETRY_FEATURES))
    classes = [str(c) for c in getattr(estimator, "classes_", [])]
    if n_in != len(GEOMETRY_FEATURES) or not classes or set(classes) - set(PRIMITIVE_NAMES):
        raise DatasetColumnsError(f"a primitive chooser takes the {len(GEOMETRY_FEATURES)} values "
                                  f"{GEOMETRY_FEATURES} and predicts {list(PRIMITIVE_NAMES)}; this estimator takes "
                                  f"{n_in} and predicts {classes}")
    out = [dict(c, primitive_learned=None, primitive_learned_proba=None) for c in candidates]
    X = candidate_geometry(candidates, object_height_m)
    ok = np.flatnonzero(np.isfinite(X).all(axis=1))
    if len(ok):
        proba = estimator.predict_proba(X[ok])
        for i, p in zip(ok, proba, strict=True):
            by_name = {name: 0.0 for name in PRIMITIVE_NAMES} | {c: float(v) for c, v in zip(classes, p, strict=True)}
            out[i]["primitive_learned"] = max(PRIMITIVE_NAMES, key=lambda n: (by_name[n], -PRIMITIVE_NAMES.index(n)))
            out[i]["primitive_learned_proba"] = by_name
    return out


def _majority(values: list[str]) -> str:
    counts = Counter(values)
    return max(PRIMITIVE_NAMES, key=lambda p: (counts.get(p, 0), -PRIMITIVE_NAMES.index(p)))


def compare_with_rule(table: pd.DataFrame, seed: int = 0, n_splits: int = 5, rule: Any = None) -> dict[str, Any]:
    """Classifier versus the paper's rule on held-out objects (see the module docstring).

    Args:
        table: :func:`primitive_table` output.
        seed: Seed of the classifier and of the fold assignment.
        n_splits: Folds of objects (capped at the number of objects).
        rule: Object with ``classify(width, thickness)``; default ``PrimitiveRule.from_hand()``.

    Returns:
        ``{"splitter", "n_objects", "classifier_hold_rate", "rule_hold_rate", "oracle_hold_rate",
        "classifier_picks_best", "rule_picks_best", "per_object": [...]}``.

    Raises:
        DatasetColumnsError: fewer than two objects, or no success.
    """
    if rule is None:
        from graspprim.features.primitive_rule import PrimitiveRule

        rule = PrimitiveRule.from_hand()
    objects = table["object"].to_numpy(str)
    n_objects = len(np.unique(objects))
    if n_objects < 2:
        raise DatasetColumnsError(f"primitive comparison needs at least two objects, got {n_objects}")
    training_rows(table)  # raises when nothing succeeded
    rates = table.groupby(["object", "primitive"])["success"].mean()
    per_object = []
    splitter = GroupKFold(n_splits=min(n_splits, n_objects), shuffle=True, random_state=seed)
    for train, test in splitter.split(table, groups=objects):
        tr, te = table.iloc[train], table.iloc[test]
        tr = tr[tr["success"]]
        model = None
        if tr["primitive"].nunique() >= 1 and len(tr):
            model = make_primitive_estimator(seed).fit(tr[GEOMETRY_FEATURES].to_numpy(np.float64),
                                                       tr["primitive"].to_numpy(str))
        for obj, rows in te.groupby("object"):
            geom = rows[GEOMETRY_FEATURES].to_numpy(np.float64)
            learnt = _majority(list(model.predict(geom))) if model is not None else "wrapping"
            ruled = _majority([rule.classify(max(w, 0.0), max(t, 0.0)) for w, t in geom[:, :2]])
            tried = {p: float(rates[(obj, p)]) for p in PRIMITIVE_NAMES if (obj, p) in rates.index}
            obj_rates = {p: tried.get(p) for p in PRIMITIVE_NAMES}  # None: never executed
            best = max(tried, key=lambda p: (tried[p], -PRIMITIVE_NAMES.index(p)))
            per_object.append({"object": obj, "classifier": learnt, "rule": ruled, "best": best,
                               "classifier_rate": tried.get(learnt, 0.0), "rule_rate": tried.get(ruled, 0.0),
                               "best_rate": tried[best], "rates": obj_rates})
    frame = pd.DataFrame(per_object)
    return {
        "splitter": "GroupKFold(shuffle=True) by object", "n_splits": min(n_splits, n_objects), "seed": seed,
        "n_objects": n_objects,
        "classifier_hold_rate": float(frame["classifier_rate"].mean()),
        "rule_hold_rate": float(frame["rule_rate"].mean()),
        "oracle_hold_rate": float(frame["best_rate"].mean()),
        # a choice is "best" when its hold rate equals the object's best rate (ties are common: several
        # primitives may hold an object every time)
        "classifier_picks_best": float((frame["classifier_rate"] >= frame["best_rate"]).mean()),
        "rule_picks_best": float((frame["rule_rate"] >= frame["best_rate"]).mean()),
        "per_object": per_object,
    }
