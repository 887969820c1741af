"""``POST /v1/grasp``: a point cloud -> ranked grasp candidates and the primitive (the feature pipeline).

Every candidate carries the width/thickness rule's ``primitive``; when a ``primitive`` model (``graspprim train
--model primitive``) is loaded, also ``primitive_learned`` and ``primitive_learned_proba``: the model's choice
from that candidate's geometry (:func:`graspprim.models.primitive.annotate_candidates`), and the response names
the model (``primitive_model``; chosen with the query parameter ``primitive_model``, default the first primitive
model in name order). The top-level ``primitive`` / ``primitive_learned`` are the best candidate's.

Three body types, told apart by ``Content-Type``:

* ``application/json``: ``{"points": [[x, y, z], ...]}`` (metres, world frame, z up) or the bare list;
* ``application/octet-stream``: little-endian float32 ``x y z`` triples (12 bytes per point);
* ``multipart/form-data``: a file field ``cloud`` holding a ``.ply``, ``.pcd`` or ``.npy`` file.
"""

from __future__ import annotations

import json
import logging
import math
import tempfile
from pathlib import Path
from typing import Annotated, Any

import anyio
import numpy as np
from fastapi import APIRouter, Query, Request

from graspprim.features.config import MIN_POINTS
from graspprim.service.deps import StateDep
from graspprim.service.errors import BadInputError, ModelNotFoundError
from graspprim.service.model_registry import NAME_PATTERN, ModelRegistry
from graspprim.service.predictor import LoadedModel
from graspprim.service.schemas import GraspResponse, error_responses

__all__ = ["MIN_POINTS", "PRIMITIVE_TASK", "choose_primitive_model", "finite_or_none", "router",
           "select_response"]

log = logging.getLogger(__name__)
router = APIRouter(prefix="/v1", tags=["grasp"])
_UPLOAD_SUFFIXES = (".ply", ".pcd", ".npy")
_POINT = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
#: ``maxItems`` of ``points`` is the configured ``max_points``, set by :mod:`graspprim.service.openapi`.
_POINTS = {"type": "array", "items": _POINT, "minItems": MIN_POINTS,
           "description": f"At least {MIN_POINTS} points (metres, world frame, z up), at most `max_points`."}
_BOX = [[x * 0.01, y * 0.01, z * 0.01] for x in range(-2, 3) for y in range(-1, 2) for z in range(0, 5)]
_OPENAPI_BODY = {"requestBody": {"required": True, "content": {
    "application/json": {"schema": {"type": "object", "required": ["points"], "additionalProperties": False,
                                    "properties": {"points": _POINTS}},
                         "example": {"points": _BOX[:MIN_POINTS]}},
    "application/octet-stream": {"schema": {"type": "string", "format": "binary"},
                                 "description": "Little-endian float32 x, y, z triples."},
    "multipart/form-data": {"schema": {"type": "object", "required": ["cloud"],
                                       "properties": {"cloud": {"type": "string", "format": "binary"}}},
                            "description": "A .ply, .pcd or .npy file in the field `cloud`."}}}}


def finite_or_none(value: Any) -> Any:
    """Copy of a JSON-like value with every non-finite float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    if isinstance(value, np.generic):
        return finite_or_none(value.item())
    if isinstance(value, np.ndarray):
        return finite_or_none(value.tolist())
    return value


def _check_count(n: int, limit: int, field: str) -> None:
    if n > limit:
        raise BadInputError(f"point cloud has {n} points; the limit is {limit}", field)


def _check_min(points: np.ndarray, field: str) -> np.ndarray:
    if len(points) < MIN_POINTS:
        raise BadInputError(f"point cloud has {len(points)} points, fewer than the minimum of {MIN_POINTS}", field)
    return points


def _points_from_json(body: bytes, limit: int) -> np.ndarray:
    try:
        data = json.loads(body)
    except (ValueError, UnicodeDecodeError) as exc:
        raise BadInputError(f"body is not valid JSON: {exc}", "body") from None
    field = "body"
    if isinstance(data, dict):
        extra = sorted(set(data) - {"points"})
        if extra:
            raise BadInputError(f"unknown field {extra[0]!r}; expected {{'points': [[x, y, z], ...]}}",
                                f"body.{extra[0]}")
        if "points" not in data:
            raise BadInputError("field required: points", "body.points")
        data, field = data["points"], "body.points"
    if not isinstance(data, list):
        raise BadInputError(f"points must be a list of [x, y, z] triples, got {type(data).__name__}", field)
    _check_count(len(data), limit, field)
    for i, p in enumerate(data):
        if (not isinstance(p, list) or len(p) != 3
                or not all(type(v) in (int, float) and math.isfinite(v) for v in p)):
            raise BadInputError(f"points[{i}] must be [x, y, z] with 3 finite numbers, got {p!r}"[:200],
                                f"{field}.{i}")
    return _check_min(np.asarray(data, dtype=np.float64).reshape(-1, 3), field)


def _points_from_binary(body: bytes, limit: int) -> np.ndarray:
    if len(body) % 12:
        raise BadInputError(f"binary body of {len(body)} bytes is not a whole number of float32 x, y, z "
                            "triples (12 bytes each)", "body")
    _check_count(len(body) // 12, limit, "body")
    pts = np.frombuffer(body, dtype="<f4").astype(np.float64).reshape(-1, 3)
    if not np.isfinite(pts).all():
        raise BadInputError("binary point cloud holds NaN or infinite coordinates", "body")
    return _check_min(pts, "body")


async def _points_from_upload(request: Request, limit: int) -> np.ndarray:
    from graspprim.features.cloud_io import load_cloud
    from graspprim.features.errors import CloudError

    try:
        form = await request.form(max_files=1, max_fields=4)
    except Exception as exc:  # noqa: BLE001 - python-multipart raises several types for malformed bodies
        raise BadInputError(f"malformed multipart body: {exc}", "body") from None
    upload = form.get("cloud")
    if upload is None or isinstance(upload, str) or not hasattr(upload, "read"):
        raise BadInputError("multipart body needs a file field 'cloud' (.ply, .pcd or .npy)", "body.cloud")
    filename = Path(upload.filename or "cloud").name
    suffix = Path(filename).suffix.lower()
    if suffix not in _UPLOAD_SUFFIXES:
        raise BadInputError(f"cloud file {filename!r} has suffix {suffix!r}; expected one of "
                            f"{list(_UPLOAD_SUFFIXES)}", "body.cloud")
    data = await upload.read()
    with tempfile.TemporaryDirectory(prefix="graspprim-upload-") as tmp:
        path = Path(tmp) / f"cloud{suffix}"
        path.write_bytes(data)
        try:
            pts = await anyio.to_thread.run_sync(load_cloud, path)
        except CloudError as exc:
            raise BadInputError(str(exc).replace(str(path), filename), "body.cloud") from None
    _check_count(len(pts), limit, "body.cloud")
    return _check_min(pts, "body.cloud")


#: The task of a primitive-choice model card.
PRIMITIVE_TASK = "primitive"
PrimitiveModelQuery = Annotated[str | None, Query(pattern=NAME_PATTERN, examples=["primitive"], description=(
    "The primitive model that adds `primitive_learned` to every candidate (a loaded model with task "
    "`primitive`); default: the first one in name order, none when no primitive model is loaded."))]


def choose_primitive_model(registry: ModelRegistry, name: str | None) -> LoadedModel | None:
    """The primitive model ``name`` (``query.primitive_model``), else the first loaded one, else ``None``.

    Raises:
        ModelNotFoundError: ``name`` is not a loaded model with task ``primitive`` (404 naming the field and the
            loaded primitive models).
    """
    models = registry.models
    names = sorted(n for n, m in models.items() if m.task == PRIMITIVE_TASK)
    if name is None:
        return models[names[0]] if names else None
    if name not in names:
        what = f"has task {models[name].task!r}, not {PRIMITIVE_TASK!r}" if name in models else "is not loaded"
        raise ModelNotFoundError(f"primitive_model {name!r} {what}; loaded primitive models: {names}",
                                 "query.primitive_model")
    return models[name]


def _no_grasp(points: np.ndarray, reason: str, model: LoadedModel | None) -> dict:
    return {"n_points": int(len(points)), "primitive": None, "primitive_learned": None,
            "primitive_model": model.name if model else None, "candidates": [], "object": None, "reason": reason}


def select_response(points: np.ndarray, model: LoadedModel | None = None) -> dict:
    """The ``POST /v1/grasp`` answer for a validated cloud (N, 3) in metres: ``n_points``, ``primitive``,
    ``primitive_learned``, ``primitive_model``, ``candidates`` (best first), ``object`` (the perceived object,
    :class:`~graspprim.features.perceived.PerceivedObject`, what a planner places the hand from) and, without a
    candidate, ``reason`` (``object`` is then ``None``).

    Args:
        points: the cloud, world frame, z up (m).
        model: a loaded ``primitive`` model whose choice is added to every candidate, or ``None``.
    """
    from graspprim.features.errors import FeaturesError
    from graspprim.features.perceived import perceive_object
    from graspprim.features.selection import select_grasps

    # A well-formed cloud from which no grasp follows (the object cluster too small after segmentation, all
    # points on a line, ...) is an answer, not a client error: 200 with no candidates and the reason.
    try:
        result = select_grasps(points)
    except FeaturesError as exc:
        return _no_grasp(points, str(exc), model)
    except (ValueError, ArithmeticError, IndexError, np.linalg.LinAlgError, RuntimeError) as exc:
        log.info("grasp selection failed on a %d-point cloud: %s", len(points), exc)
        return _no_grasp(points, f"no grasp could be computed from this cloud ({type(exc).__name__}: {exc})"[:500],
                         model)
    candidates = finite_or_none(result.to_json_dict())["candidates"]
    if model is not None:
        from graspprim.models.primitive import annotate_candidates

        candidates = annotate_candidates(model.estimator, candidates, float(result.frame.extents[2]))
    best = candidates[0] if candidates else {}
    perceived = perceive_object(result)
    return {"n_points": int(len(points)), "primitive": best.get("primitive"),
            "primitive_learned": best.get("primitive_learned"), "primitive_model": model.name if model else None,
            "candidates": candidates, "object": finite_or_none(perceived.to_json_dict()) if perceived else None}


@router.post("/grasp", response_model=GraspResponse, summary="Ranked grasp candidates from a point cloud",
             openapi_extra=_OPENAPI_BODY, responses=error_responses(400, 404, 413, 422))
async def grasp(request: Request, state: StateDep, primitive_model: PrimitiveModelQuery = None) -> dict:
    """Segment the object, build its box frame and width profiles, score every slice with s, c and h, and
    return the feasible candidates best first with the primitive of the best one (paper 004, Sec. IV); with a
    primitive model, each candidate's learned primitive beside the rule's."""
    model = choose_primitive_model(state.registry, primitive_model)
    limit = state.settings.max_points
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype == "multipart/form-data":
        points = await _points_from_upload(request, limit)
    else:
        body = await request.body()
        if ctype in ("application/octet-stream", "application/x-float32"):
            points = _points_from_binary(body, limit)
        elif ctype in ("application/json", ""):
            points = _points_from_json(body, limit)
        else:
            raise BadInputError(f"unsupported content type {ctype!r}; send application/json, "
                                "application/octet-stream or multipart/form-data", "header.content-type")
    async with state.limiter():
        return await anyio.to_thread.run_sync(select_response, points, model)
