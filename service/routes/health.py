"""``GET /v1/health`` and ``GET /metrics``."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import Response
from prometheus_client import CONTENT_TYPE_LATEST

from graspprim.service.deps import StateDep
from graspprim.service.schemas import Health

__all__ = ["router"]

router = APIRouter(tags=["health"])


@router.get("/v1/health", response_model=Health, summary="Liveness and loaded models")
async def health(state: StateDep) -> Health:
    """``ok`` when every artifact folder loaded; ``degraded`` when some failed (listed in ``errors``)."""
    reg = state.registry
    return Health(status="degraded" if reg.errors else "ok", models=len(reg.models),
                  default_stop_model=reg.default_stop_name(), errors=dict(reg.errors))


@router.get("/metrics", summary="Prometheus metrics", response_class=Response,
            responses={200: {"content": {"text/plain": {"schema": {"type": "string"}, "example":
                       "graspprim_http_requests_total{method=\"POST\",route=\"/v1/stop\",status=\"200\"} 12.0\n"}},
                             "description": "Prometheus text exposition format 0.0.4"}})
async def metrics(state: StateDep) -> Response:
    """Request counts and latency histograms by route, decisions by model, stream activity, model versions."""
    return Response(state.metrics.exposition(), media_type=CONTENT_TYPE_LATEST)
