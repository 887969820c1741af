"""``graspprim train``: artifact folders from small on-disk datasets, model cards, and bad datasets."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from graspprim.dataset.synthetic import write_synthetic_dataset
from graspprim.models.artifacts import load_artifact
from graspprim.models.card import dataset_fingerprint
from graspprim.models.cli import train, train_model
from graspprim.models.errors import DatasetColumnsError, ModelsError


def _dataset(root: Path, n: int, n_frames: int = 100, geometry: bool = True) -> Path:
    return write_synthetic_dataset(root, n, n_frames=n_frames, with_geometry=geometry)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return _dataset(tmp_path_factory.mktemp("ds") / "syn", 15)


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command()(train)
    return app


def test_cli_writes_artifact_with_card(dataset: Path, tmp_path: Path) -> None:
    """The typer command writes model.skops + model_card.json; the card carries the promised fields."""
    out = tmp_path / "dt"
    result = CliRunner().invoke(_app(), [str(dataset), "--model", "dt", "--out", str(out), "--seed", "3"])
    assert result.exit_code == 0, result.output
    assert "recall" in result.output
    est, card = load_artifact(out)
    assert card["task"] == "stop" and card["model"] == "dt" and card["history"] == 8
    assert card["features"][:3] == ["M_1", "M_2", "M_3"] and len(card["features"]) == 20 + 21 * 8
    assert card["dataset"]["fingerprint"] == dataset_fingerprint(dataset)
    assert set(card["versions"]) == {"graspprim", "scikit-learn", "torch", "skops", "numpy"}
    assert card["created_at"].endswith("Z") and card["training"]["seed"] == 3
    assert card["training"]["n_positives"] > 0 and card["training"]["n_rows"] > card["training"]["n_positives"]
    cv = card["cv"]
    assert cv is None or (0.0 <= cv["recall"] <= 1.0 and 0.0 <= cv["specificity"] <= 1.0 and cv["n_splits"] == 5)
    assert json.loads((out / "model_card.json").read_text()) == card
    assert est.get_params()["clf__random_state"] == 3


def test_hold_target_round_trip(dataset: Path, tmp_path: Path) -> None:
    """--target hold: the card says task hold, carries the inner-CV tau as decision_threshold and a CV hold-policy
    summary; the artifact loads back with the same estimator classes and P(hold) applies the threshold."""
    from graspprim.dataset.groups import groups_view
    from graspprim.dataset.reader import load_frames
    from graspprim.models.evaluation.hold_policy import TAU_GRID, tune_tau
    from graspprim.models.features import design_matrix
    from graspprim.models.registry import make_estimator

    out = tmp_path / "hold"
    result = CliRunner().invoke(_app(), [str(dataset), "--model", "dt", "--out", str(out), "--target", "hold",
                                         "--cv-folds", "3"])
    assert result.exit_code == 0, result.output + repr(result.exception)
    assert "decision_threshold" in result.output and "hold-ability policy" in result.output
    est, card = load_artifact(out)
    assert card["task"] == "hold" and card["model"] == "dt" and card["label"].startswith("hold-ability")
    assert card["decision_threshold"] in TAU_GRID and card["threshold_tuning"]["grid"] == list(TAU_GRID)
    groups = groups_view(load_frames(dataset)).sort_values(["episode_index", "group_index"]).reset_index(drop=True)
    X, _, _ = design_matrix(groups, 8)
    y_hold = (groups["outcome"] == 1).to_numpy()
    assert card["training"]["n_positives"] == int(y_hold.sum()) and card["training"]["n_rows"] == len(groups)
    tau = tune_tau(lambda: make_estimator("dt", 0), X, groups, np.arange(len(groups)), seed=0)
    assert card["decision_threshold"] == tau  # the tau of inner CV on the whole training set
    hp = card["cv"]["hold_policy"]
    assert len(hp["tau_per_fold"]) == 3 and sum(hp["outcome_rates"][k] for k in ("hold", "drop", "crush")) == \
        pytest.approx(1.0)
    p_hold = est.predict_proba(X)[:, 1]
    assert np.array_equal(p_hold, make_estimator("dt", 0).fit(X, y_hold).predict_proba(X)[:, 1])
    assert type(est.steps[-1][1]).__name__ == "DecisionTreeClassifier"
    with pytest.raises(ModelsError, match="target"):
        train_model(dataset, "dt", tmp_path / "bad", target="crush")
    with pytest.raises(ModelsError, match="hold target"):
        train_model(dataset, "primitive", tmp_path / "bad", target="hold")


def test_temporal_and_primitive_train(dataset: Path, tmp_path: Path) -> None:
    """The temporal model and the primitive chooser train and load back (CV off to stay fast)."""
    card = train_model(dataset, "temporal", tmp_path / "t", cv_folds=0, history=3)
    est, loaded = load_artifact(tmp_path / "t")
    assert loaded == card and card["cv"] is None and est.history_ == 3
    assert not list((tmp_path / "t").glob("*.pt"))
    card = train_model(dataset, "primitive", tmp_path / "p", cv_folds=3)
    est, loaded = load_artifact(tmp_path / "p")
    assert loaded["task"] == "primitive" and loaded["features"][0] == "geometry_width"
    assert set(est.predict(np.zeros((2, 6)))) <= {"fingertip", "palm", "wrapping"}
    assert card["cv"]["n_objects"] == 5


def test_fingerprint_is_stable_and_content_based(dataset: Path, tmp_path: Path) -> None:
    """Same files -> same fingerprint; a changed byte changes it."""
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    assert dataset_fingerprint(copy) == dataset_fingerprint(dataset)
    target = next((copy / "data").rglob("*.parquet"))
    target.write_bytes(target.read_bytes() + b"x")
    assert dataset_fingerprint(copy) != dataset_fingerprint(dataset)


def test_bad_requests(dataset: Path, tmp_path: Path) -> None:
    """Unknown model, a dataset without positives, and primitive training without geometry are refused."""
    with pytest.raises(ModelsError, match="primitive"):
        train_model(dataset, "svm", tmp_path / "x")
    short = _dataset(tmp_path / "short", 3, n_frames=15)  # closing stops before any hold
    with pytest.raises(DatasetColumnsError, match="stop"):
        train_model(short, "dt", tmp_path / "y")
    flat = _dataset(tmp_path / "flat", 4, geometry=False)
    with pytest.raises(DatasetColumnsError, match="geometry"):
        train_model(flat, "primitive", tmp_path / "z")
    assert not (tmp_path / "y").exists() and not (tmp_path / "z").exists()
