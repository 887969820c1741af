"""Artifact folders: skops round trips, and refusal of pickles, unknown types and tampered tree arrays."""

from __future__ import annotations

import io
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import skops.io as sio
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.pipeline import Pipeline

from graspprim.models.artifacts import CARD_NAME, MODEL_NAME, TRUSTED_TYPES, load_artifact, save_artifact
from graspprim.models.card import CARD_FORMAT
from graspprim.models.errors import ArtifactError
from graspprim.models.features import CurrentGroup, design_matrix
from graspprim.models.registry import MODEL_NAMES, make_estimator
from graspprim.models.synthetic import synthetic_groups

CARD = {"format": CARD_FORMAT, "task": "stop", "model": "dt"}


class Stranger(ClassifierMixin, BaseEstimator):
    """A type no artifact of ours contains."""

    def fit(self, X, y):
        self.classes_ = np.unique(y)
        return self


@pytest.fixture(scope="module")
def data():
    return design_matrix(synthetic_groups(n_episodes=20, n_frames=100), history=2)


@pytest.fixture(scope="module")
def fitted(data):
    X, y, _ = data
    out = {}
    for name in MODEL_NAMES:
        est = make_estimator(name, 0)
        if name == "temporal":
            est.set_params(max_epochs=2)
        if name == "rf":
            est.set_params(clf__n_estimators=5)
        if name == "hgb":
            est.set_params(clf__max_iter=10)
        out[name] = est.fit(X, y)
    return out


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_round_trip_predictions_identical(name: str, fitted, data, tmp_path: Path) -> None:
    """save -> load gives identical predict and predict_proba, and the card back."""
    X, _, _ = data
    save_artifact(fitted[name], CARD, tmp_path / name)
    est, card = load_artifact(tmp_path / name)
    assert card == CARD
    assert np.array_equal(est.predict(X), fitted[name].predict(X))
    assert np.array_equal(est.predict_proba(X), fitted[name].predict_proba(X))


def test_trusted_list_is_exactly_what_our_models_need(fitted) -> None:
    """TRUSTED_TYPES equals the union of skops' untrusted types over every model we persist."""
    from graspprim.models.primitive import make_primitive_estimator

    prim = make_primitive_estimator().fit(np.random.default_rng(0).random((30, 6)), ["palm", "wrapping"] * 15)
    needed = set()
    for est in [*fitted.values(), prim]:
        needed |= set(sio.get_untrusted_types(data=sio.dumps(est)))
    assert needed == set(TRUSTED_TYPES)


def _write(folder: Path, est, card=CARD) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    sio.dump(est, folder / MODEL_NAME)
    (folder / CARD_NAME).write_text(json.dumps(card))
    return folder


def test_tampered_node_array_in_file_is_refused(fitted, tmp_path: Path) -> None:
    """A child index pointing outside the tree, edited inside model.skops, is refused after loading."""
    folder = save_artifact(fitted["dt"], CARD, tmp_path / "dt")
    path = folder / MODEL_NAME
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    hit = 0
    for name, blob in members.items():
        if name.endswith(".npy"):
            arr = np.load(io.BytesIO(blob), allow_pickle=False)
            if arr.dtype.names and "left_child" in arr.dtype.names:
                arr = arr.copy()
                arr["left_child"][0] = 10_000
                buf = io.BytesIO()
                np.save(buf, arr, allow_pickle=False)
                members[name] = buf.getvalue()
                hit += 1
    assert hit == 1
    with zipfile.ZipFile(path, "w") as zf:
        for name, blob in members.items():
            zf.writestr(name, blob)
    with pytest.raises(ArtifactError, match="children_left 10000"):
        load_artifact(folder)


@pytest.mark.parametrize(("field", "value", "match"), [
    ("right_child", 0, "children_right"),
    ("feature", 99, "feature 99"),
    ("threshold", np.nan, "threshold"),
])
def test_tampered_tree_fields_are_refused(fitted, tmp_path: Path, field: str, value, match: str) -> None:
    """Cycles, out-of-range features and non-finite thresholds fail validation with the field named."""
    est = make_estimator("dt").fit(*_small())
    tree = est[-1].tree_
    state = tree.__getstate__()
    nodes = state["nodes"].copy()
    nodes[field][0] = value
    state["nodes"] = nodes
    tree.__setstate__(state)
    with pytest.raises(ArtifactError, match=match):
        load_artifact(_write(tmp_path / field, est))


def _small():
    X, y, _ = design_matrix(synthetic_groups(n_episodes=6, n_frames=60), history=0)
    return X, y


def test_pickle_file_is_refused(fitted, tmp_path: Path) -> None:
    """A folder holding a .pkl (or .joblib) is refused before anything is read."""
    folder = save_artifact(fitted["dt"], CARD, tmp_path / "a")
    (folder / "model.pkl").write_bytes(pickle.dumps(fitted["dt"]))
    with pytest.raises(ArtifactError, match="pickle"):
        load_artifact(folder)


def test_unknown_type_is_refused_and_named(tmp_path: Path) -> None:
    """A skops file naming a type outside TRUSTED_TYPES is refused, listing the type; saving it is refused too."""
    X, y = _small()
    est = Pipeline([("current", CurrentGroup()), ("clf", Stranger())]).fit(X, y)
    with pytest.raises(ArtifactError, match="Stranger"):
        load_artifact(_write(tmp_path / "s", est))
    with pytest.raises(ArtifactError, match="Stranger"):
        save_artifact(est, CARD, tmp_path / "t")


@pytest.mark.parametrize("problem", ["no_card", "bad_format", "bad_task", "not_json", "no_model", "not_skops"])
def test_bad_folders(problem: str, fitted, tmp_path: Path) -> None:
    """Missing card or model, unknown card format or task, or a non-skops model file raise ArtifactError."""
    folder = save_artifact(fitted["dt"], CARD, tmp_path / problem)
    if problem == "no_card":
        (folder / CARD_NAME).unlink()
    elif problem == "bad_format":
        (folder / CARD_NAME).write_text(json.dumps({**CARD, "format": "other/9"}))
    elif problem == "bad_task":
        (folder / CARD_NAME).write_text(json.dumps({**CARD, "task": "dance"}))
    elif problem == "not_json":
        (folder / CARD_NAME).write_text("{")
    elif problem == "no_model":
        (folder / MODEL_NAME).unlink()
    else:
        (folder / MODEL_NAME).write_bytes(b"not a zip")
    with pytest.raises(ArtifactError):
        load_artifact(folder)
    with pytest.raises(ArtifactError, match="not an artifact folder"):
        load_artifact(tmp_path / "missing")


def test_tampered_boosting_predictor_is_refused(data, tmp_path: Path) -> None:
    """A gradient-boosting node pointing outside its predictor fails validation too."""
    X, y, _ = data
    est = make_estimator("hgb").set_params(clf__max_iter=3, clf__early_stopping=False).fit(X, y)
    nodes = est[-1]._predictors[0][0].nodes
    root_internal = int(np.flatnonzero(nodes["is_leaf"] == 0)[0])
    nodes["left"][root_internal] = 9_999
    with pytest.raises(ArtifactError, match="children_left 9999"):
        load_artifact(_write(tmp_path / "hgb", est))
