"""POST /v1/grasp with primitive models loaded: the rule's and the model's primitive per candidate, model choice."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from fastapi.testclient import TestClient

from graspprim.features.synthetic import box_surface, with_table
from graspprim.models.primitive import GEOMETRY_FEATURES, annotate_candidates, make_primitive_estimator
from graspprim.service.app import create_app
from graspprim.service.config import Settings
from graspprim.service.testing import make_artifacts


def _save_chooser(folder, seed: int = 0) -> None:
    """A primitive chooser trained on synthetic geometry: fingertip below 25 mm width, else palm (never wrapping)."""
    from graspprim.models.artifacts import save_artifact
    from graspprim.models.card import build_card

    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 0.12, size=(80, len(GEOMETRY_FEATURES)))
    y = np.where(X[:, 0] < 0.025, "fingertip", "palm")
    est = make_primitive_estimator(seed).fit(X, y)
    card = build_card(task="primitive", model="primitive", estimator=est, features=GEOMETRY_FEATURES, history=None,
                      dataset=None, n_rows=len(y), n_positives=None, fit_seconds=0.0, seed=seed, cv=None)
    save_artifact(est, card, folder)


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """``dt`` (stop), ``primitive`` (make_artifacts' chooser) and ``tipping`` (no wrapping) in one folder."""
    out = make_artifacts(tmp_path_factory.mktemp("grasp-learned"), models=("dt", "primitive"))
    _save_chooser(out / "tipping")
    return out


@pytest.fixture(scope="module")
def client(models):
    with TestClient(create_app(Settings(models_dir=models, max_points=5000))) as c:
        yield c


@pytest.fixture(scope="module")
def cloud() -> list[list[float]]:
    rng = np.random.default_rng(2345)
    return with_table(box_surface((0.04, 0.06, 0.08), 1500, rng)[0], 800, rng).tolist()


@pytest.fixture(scope="module")
def rule_only(tmp_path_factory, models, cloud) -> dict:
    """The answer of a service without a primitive model."""
    only_dt = tmp_path_factory.mktemp("rule-only")
    shutil.copytree(models / "dt", only_dt / "dt")
    with TestClient(create_app(Settings(models_dir=only_dt, max_points=5000))) as c:
        return c.post("/v1/grasp", json={"points": cloud}).json()


def test_without_a_primitive_model_the_learned_choice_is_null(rule_only) -> None:
    assert rule_only["candidates"] and rule_only["primitive_model"] is None and rule_only["primitive_learned"] is None
    assert all(c["primitive_learned"] is None and c["primitive_learned_proba"] is None for c in rule_only["candidates"])


@pytest.mark.parametrize("name", [None, "primitive", "tipping"])
def test_every_candidate_has_the_rule_and_the_model_choice(client, models, cloud, rule_only, name) -> None:
    from graspprim.models.artifacts import load_artifact
    from graspprim.service.routes.grasp import select_response

    r = client.post("/v1/grasp", json={"points": cloud}, params={"primitive_model": name} if name else None)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["primitive_model"] == (name or "primitive")  # default: the first primitive model in name order
    # the rule's fields are those of a service without a model: existing clients see the same answer
    assert body["primitive"] == rule_only["primitive"]
    assert _rule_fields(body["candidates"]) == _rule_fields(rule_only["candidates"])
    assert body["primitive_learned"] == body["candidates"][0]["primitive_learned"]
    for c in body["candidates"]:
        proba = c["primitive_learned_proba"]
        assert set(proba) == {"fingertip", "palm", "wrapping"} and sum(proba.values()) == pytest.approx(1.0)
        assert c["primitive_learned"] == max(proba, key=proba.get)
    # the model's choice from the candidate's geometry and the box frame's height, as in process
    estimator, _ = load_artifact(models / body["primitive_model"])
    plain = select_response(np.asarray(cloud))["candidates"]  # the same pipeline without a model
    assert annotate_candidates(estimator, plain, _frame_height(cloud)) == body["candidates"]
    if name == "tipping":
        assert all(c["primitive_learned_proba"]["wrapping"] == 0.0 for c in body["candidates"])


def _rule_fields(candidates: list[dict]) -> list[dict]:
    return [{k: v for k, v in c.items() if not k.startswith("primitive_learned")} for c in candidates]


def _frame_height(cloud) -> float:
    from graspprim.features.selection import select_grasps

    return float(select_grasps(np.asarray(cloud)).frame.extents[2])


@pytest.mark.parametrize(("name", "why"), [("nope", "is not loaded"), ("dt", "has task 'stop'")])
def test_an_unknown_primitive_model_is_a_404_naming_the_field(client, cloud, name, why) -> None:
    r = client.post("/v1/grasp", json={"points": cloud}, params={"primitive_model": name})
    assert r.status_code == 404, r.text
    assert r.json()["field"] == "query.primitive_model"
    assert why in r.json()["error"] and "['primitive', 'tipping']" in r.json()["error"]


def test_a_bad_primitive_model_name_is_a_422_naming_the_field(client, cloud) -> None:
    r = client.post("/v1/grasp", json={"points": cloud}, params={"primitive_model": "../dt"})
    assert r.status_code == 422 and r.json()["field"] == "query.primitive_model"


def test_no_candidate_still_names_the_model(client) -> None:
    body = client.post("/v1/grasp", json={"points": [[0.0, 0.0, 0.0]] * 100}).json()  # no grasp follows
    assert body["candidates"] == [] and body["reason"]
    assert body["primitive_model"] == "primitive" and body["primitive_learned"] is None


def test_the_openapi_schema_documents_both_choices(client) -> None:
    spec = client.get("/openapi.json").json()
    post = spec["paths"]["/v1/grasp"]["post"]
    assert any(p["name"] == "primitive_model" and p["in"] == "query" for p in post["parameters"])
    assert "404" in post["responses"]
    schemas = spec["components"]["schemas"]
    assert {"primitive", "primitive_learned", "primitive_learned_proba"} <= set(schemas["Candidate"]["properties"])
    assert {"primitive", "primitive_learned", "primitive_model"} <= set(schemas["GraspResponse"]["properties"])


def test_annotate_candidates_reads_the_geometry_in_the_training_order() -> None:
    est = make_primitive_estimator(0).fit(np.array([[0.01, 0, 0, 0, 0, 0.1]] * 5 + [[0.08, 0, 0, 0, 0, 0.1]] * 5),
                                          ["fingertip"] * 5 + ["wrapping"] * 5)
    cands = [{"width": 0.01, "thickness": 0.0, "smoothness": 0.0, "curvature": 0.0, "relative_position": 0.0,
              "primitive": "palm"},
             {"width": 0.08, "thickness": 0.0, "smoothness": 0.0, "curvature": 0.0, "relative_position": 0.0,
              "primitive": "palm"},
             {"width": None, "thickness": 0.0, "smoothness": 0.0, "curvature": 0.0, "relative_position": 0.0,
              "primitive": "palm"}]
    out = annotate_candidates(est, cands, 0.1)
    assert [c["primitive_learned"] for c in out] == ["fingertip", "wrapping", None]
    assert out[0]["primitive_learned_proba"] == {"fingertip": 1.0, "palm": 0.0, "wrapping": 0.0}
    assert [c["primitive"] for c in out] == ["palm"] * 3 and "primitive_learned" not in cands[0]
    from graspprim.models.errors import DatasetColumnsError

    with pytest.raises(DatasetColumnsError, match="predicts"):
        annotate_candidates(make_primitive_estimator(0).fit(np.zeros((4, 6)), [0, 1, 0, 1]), cands, 0.1)
