"""Prometheus metrics of one app (its own ``CollectorRegistry``, so several apps can live in one process)."""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, generate_latest

__all__ = ["Metrics"]

_BUCKETS = (0.0001, 0.00025, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0)


class Metrics:
    """Request counts and latencies, decisions, stream activity, model versions and reloads."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry()
        r = self.registry
        self.requests = Counter("graspprim_http_requests_total", "HTTP requests by route, method and status.",
                                ["route", "method", "status"], registry=r)
        self.latency = Histogram("graspprim_http_request_duration_seconds", "HTTP request latency by route.",
                                 ["route"], buckets=_BUCKETS, registry=r)
        self.decisions = Counter("graspprim_decisions_total", "Stop decisions by model and outcome.",
                                 ["model", "stop", "source"], registry=r)
        self.stream_connections = Gauge("graspprim_stream_connections", "Open /v1/stop/stream connections.",
                                        registry=r)
        self.stream_messages = Counter("graspprim_stream_messages_total", "Stream messages by result.",
                                       ["result"], registry=r)
        self.stream_latency = Histogram("graspprim_stream_decision_seconds",
                                        "Server time from receiving a stream message to sending its reply.",
                                        buckets=_BUCKETS, registry=r)
        self.model_info = Gauge("graspprim_model_info", "Loaded model versions (value 1).",
                                ["model", "version", "task"], registry=r)
        self.reloads = Counter("graspprim_model_reloads_total", "Model reloads by result.", ["model", "result"],
                               registry=r)
        self._decision_children: dict[tuple[str, bool, str], Counter] = {}

    def decision(self, model: str, stop: bool, source: str, n: int = 1) -> None:
        key = (model, stop, source)
        child = self._decision_children.get(key)
        if child is None:
            child = self._decision_children[key] = self.decisions.labels(model, "1" if stop else "0", source)
        child.inc(n)

    def set_models(self, models: dict) -> None:
        self.model_info.clear()
        for m in models.values():
            self.model_info.labels(m.name, m.version, m.task).set(1)

    def exposition(self) -> bytes:
        return generate_latest(self.registry)
