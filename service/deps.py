"""FastAPI dependencies: the service state (settings, registry, metrics) and the API-key guard."""

from __future__ import annotations

import secrets
from dataclasses import dataclass
from typing import Annotated

import anyio
from fastapi import Depends, Request, Security
from fastapi.security import APIKeyHeader

from graspprim.service.config import Settings
from graspprim.service.errors import UnauthorizedError
from graspprim.service.metrics import Metrics
from graspprim.service.model_registry import ModelRegistry

__all__ = ["ApiKeyGuard", "RegistryDep", "ServiceState", "StateDep", "get_state", "require_api_key"]


@dataclass
class ServiceState:
    """Everything a route needs, stored on ``app.state.service``."""

    settings: Settings
    registry: ModelRegistry
    metrics: Metrics
    planner_limiter: anyio.CapacityLimiter | None = None

    def limiter(self) -> anyio.CapacityLimiter:
        if self.planner_limiter is None:  # created lazily inside the event loop
            self.planner_limiter = anyio.CapacityLimiter(self.settings.planner_concurrency)
        return self.planner_limiter


def get_state(request: Request) -> ServiceState:
    return request.app.state.service


def get_registry(request: Request) -> ModelRegistry:
    return request.app.state.service.registry


StateDep = Annotated[ServiceState, Depends(get_state)]
RegistryDep = Annotated[ModelRegistry, Depends(get_registry)]
_api_key_header = APIKeyHeader(name="X-API-Key", auto_error=False,
                               description="Required on guarded routes when the service was started with an API key.")


def require_api_key(request: Request, key: Annotated[str | None, Security(_api_key_header)] = None) -> None:
    """Refuse the request (401) unless the configured API key (if any) was sent in ``X-API-Key``."""
    expected = request.app.state.service.settings.api_key
    if expected is None:
        return
    if key is None or not secrets.compare_digest(key.encode(), expected.get_secret_value().encode()):
        raise UnauthorizedError("missing or wrong API key (send it in the X-API-Key header)", "header.X-API-Key")


ApiKeyGuard = Depends(require_api_key)
