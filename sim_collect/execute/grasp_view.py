"""The grasp chosen from a trial's simulated depth view: the primitive the executor runs.

Per trial the placed object (its randomised pose, before the hand approaches) is seen by the Kinect-like
camera of :data:`graspprim.sim_collect.collect.episode.CAMERA` (the hand's geoms are invisible to its rays), and the
single-view cloud goes through the feature pipeline (paper 004 Sec. IV): in process
(:func:`graspprim.features.selection.select_grasps`, as for ``--models``) or as ``POST /v1/grasp`` of a
running service (``--service``). The best candidate's primitive is executed: the width/thickness rule's
(``--grasp view``) or, with ``--grasp learned``, the choice of a ``primitive`` model (``graspprim train --model
primitive``, :class:`PrimitiveChooser`) from the same candidate's geometry; in process the model is loaded from
its artifact folder, through ``--service`` the service's model of the same name answers (``?primitive_model=``).

Only the primitive is taken from the candidate. Its pose does not map cleanly onto
:func:`~graspprim.sim_collect.world.primitives.plan_grasp`: a candidate is a top-down grasp at a slice height on the
box centre line, while the simulated hand places fingertip and palm grasps by its finger length, wraps from
the side, and the trained stop models saw only ``plan_grasp``'s poses. The candidate itself (position,
width, thickness, score) and its centre error against the true object position are recorded in the trial row.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.world.depth_camera import capture_point_cloud
from graspprim.sim_collect.world.env import GraspEnv

__all__ = ["GRASP_SOURCES", "PrimitiveChooser", "ViewGrasp", "choose_grasp", "view_cloud"]

#: Where the executed primitive comes from: the depth view's best candidate by the width/thickness rule
#: (``view``) or by the primitive model (``learned``), or the rule on the catalog sizes (``rule``).
GRASP_SOURCES = ("view", "rule", "learned")


@dataclass(frozen=True)
class PrimitiveChooser:
    """The learned primitive chooser of ``--grasp learned``: an artifact folder whose card has task ``primitive``.

    Attributes:
        folder: the artifact folder; its name is the model's name at a service serving the same models folder.
    """

    folder: Path

    @property
    def name(self) -> str:
        """The model's name (its folder's), sent to a service as ``primitive_model``."""
        return self.folder.name

    @classmethod
    def find(cls, models: Path | None) -> PrimitiveChooser:
        """The first artifact folder in name order under ``models`` (or ``models`` itself) with task ``primitive``.

        Raises:
            ConfigError: no ``models`` folder, or no primitive model in it (the message names ``--models``).
        """
        from graspprim.service.routes.grasp import PRIMITIVE_TASK

        hint = ("train one with `graspprim train DATASET --model primitive --out DIR/primitive` on a dataset "
                "collected with `--primitive-mix all`")
        if models is None or not Path(models).is_dir():
            raise ConfigError(f"--grasp learned needs --models DIR holding a primitive model, got --models {models}; "
                              f"{hint}")
        folders = [Path(models)] + sorted(d for d in Path(models).iterdir() if d.is_dir())
        for folder in folders:
            card = folder / "model_card.json"
            if card.is_file() and json.loads(card.read_text()).get("task") == PRIMITIVE_TASK:
                return cls(folder.resolve())
        raise ConfigError(f"--grasp learned: no artifact folder under --models {models} has a model card with task "
                          f"{PRIMITIVE_TASK!r}; {hint}")

    def model(self) -> Any:
        """The loaded model (:class:`graspprim.service.predictor.LoadedModel`), once per process."""
        return _load_chooser(self.name, str(self.folder))


@lru_cache(maxsize=4)
def _load_chooser(name: str, folder: str) -> Any:
    from graspprim.service.predictor import load_model

    return load_model(name, Path(folder))


@dataclass(frozen=True)
class ViewGrasp:
    """The grasp chosen from one depth view.

    Attributes:
        primitive: the best candidate's primitive by the width/thickness rule, ``None`` when the view gave no
            candidate.
        n_points: points in the view.
        candidate: the best candidate as ``/v1/grasp`` returns it (``position`` in m, world frame; ``width``
            and ``thickness`` in m; ``score``, ...), ``None`` without one.
        centre_error_m: horizontal distance of the candidate's position from the true object centre (m).
        learned_primitive: the primitive model's choice for the best candidate (``primitive_learned``; its
            probabilities are the candidate's ``primitive_learned_proba``), ``None`` without a chooser.
    """

    primitive: str | None
    n_points: int
    candidate: dict[str, Any] | None
    centre_error_m: float | None
    learned_primitive: str | None = None

    def to_row(self) -> dict[str, Any]:
        """The trial-row fields: ``view_primitive``, ``view_points``, ``view_candidate``, ``view_centre_error_m``,
        ``learned_primitive``."""
        return {"view_primitive": self.primitive, "view_points": self.n_points, "view_candidate": self.candidate,
                "view_centre_error_m": self.centre_error_m, "learned_primitive": self.learned_primitive}


def view_cloud(env: GraspEnv, rng: np.random.Generator) -> np.ndarray:
    """The single-view cloud (N, 3) in metres, world frame, of ``env``'s object as placed (before ``reset``)."""
    from graspprim.sim_collect.collect.episode import CAMERA

    mujoco.mj_forward(env.model, env.data)
    return capture_point_cloud(env.model, env.data, CAMERA, rng)


def _select_local(points: np.ndarray, chooser: PrimitiveChooser | None) -> list[dict[str, Any]]:
    from graspprim.service.routes.grasp import select_response

    # the service's own answer, so that in process and --service choose alike (no candidate: a degenerate view)
    return select_response(points, chooser.model() if chooser else None)["candidates"]


def _select_remote(points: np.ndarray, service: str, api_key: str | None, timeout_s: float,
                   chooser: PrimitiveChooser | None) -> list[dict]:
    import httpx

    url = str(service).rstrip("/") + "/v1/grasp"
    headers = {"Content-Type": "application/octet-stream", **({"X-API-Key": api_key} if api_key else {})}
    try:
        reply = httpx.post(url, content=np.asarray(points, dtype="<f4").tobytes(), headers=headers,
                           params={"primitive_model": chooser.name} if chooser else None, timeout=timeout_s)
    except httpx.HTTPError as exc:
        raise ConfigError(f"--service {service}: cannot POST {url}: {exc}") from exc
    if reply.status_code == 422:  # the pipeline found no object in this cloud
        return []
    if reply.status_code != 200:
        raise ConfigError(f"--service {service}: POST {url} answered {reply.status_code}: {reply.text[:300]}")
    return reply.json()["candidates"]


def choose_grasp(points: np.ndarray, object_xy: np.ndarray, service: str | None = None,
                 api_key: str | None = None, timeout_s: float = 30.0,
                 chooser: PrimitiveChooser | None = None) -> ViewGrasp:
    """Rank the grasps of one view and keep the best (with the learned chooser's choice when one is given).

    Args:
        points: the view (N, 3), m, world frame.
        object_xy: the true object centre (2,), m, for the recorded centre error.
        service: base URL of a running ``graspprim serve``; ``None`` runs the pipeline in process.
        api_key: sent as ``X-API-Key`` to the service.
        timeout_s: HTTP timeout (s).
        chooser: the primitive model; in process it is loaded from its folder, with ``service`` the service's
            model of the same name is asked.

    Raises:
        ConfigError: the service cannot be reached or answers with an error other than 422 (no object; a 404
            when it has no primitive model of the chooser's name).
    """
    candidates = (_select_remote(points, service, api_key, timeout_s, chooser) if service
                  else _select_local(points, chooser))
    if not candidates:
        return ViewGrasp(None, int(len(points)), None, None)
    best = candidates[0]
    error = float(np.hypot(*(np.asarray(best["position"][:2]) - np.asarray(object_xy)[:2])))
    return ViewGrasp(best["primitive"], int(len(points)), best, error, best.get("primitive_learned"))
