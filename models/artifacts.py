"""Model artifact folders: ``model.skops`` (skops, never pickle) beside ``model_card.json``.

Loading trusts exactly the non-default types our own models need (:data:`TRUSTED_TYPES`, frozen from
``skops.io.get_untrusted_types`` on files this package wrote); a file that names any other type is refused with
the list of offending types. After loading, every tree and weight array is validated
(:func:`~graspprim.models.checks.validate_estimator`), because skops does not bounds-check tree nodes. Folders
holding ``.pkl``/``.joblib`` files, lacking a card, or with an unknown card format are refused as well.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import skops.io as sio

from graspprim.models.card import CARD_FORMAT, TASKS
from graspprim.models.checks import validate_estimator
from graspprim.models.errors import ArtifactError

__all__ = ["CARD_NAME", "MODEL_NAME", "TRUSTED_TYPES", "load_artifact", "save_artifact"]

MODEL_NAME = "model.skops"
CARD_NAME = "model_card.json"
#: Types beyond skops' defaults that our artifacts contain; frozen from get_untrusted_types on our own files.
TRUSTED_TYPES = (
    "graspprim.models.features.CurrentGroup",
    "graspprim.models.temporal.TemporalClassifier",
    "sklearn.tree._tree.Tree",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
)
_PICKLE_SUFFIXES = (".pkl", ".pickle", ".joblib", ".pt", ".pth", ".dill")


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_artifact(estimator: Any, card: dict[str, Any], out: Path) -> Path:
    """Write ``out/model.skops`` and ``out/model_card.json`` (each atomically).

    Args:
        estimator: A fitted estimator of this package.
        card: The model card (:func:`~graspprim.models.card.build_card`).
        out: Artifact folder (created if needed).

    Returns:
        The folder.

    Raises:
        ArtifactError: if the estimator would need a type outside :data:`TRUSTED_TYPES` to load, or fails
            validation, or the card has no known ``format``/``task``.
    """
    out = Path(out)
    _check_card(card, out / CARD_NAME)
    validate_estimator(estimator)
    data = sio.dumps(estimator)
    untrusted = sorted(set(sio.get_untrusted_types(data=data)) - set(TRUSTED_TYPES))
    if untrusted:
        raise ArtifactError(f"refusing to save: the estimator needs untrusted types {untrusted}")
    out.mkdir(parents=True, exist_ok=True)
    _atomic_write(out / MODEL_NAME, data)
    _atomic_write(out / CARD_NAME, (json.dumps(card, indent=2, sort_keys=False) + "\n").encode("utf-8"))
    return out


def _check_card(card: Any, path: Path) -> None:
    if not isinstance(card, dict):
        raise ArtifactError(f"{path}: model card must be a JSON object")
    if card.get("format") != CARD_FORMAT:
        raise ArtifactError(f"{path}: unknown model card format {card.get('format')!r}, expected {CARD_FORMAT!r}")
    if card.get("task") not in TASKS:
        raise ArtifactError(f"{path}: unknown task {card.get('task')!r}, expected one of {list(TASKS)}")


def load_artifact(folder: Path) -> tuple[Any, dict[str, Any]]:
    """Load and validate an artifact folder.

    Args:
        folder: A folder written by :func:`save_artifact`.

    Returns:
        ``(estimator, card)``.

    Raises:
        ArtifactError: missing folder/card/model file; a pickle-like file present; unknown card format;
            untrusted types in the skops file (named); unreadable skops file; tree or weight arrays that fail
            validation.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ArtifactError(f"{folder}: not an artifact folder")
    pickles = sorted(p.name for p in folder.iterdir() if p.suffix.lower() in _PICKLE_SUFFIXES)
    if pickles:
        raise ArtifactError(f"{folder}: refusing pickle-format files {pickles}; artifacts hold only {MODEL_NAME} "
                            f"(skops) and {CARD_NAME}")
    card_path, model_path = folder / CARD_NAME, folder / MODEL_NAME
    if not card_path.is_file():
        raise ArtifactError(f"{folder}: missing {CARD_NAME}")
    try:
        card = json.loads(card_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ArtifactError(f"{card_path}: not valid JSON ({exc})") from exc
    _check_card(card, card_path)
    if not model_path.is_file():
        raise ArtifactError(f"{folder}: missing {MODEL_NAME}")
    try:
        untrusted = sio.get_untrusted_types(file=model_path)
    except Exception as exc:  # noqa: BLE001 - any parse failure means an unreadable file
        raise ArtifactError(f"{model_path}: not a readable skops file ({exc})") from exc
    unknown = sorted(set(untrusted) - set(TRUSTED_TYPES))
    if unknown:
        raise ArtifactError(f"{model_path}: untrusted types {unknown}; only {list(TRUSTED_TYPES)} are allowed")
    try:
        estimator = sio.load(model_path, trusted=list(TRUSTED_TYPES))
    except Exception as exc:  # noqa: BLE001
        raise ArtifactError(f"{model_path}: could not be loaded ({type(exc).__name__}: {exc})") from exc
    validate_estimator(estimator)
    return estimator, card
