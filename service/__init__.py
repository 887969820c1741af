"""The prediction HTTP service: FastAPI app, settings, model registry, routes per resource.

``create_app(settings)`` builds the app (:mod:`graspprim.service.app`); ``graspprim serve`` runs it with uvicorn
(:mod:`graspprim.service.cli`). See ``service/README.md`` for the routes and measured latencies.
"""

from __future__ import annotations

__all__ = ["Settings", "create_app"]


def __getattr__(name: str):  # lazy: importing the package must not import FastAPI, sklearn or torch
    if name == "create_app":
        from graspprim.service.app import create_app

        return create_app
    if name == "Settings":
        from graspprim.service.config import Settings

        return Settings
    raise AttributeError(name)
