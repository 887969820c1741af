"""Schemathesis, every check and every phase, against a real ``graspprim serve`` process started with an API key.

The run is what a new user would type (``schemathesis run http://127.0.0.1:PORT/openapi.json --checks all``)
with a fixed seed and bounded examples (``GRASPPRIM_SCHEMATHESIS_EXAMPLES``, default 10 per operation; the
coverage phase adds its boundary cases), and fails on any finding. One substitution:
``positive_data_acceptance`` runs as ``positive_data_acceptance_documented`` (``schemathesis_hooks.py``), which
lets through exactly the two documented refusals JSON Schema cannot express. The two slow planners
(three-finger, floating-visual: ~2.5 s per run at the defaults) are excluded to keep the run within a minute;
flat-object and stability-ga stand for the planner routes (their bodies are built by the same code).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from graspprim.service.testing import cached_artifacts, free_port, start_server
from tests.helpers import REPO
from tests.service.schemathesis_hooks import documented_refusal

MAX_EXAMPLES = int(os.environ.get("GRASPPRIM_SCHEMATHESIS_EXAMPLES", "10"))
KEY_ENV = "GRASPPRIM_SCHEMA_TEST_KEY"
KEY = "schemathesis-k3y"


@pytest.fixture(scope="module")
def keyed_server():
    port = free_port()
    proc = start_server(cached_artifacts(), port, env={KEY_ENV: KEY, "GRASPPRIM_MAX_POINTS": "500"},
                        api_key_env=KEY_ENV)
    try:
        yield port
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_schemathesis_all_checks_all_phases_no_finding(keyed_server, tmp_path) -> None:
    exe = Path(sys.executable).with_name("schemathesis")
    cmd = [str(exe), "run", f"http://127.0.0.1:{keyed_server}/openapi.json", "--checks", "all",
           "--exclude-checks", "positive_data_acceptance", "--phases", "examples,coverage,fuzzing,stateful",
           "--seed", "20261217", "--max-examples", str(MAX_EXAMPLES), "--workers", "1",
           "-H", f"X-API-Key: {KEY}", "--exclude-path-regex", r"^/v1/plan/(three-finger|floating-visual)$",
           "--no-color"]
    env = {**os.environ, "SCHEMATHESIS_HOOKS": "tests.service.schemathesis_hooks",
           "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out[-6000:]
    assert "Tested: 11" in out and "Stateful" in out, out[-3000:]  # every selected operation ran, all phases
    assert "positive_data_acceptance_documented" not in out  # (a failure of the substitute would name it)


@pytest.mark.parametrize(("path", "media", "body", "field", "documented"), [
    ("/v1/plan/flat-object", "application/json", {"phi_deg": 40.0}, "body.phi_deg", True),  # > 31.2 default
    ("/v1/plan/flat-object", "application/json", {"phi_deg": 40.0, "alpha_deg": 60.0}, "body.phi_deg", False),
    ("/v1/plan/flat-object", "application/json", {"height": 0.5}, "body.height", False),
    ("/v1/grasp", "application/octet-stream", b"\x00" * 13, "body", True),
    ("/v1/grasp", "multipart/form-data", {"cloud": b"PNG"}, "body.cloud", True),
    ("/v1/grasp", "application/json", {"points": []}, "body.points", False),  # JSON limits are in the schema
    ("/v1/stop", "application/json", {}, "body.angle_deg", False),
])
def test_documented_refusals_are_narrow(path, media, body, field, documented) -> None:
    assert documented_refusal("POST", path, media, body, 422, field) is documented
    assert documented_refusal("POST", path, media, body, 400, field) is False
