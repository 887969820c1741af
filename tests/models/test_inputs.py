"""Input sets: ``paper`` keeps today's design matrix byte for byte; ``paper+load`` adds the servo load, binned for
the tree and raw for the others; a request for the load on data without it names the column and what to do."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pandas as pd
import pytest

from graspprim.models.artifacts import load_artifact, save_artifact
from graspprim.models.card import build_card
from graspprim.models.compiled import CompiledTree
from graspprim.models.errors import DatasetColumnsError, ModelsError
from graspprim.models.features import design_matrix, feature_names, history_of, n_current_features
from graspprim.models.inputs import (
    LOAD_BIN_NM,
    N_LOAD_BINS,
    available_inputs,
    binned_load_for,
    card_inputs,
    load_bin,
    load_bins,
    parse_inputs,
)
from graspprim.models.registry import MEMORYLESS, make_estimator
from graspprim.models.sources import stack_groups
from tests.helpers import synthetic_groups

#: sha256 of (X, y, episode) bytes of ``design_matrix(synthetic_groups(40), h)`` computed with the code before
#: input sets existed (commit a64df43): the ``paper`` set must keep producing exactly these bytes.
PAPER_DESIGN_SHA256 = {0: "7df7d7ca1669f6564d31ba25c13b3789c2b98cb4274d9f12d57c1830f00efd04",
                       8: "986b1706c518a2b85a132393c132dfac9fe6c0b949b849e122f2269817c3cf4c"}


def _sha(X: np.ndarray, y: np.ndarray, e: np.ndarray) -> str:
    return hashlib.sha256(X.tobytes() + y.tobytes() + e.tobytes()).hexdigest()


@pytest.mark.parametrize("history", [0, 8])
def test_paper_design_matrix_is_byte_identical_to_before(history: int) -> None:
    """The default and explicit ``paper`` give the pre-input-set bytes, with or without an L_Nm column present."""
    plain = synthetic_groups(40)
    with_load = synthetic_groups(40, load=True)
    assert plain.equals(with_load.drop(columns=["L_Nm"]))  # the load is additive: nothing else moved
    for groups in (plain, with_load):
        assert _sha(*design_matrix(groups, history)) == PAPER_DESIGN_SHA256[history]
        assert _sha(*design_matrix(groups, history, "paper", binned_load=True)) == PAPER_DESIGN_SHA256[history]


def test_paper_load_adds_one_column_per_slot_binned_for_the_tree() -> None:
    groups = synthetic_groups(12, load=True)
    X_raw, y, _ = design_matrix(groups, 2, "paper+load")
    X_bin, _, _ = design_matrix(groups, 2, "paper+load", binned_load=True)
    X_paper, y_paper, _ = design_matrix(groups, 2)
    assert X_raw.shape[1] == 21 + 22 * 2 == len(feature_names(2, "paper+load"))
    assert feature_names(0, "paper+load")[-1] == "L_Nm" and feature_names(0, "paper+load", True)[-1] == "L_bin"
    assert np.array_equal(y, y_paper)
    assert np.array_equal(X_raw[:, :20], X_paper[:, :20])  # the paper's group first, unchanged
    ordered = groups.sort_values(["episode_index", "group_index"], kind="stable")
    assert np.allclose(X_raw[:, 20], ordered["L_Nm"].to_numpy(np.float32))
    assert np.array_equal(X_bin[:, 20], load_bins(ordered["L_Nm"].to_numpy()))
    # lag 1 of every row that has one is the previous group's load, in the same encoding
    valid = X_raw[:, 21 + 21] == 1
    assert valid.any() and np.allclose(X_raw[1:, 21 + 20][valid[1:]], X_raw[:-1, 20][valid[1:]])
    assert history_of(X_raw.shape[1], "paper+load") == 2 and n_current_features("paper+load") == 21


def test_load_bins_cover_the_servo_range_in_005_nm_steps() -> None:
    """Bins of 0.05 N·m over 0-2.5 N·m; the free closing (~0.2) and a firm wrap (~0.6) land bins apart; the
    vectorised and the scalar bin (the service's) agree on every value, edges included."""
    assert N_LOAD_BINS == 50 and LOAD_BIN_NM == 0.05
    values = np.r_[-0.3, 0.0, 0.049999, 0.05, 0.1, 0.15, 0.2, 0.6, 1.0, 2.0, 2.45, 2.5, 7.0,
                   np.random.default_rng(0).uniform(-0.1, 3.0, 500)]
    assert [load_bin(v) for v in values] == load_bins(values).tolist()
    assert load_bin(-0.3) == 0 and load_bin(7.0) == 49 and load_bin(2.0) == 40
    assert load_bin(0.6) - load_bin(0.2) >= 7


def test_paper_load_on_a_table_without_the_load_names_the_column_and_the_fix() -> None:
    groups = synthetic_groups(6)
    assert available_inputs(groups) == ("paper",)
    with pytest.raises(DatasetColumnsError, match=r"'L_Nm'.*--inputs paper"):
        design_matrix(groups, 0, "paper+load")
    bad = synthetic_groups(6, load=True)
    bad.loc[3, "L_Nm"] = np.nan
    with pytest.raises(DatasetColumnsError, match="'L_Nm' has 1 missing"):
        design_matrix(bad, 0, "paper+load")
    with pytest.raises(ModelsError, match=r"unknown input set 'load'.*paper\+load"):
        design_matrix(groups, 0, "load")
    with pytest.raises(ModelsError, match="unknown input set"):
        parse_inputs("paper,torque")
    assert parse_inputs(" paper+load , paper,paper") == ("paper+load", "paper")


def test_stacking_datasets_names_the_one_without_load() -> None:
    a, b = synthetic_groups(6, load=True), synthetic_groups(4, seed=5)
    with pytest.raises(DatasetColumnsError, match=r"\['real'\] lack"):
        stack_groups([a, b], ["sim", "real"], "paper+load")
    both = stack_groups([a, b], ["sim", "real"])
    assert "L_Nm" not in both and both["episode_index"].is_unique is False
    assert both.groupby("episode_index")["dataset"].nunique().max() == 1  # no episode spans two datasets
    assert both["episode_index"].nunique() == 10
    assert (both.loc[both["dataset"] == "real", "dataset_episode_index"].unique() == np.arange(4)).all()


@pytest.mark.parametrize("model", ["dt", "logreg", "temporal"])
def test_every_model_fits_paper_load_and_reads_the_load(model: str) -> None:
    """Each model trains on its paper+load matrix; changing only L changes its scores (it reads the column)."""
    groups = synthetic_groups(30, load=True)
    X, y, _ = design_matrix(groups, 2, "paper+load", binned_load_for(model))
    est = make_estimator(model, 0, "paper+load")
    if model == "temporal":
        est.set_params(max_epochs=3)
    est.fit(X, y)
    shifted = X.copy()
    shifted[:, 20] = 0.0 if not binned_load_for(model) else 0
    p, q = est.predict_proba(X)[:, 1], est.predict_proba(shifted)[:, 1]
    assert not np.allclose(p, q)
    if model in MEMORYLESS:
        assert est.steps[0][1].n_features == 21


def test_compiled_paper_load_tree_matches_sklearn_and_needs_the_load_bin(tmp_path) -> None:
    groups = synthetic_groups(30, load=True)
    X, y, _ = design_matrix(groups, 0, "paper+load", binned_load=True)
    est = make_estimator("dt", 0, "paper+load").fit(X, y)
    assert 20 in set(est.steps[-1][1].tree_.feature.tolist())  # the tree splits on the load bin
    card = build_card(task="stop", model="dt", estimator=est, features=feature_names(0, "paper+load", True),
                      history=0, dataset=None, n_rows=len(y), n_positives=int(y.sum()), fit_seconds=0.0, seed=0,
                      cv=None, inputs="paper+load")
    save_artifact(est, card, tmp_path / "dt")
    loaded, card2 = load_artifact(tmp_path / "dt")
    assert card_inputs(card2) == "paper+load" and json.loads((tmp_path / "dt" / "model_card.json").read_text())[
        "inputs"] == "paper+load"
    compiled = CompiledTree.from_sklearn(loaded)
    assert compiled.inputs == "paper+load" and "def decide_group(M, T, P, A, L):" in compiled.source
    proba = loaded.predict_proba(X)[:, 1]
    for row, p in zip(X.tolist(), proba, strict=True):
        M = 1 + int(np.argmax(row[:3]))
        got = compiled.decide(M, [int(v) for v in row[3:11]], [int(v) for v in row[11:19]], int(row[19]),
                              int(row[20]))
        assert got[1] == p
    with pytest.raises(ModelsError, match="servo load.*L_bin"):
        compiled.decide(1, [0] * 8, [0] * 8, 3)


def test_old_cards_read_as_paper() -> None:
    assert card_inputs({"task": "stop"}) == "paper"
    with pytest.raises(ModelsError, match="unknown input set"):
        card_inputs({"inputs": "paper+vision"})
    tree = make_estimator("dt").fit(*design_matrix(synthetic_groups(10), 0)[:2])
    assert CompiledTree.from_sklearn(tree).inputs == "paper"


def test_groups_table_order_does_not_matter_for_paper_load() -> None:
    groups = synthetic_groups(8, load=True)
    shuffled = groups.sample(frac=1.0, random_state=1)
    a = design_matrix(groups, 3, "paper+load")[0]
    b = design_matrix(pd.DataFrame(shuffled), 3, "paper+load")[0]
    assert np.array_equal(a, b)
