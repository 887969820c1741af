"""Service settings: one pydantic-settings class, read from ``GRASPPRIM_*`` environment variables or arguments.

``graspprim serve`` builds it from its options; tests build it directly (``Settings(models_dir=tmp)``).
"""

from __future__ import annotations

import ipaddress
import socket
from pathlib import Path

from pydantic import Field, SecretStr, field_validator, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["Settings", "is_loopback_host"]


def is_loopback_host(host: str) -> bool:
    """True if every address ``host`` names is a loopback address (127.0.0.0/8, ::1; ``localhost``).

    ``0.0.0.0`` / ``::`` (every interface), a LAN address or a name that does not resolve count as beyond
    loopback.
    """
    name = host.strip().strip("[]")
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        pass
    try:
        infos = socket.getaddrinfo(name, None)
    except OSError:
        return False
    return bool(infos) and all(ipaddress.ip_address(info[4][0].split("%")[0]).is_loopback for info in infos)


class Settings(BaseSettings):
    """Configuration of one service instance."""

    model_config = SettingsConfigDict(env_prefix="GRASPPRIM_", env_ignore_empty=True, extra="ignore")

    #: Folder of artifact folders (``graspprim train --out DIR/NAME``), or one artifact folder.
    models_dir: Path
    #: Bind address; loopback by default (the service has no TLS and only an optional API key).
    host: str = "127.0.0.1"
    #: TCP port.
    port: int = Field(8000, ge=1, le=65535)
    #: When set, guards ``POST /v1/models/{name}/reload`` (header ``X-API-Key``). ``None``: reload answers only
    #: loopback clients (403 to others), and a bind beyond loopback is refused unless ``allow_unauthenticated``.
    api_key: SecretStr | None = None
    #: Serve beyond loopback without an API key (read and decision routes open to the network; reload stays
    #: loopback-only). Off by default; ``graspprim serve --allow-unauthenticated`` logs a warning at start.
    allow_unauthenticated: bool = False
    #: Origins allowed by CORS; empty (the default) installs no CORS middleware at all.
    cors_origins: list[str] = Field(default_factory=list)
    #: Largest request body accepted, bytes (413 above).
    max_body_bytes: int = Field(8 * 1024 * 1024, ge=1024)
    #: Largest point cloud accepted by ``POST /v1/grasp``, points.
    max_points: int = Field(200_000, ge=100)
    #: Largest number of groups in ``POST /v1/stop/batch``.
    max_batch: int = Field(10_000, ge=1, le=10_000)
    #: Largest WebSocket message, bytes (an error reply above; the stream stays open).
    max_ws_message_bytes: int = Field(4096, ge=256)
    #: Planner runs (slow, CPU-bound) allowed at the same time; the rest wait.
    planner_concurrency: int = Field(2, ge=1, le=64)
    #: Also serve ``POST /v1/stop/naive`` (sklearn ``predict`` per request) -- for the latency benchmark only.
    enable_naive_route: bool = False

    @field_validator("models_dir")
    @classmethod
    def _models_dir_exists(cls, value: Path) -> Path:
        value = Path(value).expanduser().resolve()
        if not value.is_dir():
            raise ValueError(f"models_dir {str(value)!r} is not a folder")
        return value

    @field_validator("host")
    @classmethod
    def _host_not_empty(cls, value: str) -> str:
        if not value.strip():
            raise ValueError("host must not be empty")
        return value

    @model_validator(mode="after")
    def _key_beyond_loopback(self) -> Settings:
        if self.api_key is None and not self.allow_unauthenticated and not is_loopback_host(self.host):
            raise ValueError(
                f"host {self.host!r} is beyond loopback and no API key is set. Set one so that model reloads "
                "from the network need it (export GRASPPRIM_KEY=$(openssl rand -hex 32); graspprim serve "
                "--api-key-env GRASPPRIM_KEY ...), or pass --allow-unauthenticated to serve decisions to the "
                "network without a key (model reload then answers loopback clients only)")
        return self
