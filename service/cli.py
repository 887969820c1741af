"""``graspprim serve``: run the prediction service with uvicorn.

Examples::

    graspprim serve --models artifacts/                       # every artifact folder below artifacts/
    graspprim serve --models artifacts/dt --port 8001         # one artifact folder
    GRASPPRIM_KEY=s3cret graspprim serve --models artifacts/ --api-key-env GRASPPRIM_KEY --host 0.0.0.0

It listens on 127.0.0.1 unless ``--host`` says otherwise. A bind beyond loopback needs an API key
(``--api-key-env NAME``), or ``--allow-unauthenticated``, which logs a warning at start; without a key, model
reload answers loopback clients only. The service speaks plain HTTP: put TLS in front (a reverse proxy).
uvicorn runs with uvloop, httptools (HTTP) and the sans-I/O websockets protocol (WebSocket) without
per-message deflate (compressing 100-byte decisions costs CPU and buys nothing), one worker (the models live
in that process). ``--realtime-priority N`` runs the event loop under ``SCHED_FIFO`` (as a robot cell runs its
1 kHz control loop), so busy normal tasks on the same cores do not delay a stream's reply; worker threads
(planners, forests) stay normal tasks.
"""

from __future__ import annotations

import gc
import logging
import os
from pathlib import Path

import typer

__all__ = ["serve", "set_realtime"]

_WS_IMPLEMENTATIONS = ("websockets-sansio", "websockets", "wsproto")


def set_realtime(priority: int) -> bool:
    """Run the calling thread under ``SCHED_FIFO`` at ``priority`` (1-99; 0 leaves it as it is).

    Threads and processes it starts afterwards begin as normal tasks (``SCHED_RESET_ON_FORK``), so a long
    planner run in a worker thread cannot hold a CPU at real-time priority. Returns True if applied, False if
    ``priority`` is 0 or the process may not (no ``CAP_SYS_NICE`` / ``RLIMIT_RTPRIO``).
    """
    if priority <= 0:
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO | os.SCHED_RESET_ON_FORK, os.sched_param(priority))
    except (OSError, AttributeError):
        return False
    return True


def serve(
    models: Path = typer.Option(..., "--models", help="Folder of artifact folders (or one artifact folder)."),
    host: str = typer.Option("127.0.0.1", "--host", help="Bind address (loopback by default). Beyond loopback "
                                                           "(0.0.0.0, a LAN address) needs --api-key-env NAME or "
                                                           "--allow-unauthenticated."),
    port: int = typer.Option(8000, "--port", help="TCP port."),
    api_key_env: str | None = typer.Option(None, "--api-key-env",
                                           help="Name of an environment variable holding the API key that guards "
                                                "model reloads (header X-API-Key)."),
    allow_unauthenticated: bool = typer.Option(
        False, "--allow-unauthenticated",
        help="Allow a bind beyond loopback without an API key (logs a warning; reload stays loopback-only)."),
    cors_origin: list[str] = typer.Option([], "--cors-origin", help="Allow this CORS origin (repeatable)."),
    log_level: str = typer.Option("warning", "--log-level", help="uvicorn log level."),
    access_log: bool = typer.Option(False, "--access-log/--no-access-log", help="uvicorn access log."),
    ws: str = typer.Option("websockets-sansio", "--ws",
                           help="uvicorn WebSocket implementation: websockets-sansio | websockets | wsproto."),
    realtime_priority: int = typer.Option(0, "--realtime-priority", min=0, max=99,
                                          help="Run the event loop under SCHED_FIFO at this priority (1-99; "
                                               "0 = normal scheduling). Needs CAP_SYS_NICE or RLIMIT_RTPRIO."),
) -> None:
    """Serve stop decisions, grasp selection and the planners over HTTP and WebSocket."""
    import uvicorn
    from pydantic import ValidationError

    from graspprim.service.app import create_app
    from graspprim.service.config import Settings
    from graspprim.service.errors import ConfigError

    if ws not in _WS_IMPLEMENTATIONS:
        raise ConfigError(f"--ws must be one of {list(_WS_IMPLEMENTATIONS)}, got {ws!r}")
    api_key = None
    if api_key_env:
        api_key = os.environ.get(api_key_env)
        if not api_key:
            raise ConfigError(f"--api-key-env {api_key_env}: the environment variable is unset or empty")
    try:
        settings = Settings(models_dir=models, host=host, port=port, api_key=api_key, cors_origins=cors_origin,
                            allow_unauthenticated=allow_unauthenticated)
    except ValidationError as exc:
        reasons = "; ".join(": ".join([*map(str, e["loc"]), e["msg"].removeprefix("Value error, ")])
                            for e in exc.errors(include_url=False))
        raise ConfigError(f"invalid settings: {reasons}") from None
    # The service's own warnings (e.g. --allow-unauthenticated) in uvicorn's format, before uvicorn starts.
    logging.basicConfig(format="%(levelname)s:  %(message)s", level=logging.WARNING)
    app = create_app(settings)
    # Everything loaded so far (sklearn, torch, the models) lives for the whole process: move it out of the
    # collector's generations so a full collection never walks it in the middle of a 1 kHz stream.
    gc.collect()
    gc.freeze()
    if realtime_priority and not set_realtime(realtime_priority):
        typer.echo(f"warning: --realtime-priority {realtime_priority}: not permitted here; normal scheduling",
                   err=True)
    uvicorn.run(app, host=settings.host, port=settings.port, http="httptools", ws=ws, loop="uvloop",
                log_level=log_level, access_log=access_log, ws_max_size=settings.max_ws_message_bytes * 4,
                ws_per_message_deflate=False, lifespan="off")


def main() -> None:
    """``python -m graspprim.service.cli --models DIR``: as ``graspprim serve`` (a refused configuration is one
    line on stderr and exit code 2)."""
    from graspprim.errors import GraspPrimError

    try:
        typer.run(serve)
    except GraspPrimError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
