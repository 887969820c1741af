"""FastAPI dependencies: the service state (settings, registry, metrics) and the guard of model reloads.

The guard depends on the configuration, so the OpenAPI schema tells the truth about it: with an API key the
reload route declares the ``X-API-Key`` security scheme and answers 401 without the right key; with none it
declares no security and answers only loopback clients (403 to any other address).
"""

from __future__ import annotations

import ipaddress
import secrets
from dataclasses import dataclass
from typing import Annotated, Any

import anyio
from fastapi import Depends, Request, Security
from fastapi.security import APIKeyHeader

from graspprim.service.config import Settings
from graspprim.service.errors import ForbiddenError, UnauthorizedError
from graspprim.service.metrics import Metrics
from graspprim.service.model_registry import ModelRegistry

__all__ = ["ApiKeyGuard", "LoopbackGuard", "RegistryDep", "ServiceState", "StateDep", "get_state", "reload_guard",
           "require_api_key", "require_loopback_client"]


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
                               description="The API key the service was started with (`--api-key-env`).")


def require_api_key(request: Request, key: Annotated[str | None, Security(_api_key_header)] = None) -> None:
    """Refuse the request (401) unless the configured API key (if any) was sent in ``X-API-Key``."""
    expected = request.app.state.service.settings.api_key
    if expected is None:
        return
    if key is None or not secrets.compare_digest(key.encode(), expected.get_secret_value().encode()):
        raise UnauthorizedError("missing or wrong API key (send it in the X-API-Key header)", "header.X-API-Key")


def require_loopback_client(request: Request) -> None:
    """Refuse the request (403) unless it comes from a loopback address (the guard when no key is set).

    The address is the one uvicorn reports: behind a reverse proxy on the same host that sets
    ``X-Forwarded-For``, the original client's (uvicorn trusts forwarded headers from 127.0.0.1 only).
    """
    host = request.client.host if request.client else ""
    try:
        loopback = ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise ForbiddenError(f"model reload is only offered to loopback clients when the service has no API key "
                             f"(request from {host or 'an unknown address'}); start it with --api-key-env NAME",
                             "header.X-API-Key")


ApiKeyGuard = Depends(require_api_key)
LoopbackGuard = Depends(require_loopback_client)


def reload_guard(settings: Settings) -> Any:
    """The dependency that guards ``POST /v1/models/{name}/reload`` under ``settings``."""
    return ApiKeyGuard if settings.api_key is not None else LoopbackGuard
