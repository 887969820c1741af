"""WS /v1/stop/stream: decisions per message, per-connection history, error replies that keep the stream open."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from graspprim.service.app import create_app
from graspprim.service.config import Settings
from graspprim.service.testing import cached_artifacts, sample_groups


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(models_dir=cached_artifacts()))) as c:
        yield c


def _run(client, model: str, groups: list[dict]) -> list[dict]:
    with client.websocket_connect(f"/v1/stop/stream?model={model}") as ws:
        out = []
        for i, g in enumerate(groups):
            ws.send_text(json.dumps({**g, "seq": i}))
            out.append(ws.receive_json())
        return out


@pytest.mark.parametrize("model", ["dt", "temporal", "logreg"])
def test_stream_equals_batch_in_sequence(client, model) -> None:
    groups = sample_groups(30, seed=3)
    replies = _run(client, model, groups)
    assert [r["seq"] for r in replies] == list(range(30))
    batch = client.post("/v1/stop/batch", params={"model": model}, json={"groups": groups, "sequence": True}).json()
    assert [r["p_hold"] for r in replies] == pytest.approx([d["p_hold"] for d in batch["decisions"]], abs=1e-5)
    assert [r["stop"] for r in replies] == [d["stop"] for d in batch["decisions"]]


def test_history_is_per_connection(client) -> None:
    groups = sample_groups(12, seed=4)
    first = _run(client, "temporal", groups)
    again = _run(client, "temporal", groups)  # a new connection starts with an empty history
    assert [r["p_hold"] for r in first] == pytest.approx([r["p_hold"] for r in again], abs=1e-6)
    independent = client.post("/v1/stop/batch", params={"model": "temporal"},
                              json={"groups": groups, "sequence": False}).json()["decisions"]
    assert [r["p_hold"] for r in first[1:]] != pytest.approx([d["p_hold"] for d in independent[1:]], abs=1e-6)


@pytest.mark.parametrize(("message", "field"), [
    ("not json", None),
    (json.dumps([1, 2]), None),
    (json.dumps({"mode": 1, "tactile": [0] * 8, "pressure": [0] * 8}), "angle_deg"),
    (json.dumps({"mode": 1, "tactile": [0] * 8, "pressure": [0] * 7 + [3], "angle_deg": 3}), "pressure.7"),
    (json.dumps({"mode": 1, "tactile": [0] * 8, "pressure": [0] * 8, "angle_deg": 3, "x": 1}), "x"),
    (json.dumps({"mode": True, "tactile": [0] * 8, "pressure": [0] * 8, "angle_deg": 3}), "mode"),
    (json.dumps({"mode": 1, "tactile": [0] * 8, "pressure": [0] * 8, "angle_deg": 1e9}), "angle_deg"),
    (json.dumps({"mode": 1, "tactile": [0] * 8, "pressure": [0] * 8, "angle_deg": 3, "seq": [1]}), "seq"),
    ("x" * 5000, None),
])
def test_bad_message_gets_error_and_stream_stays_usable(client, message, field) -> None:
    good = sample_groups(2, seed=5)
    with client.websocket_connect("/v1/stop/stream?model=temporal") as ws:
        ws.send_json({**good[0], "seq": "a"})
        first = ws.receive_json()
        ws.send_text(message)
        err = ws.receive_json()
        assert err["error"] and err["field"] == field
        ws.send_json({**good[1], "seq": "b"})
        second = ws.receive_json()
        assert second["seq"] == "b" and "stop" in second
    # the bad message did not enter the history: same as a clean two-message stream
    clean = _run(client, "temporal", good)
    assert [first["p_hold"], second["p_hold"]] == pytest.approx([r["p_hold"] for r in clean], abs=1e-6)


def test_unknown_model_closes_with_error(client) -> None:
    with client.websocket_connect("/v1/stop/stream?model=nope") as ws:
        msg = ws.receive_json()
        assert msg["field"] == "query.model"


def test_stream_metrics(client) -> None:
    _run(client, "dt", sample_groups(3))
    text = client.get("/metrics").text
    assert 'graspprim_stream_messages_total{result="ok"}' in text
    assert "graspprim_stream_decision_seconds_count" in text
