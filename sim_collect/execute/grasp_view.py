"""The grasp chosen from a trial's simulated depth view: the primitive the executor runs.

Per trial the placed object (its randomised pose, before the hand approaches) is seen by the Kinect-like
camera of :data:`graspprim.sim_collect.collect.episode.CAMERA` (the hand's geoms are invisible to its rays), and the
single-view cloud goes through the feature pipeline (paper 004 Sec. IV): in process
(:func:`graspprim.features.selection.select_grasps`, as for ``--models``) or as ``POST /v1/grasp`` of a
running service (``--service``). The best candidate's primitive is executed.

Only the primitive is taken from the candidate. Its pose does not map cleanly onto
:func:`~graspprim.sim_collect.world.primitives.plan_grasp`: a candidate is a top-down grasp at a slice height on the
box centre line, while the simulated hand places fingertip and palm grasps by its finger length, wraps from
the side, and the trained stop models saw only ``plan_grasp``'s poses. The candidate itself (position,
width, thickness, score) and its centre error against the true object position are recorded in the trial row.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.world.depth_camera import capture_point_cloud
from graspprim.sim_collect.world.env import GraspEnv

__all__ = ["GRASP_SOURCES", "ViewGrasp", "choose_grasp", "view_cloud"]

#: Where the executed primitive comes from: the depth view (``view``) or the width/thickness rule (``rule``).
GRASP_SOURCES = ("view", "rule")


@dataclass(frozen=True)
class ViewGrasp:
    """The grasp chosen from one depth view.

    Attributes:
        primitive: the best candidate's primitive, ``None`` when the view gave no candidate.
        n_points: points in the view.
        candidate: the best candidate as ``/v1/grasp`` returns it (``position`` in m, world frame; ``width``
            and ``thickness`` in m; ``score``, ...), ``None`` without one.
        centre_error_m: horizontal distance of the candidate's position from the true object centre (m).
    """

    primitive: str | None
    n_points: int
    candidate: dict[str, Any] | None
    centre_error_m: float | None

    def to_row(self) -> dict[str, Any]:
        """The trial-row fields: ``view_primitive``, ``view_points``, ``view_candidate``, ``view_centre_error_m``."""
        return {"view_primitive": self.primitive, "view_points": self.n_points, "view_candidate": self.candidate,
                "view_centre_error_m": self.centre_error_m}


def view_cloud(env: GraspEnv, rng: np.random.Generator) -> np.ndarray:
    """The single-view cloud (N, 3) in metres, world frame, of ``env``'s object as placed (before ``reset``)."""
    from graspprim.sim_collect.collect.episode import CAMERA

    mujoco.mj_forward(env.model, env.data)
    return capture_point_cloud(env.model, env.data, CAMERA, rng)


def _select_local(points: np.ndarray) -> list[dict[str, Any]]:
    from graspprim.features.errors import FeaturesError
    from graspprim.features.selection import select_grasps
    from graspprim.service.routes.grasp import finite_or_none

    try:
        return finite_or_none(select_grasps(points).to_json_dict())["candidates"]
    except (FeaturesError, ValueError, ArithmeticError, IndexError, np.linalg.LinAlgError, RuntimeError):
        return []  # a degenerate view: what POST /v1/grasp answers with 422, no candidate


def _select_remote(points: np.ndarray, service: str, api_key: str | None, timeout_s: float) -> list[dict]:
    import httpx

    url = str(service).rstrip("/") + "/v1/grasp"
    headers = {"Content-Type": "application/octet-stream", **({"X-API-Key": api_key} if api_key else {})}
    try:
        reply = httpx.post(url, content=np.asarray(points, dtype="<f4").tobytes(), headers=headers,
                           timeout=timeout_s)
    except httpx.HTTPError as exc:
        raise ConfigError(f"--service {service}: cannot POST {url}: {exc}") from exc
    if reply.status_code == 422:  # the pipeline found no object in this cloud
        return []
    if reply.status_code != 200:
        raise ConfigError(f"--service {service}: POST {url} answered {reply.status_code}: {reply.text[:300]}")
    return reply.json()["candidates"]


def choose_grasp(points: np.ndarray, object_xy: np.ndarray, service: str | None = None,
                 api_key: str | None = None, timeout_s: float = 30.0) -> ViewGrasp:
    """Rank the grasps of one view and keep the best.

    Args:
        points: the view (N, 3), m, world frame.
        object_xy: the true object centre (2,), m, for the recorded centre error.
        service: base URL of a running ``graspprim serve``; ``None`` runs the pipeline in process.
        api_key: sent as ``X-API-Key`` to the service.
        timeout_s: HTTP timeout (s).

    Raises:
        ConfigError: the service cannot be reached or answers with an error other than 422 (no object).
    """
    candidates = (_select_remote(points, service, api_key, timeout_s) if service
                  else _select_local(points))
    if not candidates:
        return ViewGrasp(None, int(len(points)), None, None)
    best = candidates[0]
    error = float(np.hypot(*(np.asarray(best["position"][:2]) - np.asarray(object_xy)[:2])))
    return ViewGrasp(best["primitive"], int(len(points)), best, error)
