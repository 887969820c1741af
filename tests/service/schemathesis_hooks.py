"""Schemathesis hooks for ``tests/service/test_schema.py`` (loaded with ``SCHEMATHESIS_HOOKS``).

One check, ``positive_data_acceptance_documented``, replaces the built-in ``positive_data_acceptance``: the same
check, except for the two refusals of schema-valid requests that JSON Schema cannot express and that the schema
documents in prose. Each is matched narrowly (route, media type, status 422, the field named):

* ``POST /v1/plan/flat-object`` with ``phi_deg`` above ``alpha_deg``: a bound that names another field
  (JSON Schema cannot compare two values); the description of ``phi_deg`` states it.
* ``POST /v1/grasp`` with a binary body (``application/octet-stream`` or a ``multipart/form-data`` upload)
  whose bytes are not a cloud (not 12-byte float32 triples, not a ``.ply`` / ``.pcd`` / ``.npy`` file, fewer
  than 50 points): ``format: binary`` has no structure to state.

Anything else a positive case gets refused with is a failure, as in the built-in check.
"""

from __future__ import annotations

import json

import schemathesis
from schemathesis.specs.openapi.checks import positive_data_acceptance

_FLAT_OBJECT_ALPHA_DEFAULT = 31.2  # FlatObjectParams.alpha_deg


def _field(response) -> str | None:
    try:
        return json.loads(response.content).get("field")
    except (ValueError, AttributeError):
        return None


def documented_refusal(method: str, path: str, media_type: str | None, body, status: int, field: str | None) -> bool:
    """True for the two documented, schema-inexpressible refusals (see the module docstring)."""
    if status != 422 or method.upper() != "POST":
        return False
    if path == "/v1/plan/flat-object" and field == "body.phi_deg" and isinstance(body, dict):
        phi, alpha = body.get("phi_deg"), body.get("alpha_deg", _FLAT_OBJECT_ALPHA_DEFAULT)
        return isinstance(phi, int | float) and isinstance(alpha, int | float) and phi > alpha
    if path == "/v1/grasp" and (media_type or "").split(";")[0] in ("application/octet-stream",
                                                                   "multipart/form-data"):
        return field in ("body", "body.cloud")
    return False


@schemathesis.check
def positive_data_acceptance_documented(ctx, response, case):
    """``positive_data_acceptance`` minus :func:`documented_refusal`."""
    try:
        return positive_data_acceptance(ctx, response, case)
    except AssertionError:
        if documented_refusal(case.operation.method, case.operation.path, case.media_type, case.body,
                              response.status_code, _field(response)):
            return None
        raise
