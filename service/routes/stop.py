"""``POST /v1/stop`` (one group) and ``POST /v1/stop/batch`` (many): should the hand stop closing now?"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query
from fastapi.concurrency import run_in_threadpool

from graspprim.service.deps import StateDep
from graspprim.service.errors import BadInputError
from graspprim.service.group import GroupValues, angle_bin, mode_number
from graspprim.service.model_registry import NAME_PATTERN
from graspprim.service.schemas import Group, StopBatchRequest, StopBatchResponse, StopDecision, error_responses

__all__ = ["naive_router", "router"]

router = APIRouter(prefix="/v1/stop", tags=["stop"], responses=error_responses(400, 404, 413, 422))
naive_router = APIRouter(prefix="/v1/stop", tags=["benchmark"], responses=error_responses(400, 404, 413, 422))
ModelQuery = Annotated[str | None, Query(pattern=NAME_PATTERN, examples=["dt"], description=(
    "Stop model to use; default: the first model with task `stop` in name order (see GET /v1/models)."))]


def values_of(g: Group) -> GroupValues:
    return mode_number(g.mode), tuple(g.tactile), tuple(g.pressure), angle_bin(g.angle_deg), g.load_nm


@router.post("", response_model=StopDecision, summary="Stop decision for one data group")
async def stop(group: Group, state: StateDep, model: ModelQuery = None) -> StopDecision:
    """One group `{mode, tactile[8], pressure[8], angle_deg}` -> `{stop, p_hold, model, version}`.

    Each call is independent (no history); use the WebSocket `/v1/stop/stream` or `/v1/stop/batch` with
    `sequence: true` for models that read previous groups."""
    m = state.registry.stop_model(model)
    g = values_of(group)
    if m.inline:
        stop_now, p = m.decide(g)
    else:
        stop_now, p = await run_in_threadpool(m.decide, g)
    state.metrics.decision(m.name, stop_now, "http")
    return StopDecision(stop=stop_now, p_hold=p, model=m.name, version=m.version)


@router.post("/batch", response_model=StopBatchResponse, summary="Stop decisions for many groups")
async def stop_batch(body: StopBatchRequest, state: StateDep, model: ModelQuery = None) -> StopBatchResponse:
    """Up to `max_batch` groups; independent by default, one execution in order with `sequence: true`."""
    limit = state.settings.max_batch
    if len(body.groups) > limit:  # the schema served shows this limit as maxItems
        raise BadInputError(f"groups has {len(body.groups)} entries; the limit is {limit}", "body.groups")
    m = state.registry.stop_model(model)
    groups = [values_of(g) for g in body.groups]
    if m.inline:
        out = m.decide_many(groups, body.sequence)
    else:
        out = await run_in_threadpool(m.decide_many, groups, body.sequence)
    n_stop = sum(1 for s, _ in out if s)
    if n_stop:
        state.metrics.decision(m.name, True, "batch", n_stop)
    if len(out) - n_stop:
        state.metrics.decision(m.name, False, "batch", len(out) - n_stop)
    return StopBatchResponse(model=m.name, version=m.version,
                             decisions=[{"stop": s, "p_hold": p} for s, p in out])


@naive_router.post("/naive", response_model=StopDecision, summary="Baseline: sklearn predict per request")
def stop_naive(group: Group, state: StateDep, model: ModelQuery = None) -> StopDecision:
    """Same answer as `/v1/stop`, computed with sklearn's `predict` + `predict_proba` on a one-row array in a
    plain `def` route (threadpool). Served only with `enable_naive_route`, for the latency benchmark."""
    m = state.registry.stop_model(model)
    stop_now, p = m.naive_decide(values_of(group))
    return StopDecision(stop=stop_now, p_hold=p, model=m.name, version=m.version)
