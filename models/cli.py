"""``graspprim train``: fit one model on a whole dataset and write its artifact folder.

Examples::

    graspprim train /work/datasets/default_510 --model dt --out artifacts/dt
    graspprim train /work/datasets/default_510 --model temporal --out artifacts/temporal --seed 1
    graspprim train /tmp/mix_all --model primitive --out artifacts/primitive

Stop models (``dt, rf, hgb, logreg, temporal``) train on every paper-style group (label ``stop``) with the
design matrix of :mod:`graspprim.models.features`; ``primitive`` trains the primitive-choice tree of
:mod:`graspprim.models.primitive` on a ``--primitive-mix all`` dataset with geometry. The folder gets
``model.skops`` and ``model_card.json`` (:mod:`graspprim.models.card`), including a cheap grouped CV summary
unless ``--cv-folds 0``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import typer

__all__ = ["TRAINABLE", "train", "train_model"]

TRAINABLE = ("dt", "rf", "hgb", "logreg", "temporal", "primitive")


def _train_stop(dataset: Path, model: str, seed: int, history: int, cv_folds: int) -> tuple[Any, dict[str, Any]]:
    from graspprim.dataset.groups import groups_view
    from graspprim.dataset.reader import load_frames
    from graspprim.models.card import build_card, grouped_cv_summary
    from graspprim.models.errors import DatasetColumnsError
    from graspprim.models.features import feature_names
    from graspprim.models.registry import MEMORYLESS, make_estimator

    X, y, episodes = _design(groups_view(load_frames(dataset)), history)
    n_pos = int(y.sum())
    if n_pos == 0 or n_pos == len(y):
        raise DatasetColumnsError(f"column 'stop' is {'0' if n_pos == 0 else '1'} in every group of {dataset}; "
                                  "a stop classifier needs both positives and negatives")
    start = time.perf_counter()
    estimator = make_estimator(model, seed).fit(X, y)
    fit_s = time.perf_counter() - start
    cv = grouped_cv_summary(lambda: make_estimator(model, seed), X, y, episodes, cv_folds, seed) if cv_folds else None
    names = feature_names(history)
    extra = {"model_inputs": names[:20] if model in MEMORYLESS else names, "label": "stop"}
    card = build_card(task="stop", model=model, estimator=estimator, features=names, history=history,
                      dataset=dataset, n_rows=len(y), n_positives=n_pos, fit_seconds=fit_s, seed=seed, cv=cv,
                      extra=extra)
    return estimator, card


def _design(groups: Any, history: int) -> tuple[Any, Any, Any]:
    from graspprim.models.features import design_matrix

    return design_matrix(groups, history)


def _train_primitive(dataset: Path, seed: int, cv_folds: int) -> tuple[Any, dict[str, Any]]:
    from graspprim.dataset.reader import load_episodes, load_frames
    from graspprim.models.card import build_card
    from graspprim.models.primitive import (
        GEOMETRY_FEATURES,
        compare_with_rule,
        make_primitive_estimator,
        primitive_table,
        training_rows,
    )

    frames = load_frames(dataset)
    table = primitive_table(load_episodes(dataset), frames[["episode_index", "stop"]])
    X, y, _ = training_rows(table)
    start = time.perf_counter()
    estimator = make_primitive_estimator(seed).fit(X, y)
    fit_s = time.perf_counter() - start
    cv = compare_with_rule(table, seed=seed, n_splits=cv_folds) if cv_folds and table["object"].nunique() > 1 else None
    card = build_card(task="primitive", model="primitive", estimator=estimator, features=GEOMETRY_FEATURES,
                      history=None, dataset=dataset, n_rows=len(y), n_positives=None, fit_seconds=fit_s, seed=seed,
                      cv=cv, extra={"label": "primitive of a successful episode",
                                    "n_episodes_with_geometry": len(table)})
    return estimator, card


def train_model(dataset: Path, model: str, out: Path, seed: int = 0, history: int = 8,
                cv_folds: int = 5) -> dict[str, Any]:
    """Fit ``model`` on ``dataset`` and write the artifact folder ``out``; returns the model card.

    Raises:
        ModelsError: unknown model name (listing :data:`TRAINABLE`).
        DatasetColumnsError: the dataset cannot train this model (no positives, no geometry...).
        DatasetFormatError: the dataset files break the schema.
    """
    from graspprim.models.artifacts import save_artifact
    from graspprim.models.errors import ModelsError

    if model not in TRAINABLE:
        raise ModelsError(f"unknown model {model!r}; expected one of {list(TRAINABLE)}")
    if history < 0:
        raise ModelsError(f"history must be >= 0, got {history}")
    if model == "primitive":
        estimator, card = _train_primitive(Path(dataset), seed, cv_folds)
    else:
        estimator, card = _train_stop(Path(dataset), model, seed, history, cv_folds)
    save_artifact(estimator, card, Path(out))
    return card


def train(
    dataset: Path = typer.Argument(..., help="Dataset folder (LeRobot v3.0, written by graspprim collect)."),
    model: str = typer.Option(..., "--model", help="dt | rf | hgb | logreg | temporal | primitive."),
    out: Path = typer.Option(..., "--out", help="Artifact folder to write (model.skops + model_card.json)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the model and of the CV folds."),
    history: int = typer.Option(8, "--history", help="Previous groups appended to each row (stop models)."),
    cv_folds: int = typer.Option(5, "--cv-folds", help="Folds of the grouped CV summary in the card (0: none)."),
) -> None:
    """Train a stop classifier (or the primitive chooser) on a dataset and write a model artifact folder."""
    card = train_model(dataset, model, out, seed=seed, history=history, cv_folds=cv_folds)
    cv = card.get("cv") or {}
    if card["task"] == "stop":
        summary = (f"recall {cv['recall']:.3f}, specificity {cv['specificity']:.3f} ({cv['n_splits']}-fold grouped)"
                   if cv else "no CV summary")
    else:
        summary = (f"held-out objects: hold rate {cv['classifier_hold_rate']:.3f} vs rule {cv['rule_hold_rate']:.3f}"
                   if cv else "no CV summary")
    typer.echo(f"wrote {out}: {card['model']} on {card['training']['n_rows']} rows in "
               f"{card['training']['fit_seconds']:.2f} s; {summary}")
