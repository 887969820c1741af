"""Schemathesis against the app's own OpenAPI schema: no server errors, every response matches the schema.

Bounded: 30 examples per operation, positive and negative data (``GRASPPRIM_SCHEMATHESIS_EXAMPLES`` raises
it). The slow planners (three-finger, floating-visual: ~1.5 s per run at the defaults) and stability-ga (cost
grows with population x generations, which the schema cannot bound) are excluded; flat-object stands for the
planner routes.
"""

from __future__ import annotations

import os

import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import response_schema_conformance

from graspprim.service.app import create_app
from graspprim.service.config import Settings
from graspprim.service.testing import cached_artifacts

MAX_EXAMPLES = int(os.environ.get("GRASPPRIM_SCHEMATHESIS_EXAMPLES", "30"))
app = create_app(Settings(models_dir=cached_artifacts(), max_points=2000))
schema = schemathesis.openapi.from_asgi("/openapi.json", app).exclude(
    path_regex=r"^/v1/plan/(three-finger|floating-visual|stability-ga)$")
schema.config.generation.update(modes=[schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE])


@schema.parametrize()
@settings(max_examples=MAX_EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_server_errors_and_schema_conformance(case) -> None:
    case.call_and_validate(checks=[not_a_server_error, response_schema_conformance])
