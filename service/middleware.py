"""One pure-ASGI middleware for every HTTP request: body size limit (413 as JSON) and Prometheus metrics.

Pure ASGI (no ``BaseHTTPMiddleware``) keeps the per-request overhead to a few microseconds; WebSocket
connections pass straight through (the stream route counts its own messages).
"""

from __future__ import annotations

import json
import time
from typing import Any

from graspprim.service.metrics import Metrics

__all__ = ["ServiceMiddleware"]


class ServiceMiddleware:
    """Args: app: the ASGI app; metrics: where to count; max_body_bytes: the largest accepted body."""

    def __init__(self, app: Any, metrics: Metrics, max_body_bytes: int) -> None:
        self.app = app
        self.metrics = metrics
        self.max_body = max_body_bytes

    async def _reject(self, send: Any, length: int | None) -> None:
        got = "" if length is None else f" ({length} bytes)"
        body = json.dumps({"error": f"request body too large{got}; the limit is {self.max_body} bytes",
                           "field": "body"}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                                (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": body})

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        start = time.perf_counter()
        status = {"code": 500}
        for key, value in scope.get("headers", ()):
            if key == b"content-length":
                try:
                    length = int(value)
                except ValueError:
                    length = self.max_body + 1
                if length > self.max_body:
                    await self._reject(send, length)
                    self._record(scope, 413, start)
                    return
        # Buffer the body (bounded) so a chunked upload above the limit is refused before the app sees it.
        chunks, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] != "http.request":
                await self.app(scope, _replay([message]), send)
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body:
                await self._reject(send, None)
                self._record(scope, 413, start)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        body = chunks[0] if len(chunks) == 1 else b"".join(chunks)

        async def send_wrapper(message: dict) -> None:
            if message["type"] == "http.response.start":
                status["code"] = message["status"]
            await send(message)

        try:
            await self.app(scope, _replay([{"type": "http.request", "body": body, "more_body": False}], receive),
                           send_wrapper)
        finally:
            self._record(scope, status["code"], start)

    def _record(self, scope: dict, status: int, start: float) -> None:
        route = scope.get("route")
        name = getattr(route, "path", None) or "unmatched"
        self.metrics.requests.labels(name, scope.get("method", ""), str(status)).inc()
        self.metrics.latency.labels(name).observe(time.perf_counter() - start)


def _replay(messages: list[dict], receive: Any = None) -> Any:
    pending = list(messages)

    async def replay() -> dict:
        if pending:
            return pending.pop(0)
        if receive is not None:
            return await receive()  # e.g. http.disconnect after the body
        return {"type": "http.disconnect"}

    return replay
