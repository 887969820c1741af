"""Serving on a robot's network (issue 16, section 3): no bind beyond loopback without an API key unless
``--allow-unauthenticated`` (a warning at start), reload guarded as the configuration says, and an OpenAPI
schema that tells the truth about it."""

from __future__ import annotations

import http.client
import subprocess
import sys

import pytest
from fastapi.testclient import TestClient

from graspprim.service.app import create_app
from graspprim.service.config import Settings, is_loopback_host
from graspprim.service.testing import cached_artifacts, free_port, start_server

RELOAD = "/v1/models/{name}/reload"


@pytest.mark.parametrize(("host", "loopback"), [
    ("127.0.0.1", True), ("127.3.4.5", True), ("::1", True), ("[::1]", True), ("localhost", True),
    ("0.0.0.0", False), ("::", False), ("192.168.1.20", False), ("10.0.0.7", False), ("no-such-host.invalid", False),
])
def test_loopback_hosts(host, loopback) -> None:
    assert is_loopback_host(host) is loopback


def test_settings_refuse_a_bind_beyond_loopback_without_a_key() -> None:
    with pytest.raises(ValueError, match="beyond loopback") as info:
        Settings(models_dir=cached_artifacts(), host="0.0.0.0")
    assert "--api-key-env" in str(info.value) and "--allow-unauthenticated" in str(info.value)
    assert Settings(models_dir=cached_artifacts(), host="0.0.0.0", api_key="k").api_key is not None
    assert Settings(models_dir=cached_artifacts(), host="0.0.0.0", allow_unauthenticated=True).allow_unauthenticated
    assert Settings(models_dir=cached_artifacts(), host="localhost").api_key is None


def test_serve_refuses_with_a_message_that_says_how_to_set_a_key() -> None:
    run = subprocess.run([sys.executable, "-m", "graspprim.service.cli", "--models", str(cached_artifacts()),
                          "--host", "0.0.0.0", "--port", str(free_port())],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    assert "beyond loopback" in run.stderr and "--api-key-env GRASPPRIM_KEY" in run.stderr
    assert "Traceback" not in run.stderr


def test_allow_unauthenticated_serves_and_warns_at_start() -> None:
    port = free_port()
    proc = start_server(cached_artifacts(), port, host="0.0.0.0", extra_args=("--allow-unauthenticated",))
    try:
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        conn.request("POST", "/v1/models/dt/reload")  # from loopback: allowed without a key
        r = conn.getresponse()
        assert r.status == 200 and r.read()
        conn.request("POST", "/v1/models/dt/reload", headers={"X-Forwarded-For": "203.0.113.5"})
        r = conn.getresponse()  # as a reverse proxy on this host forwards a remote client: refused
        assert r.status == 403 and b"--api-key-env" in r.read()
        conn.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    stderr = proc.stderr.read().decode()
    assert "WARNING:  serving on 0.0.0.0 without an API key (--allow-unauthenticated)" in stderr, stderr


def _reload_op(app) -> dict:
    return TestClient(app).get("/openapi.json").json()["paths"][RELOAD]["post"]


def test_with_a_key_the_schema_requires_it_and_a_wrong_key_is_401() -> None:
    app = create_app(Settings(models_dir=cached_artifacts(), host="0.0.0.0", api_key="s3cret"))
    op = _reload_op(app)
    assert op["security"] == [{"APIKeyHeader": []}] and "401" in op["responses"] and "403" not in op["responses"]
    with TestClient(app, client=("192.0.2.7", 40000)) as c:  # another host, with and without the key
        assert c.post("/v1/models/dt/reload").status_code == 401
        assert c.post("/v1/models/dt/reload", headers={"X-API-Key": "s3cre"}).status_code == 401
        assert c.post("/v1/models/dt/reload", headers={"X-API-Key": "s3cret"}).status_code == 200


def test_without_a_key_reload_is_loopback_only_and_the_schema_says_so() -> None:
    app = create_app(Settings(models_dir=cached_artifacts(), host="0.0.0.0", allow_unauthenticated=True))
    op = _reload_op(app)
    assert "security" not in op and "403" in op["responses"] and "401" not in op["responses"]
    assert "loopback" in op["description"]
    with TestClient(app, client=("192.0.2.7", 40000)) as c:
        r = c.post("/v1/models/dt/reload")
        assert r.status_code == 403 and "--api-key-env" in r.json()["error"]
        assert c.post("/v1/stop", json={"mode": 1, "tactile": [0] * 8, "pressure": [0] * 8,
                                        "angle_deg": 10}).status_code == 200  # decisions stay open
    with TestClient(app, client=("127.0.0.1", 40000)) as c:
        assert c.post("/v1/models/dt/reload").status_code == 200
    with TestClient(app, client=("::1", 40000)) as c:
        assert c.post("/v1/models/dt/reload").status_code == 200
