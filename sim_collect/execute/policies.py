"""Stop policies for the closed-loop executor: when to stop closing the hand.

Each policy is a small class with ``reset(context)`` (called once per trial, after ``env.reset()``, with a
:class:`TrialContext`) and ``decide(obs) -> bool`` (called on every frame's
:class:`~graspprim.sim_collect.world.env.Observation`, the first one included; ``True`` stops closing there).
After the stop, ``tighten(obs) -> float`` is asked on every frame of the lift and hold: degrees to close further
(a real hand can squeeze harder when it feels the object going), 0 to hold. What a policy sees is what the real
hand measures: an :class:`Observation` holds M, T, P, A and the servo load L and nothing else, and the
:class:`TrialContext` carries the simulation only for policies that declare ``privileged = True`` (the oracle,
the upper bound). Policies are named on the command line by :func:`make_policy`:

- ``model:<name>``: an artifact folder ``<models>/<name>`` (a ``stop`` or ``hold`` card), decided through
  :func:`graspprim.service.predictor.load_model` with one :class:`~graspprim.service.predictor.History` per trial;
- ``fixed-angle``: stop at the first frame in the primitive's best angle bin (:func:`tune_fixed_angle`);
- ``force-limit``: the industrial gripper's rule, stop once the servo load passes the primitive's force
  setting (:func:`tune_force_limit`);
- ``first-contact``: stop at the first tactile bit;
- ``oracle``: branch the simulation at every frame in contact, run the lift-and-hold and stop at the first hold
  (the upper bound: it sees the scoring's own physics);
- ``never``: close fully (180 deg);
- ``service:<name>``: the same decision asked of a running ``graspprim serve`` over its WebSocket
  ``/v1/stop/stream?model=<name>`` (one connection per trial, so the server keeps the trial's history).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from graspprim.sim_collect.collect.holding import OUTCOME_HOLD, HoldTrial, try_hold
from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.world.env import GraspEnv, Observation

__all__ = ["POLICY_KINDS", "FirstContactPolicy", "FixedAnglePolicy", "ForceLimitPolicy", "ModelPolicy",
           "NeverPolicy", "OraclePolicy", "Policy", "ServicePolicy", "TrialContext", "make_policies", "make_policy",
           "tune_fixed_angle", "tune_force_limit"]

#: Policy names :func:`make_policy` accepts (``model:<name>`` takes an artifact folder name).
POLICY_KINDS = ("model:<name>", "fixed-angle", "force-limit", "first-contact", "oracle", "never", "service:<name>")
_PRIMITIVE_OF_CODE = {1: "fingertip", 2: "palm", 3: "wrapping"}


@dataclass(frozen=True)
class TrialContext:
    """What a policy is told when a trial starts.

    Attributes:
        primitive: the primitive being executed (``fingertip``, ``palm`` or ``wrapping``).
        frame_dt_s: the control period (s).
        env: the trial's simulation, for ``privileged`` policies only (``None`` for every other policy).
    """

    primitive: str
    frame_dt_s: float
    env: GraspEnv | None = None


class Policy:
    """Base class: never stops (the executor stops anyway at full closure) and never tightens."""

    name = "policy"
    #: True only for the oracle: it is handed the simulation (the scoring's own physics).
    privileged = False

    def reset(self, context: TrialContext | None = None) -> None:
        """Start a new trial (``None``: no trial context, e.g. a policy tried on hand-made observations)."""

    def decide(self, obs: Observation) -> bool:
        """True to stop closing at this frame."""
        return False

    def tighten(self, obs: Observation) -> float:
        """Degrees to close further at this frame of the lift and hold (0: hold the motor where it is)."""
        return 0.0

    def close(self) -> None:
        """End the trial (the executor calls it once the stop is decided)."""

    def describe(self) -> dict[str, Any]:
        """JSON-serialisable description for the summary."""
        return {"kind": self.name}


class NeverPolicy(Policy):
    """Close fully: never stops before 180 deg."""

    name = "never"


class FirstContactPolicy(Policy):
    """Stop at the first frame with any tactile bit set."""

    name = "first-contact"

    def decide(self, obs: Observation) -> bool:
        return bool(np.any(obs.T))


class FixedAnglePolicy(Policy):
    """Stop at the first frame whose angle bin reaches the primitive's tuned bin.

    Args:
        table: primitive name -> angle bin (0..35), as :func:`tune_fixed_angle` returns it.
    """

    name = "fixed-angle"

    def __init__(self, table: dict[str, int]) -> None:
        if not table:
            raise ConfigError("fixed-angle needs a non-empty primitive -> angle bin table")
        self.table = {str(k): int(v) for k, v in table.items()}
        self._bin: int | None = None

    def reset(self, context: TrialContext | None = None) -> None:
        self._bin = None
        if context is not None:
            if context.primitive not in self.table:
                raise ConfigError(f"fixed-angle has no angle for primitive {context.primitive!r} "
                                  f"(tuned for {sorted(self.table)})")
            self._bin = self.table[context.primitive]

    def decide(self, obs: Observation) -> bool:
        target = self._bin if self._bin is not None else self.table[_PRIMITIVE_OF_CODE[int(obs.M)]]
        return int(obs.A_bin) >= target

    def describe(self) -> dict[str, Any]:
        return {"kind": self.name, "angle_bin": dict(sorted(self.table.items()))}


def tune_fixed_angle(frames) -> dict[str, int]:
    """The best single stop angle bin per primitive from a dataset's oracle labels.

    For each primitive and each angle bin ``b``, the share of executions whose first frame with
    ``A_bin >= b`` has outcome hold; the bin with the largest share wins (ties: the smaller bin).

    Args:
        frames: a :func:`graspprim.dataset.reader.load_frames` frame (columns ``episode_index, primitive, A_bin,
            outcome``), or a dataset folder.
    """
    import pandas as pd

    if isinstance(frames, (str, Path)):
        from graspprim.dataset.reader import load_frames

        frames = load_frames(Path(frames))
    df = pd.DataFrame(frames)[["episode_index", "primitive", "A_bin", "outcome"]]
    if df.empty:
        raise ConfigError("fixed-angle tuning needs a dataset with frames")
    table: dict[str, int] = {}
    for primitive, part in df.groupby("primitive", sort=True):
        part = part.sort_values(["episode_index", "A_bin"], kind="stable")
        n_ep = part["episode_index"].nunique()
        best_bin, best_share = 0, -1.0
        for b in range(36):
            first = part[part["A_bin"] >= b].groupby("episode_index", sort=False).head(1)
            share = float((first["outcome"] == OUTCOME_HOLD).sum()) / n_ep
            if share > best_share + 1e-12:
                best_bin, best_share = b, share
        table[str(primitive)] = best_bin
    return table


class ForceLimitPolicy(Policy):
    """Stop once the servo load reaches the primitive's force setting (the industrial gripper's rule).

    "Close until the motor current reaches the force setting" is how an electric parallel gripper detects and
    holds an object; here the setting is tuned per primitive on the training data (:func:`tune_force_limit`).

    Args:
        table: primitive name -> load setting (N·m).
    """

    name = "force-limit"

    def __init__(self, table: dict[str, float]) -> None:
        if not table:
            raise ConfigError("force-limit needs a non-empty primitive -> load setting table")
        self.table = {str(k): float(v) for k, v in table.items()}
        self._limit_nm: float | None = None

    def reset(self, context: TrialContext | None = None) -> None:
        self._limit_nm = None
        if context is not None:
            if context.primitive not in self.table:
                raise ConfigError(f"force-limit has no setting for primitive {context.primitive!r} "
                                  f"(tuned for {sorted(self.table)})")
            self._limit_nm = self.table[context.primitive]

    def decide(self, obs: Observation) -> bool:
        limit = self._limit_nm if self._limit_nm is not None else self.table[_PRIMITIVE_OF_CODE[int(obs.M)]]
        return float(obs.L_nm) >= limit

    def describe(self) -> dict[str, Any]:
        return {"kind": self.name, "load_setting_nm": dict(sorted(self.table.items()))}


def tune_force_limit(frames, n_candidates: int = 200) -> dict[str, float]:
    """The best single servo-load setting per primitive from a dataset's oracle labels.

    For each primitive and each candidate setting ``c`` (``n_candidates`` quantiles of the primitive's load
    readings), the share of executions that hold when stopped at their first frame with ``L_Nm >= c`` (an
    execution that never reaches ``c`` closes fully: its last frame's outcome); the best share wins (ties: the
    lower setting).

    Args:
        frames: a :func:`graspprim.dataset.reader.load_frames` frame (columns ``episode_index, frame_index,
            primitive, L_Nm, outcome``), or a dataset folder.
        n_candidates: settings tried per primitive.

    Raises:
        ConfigError: the dataset has no frames or no motor load column (recorded before the load sensor).
    """
    import pandas as pd

    if isinstance(frames, (str, Path)):
        from graspprim.dataset.reader import load_frames

        frames = load_frames(Path(frames))
    df = pd.DataFrame(frames)
    if "L_Nm" not in df.columns:
        raise ConfigError("force-limit tuning needs the servo load (column L_Nm, feature observation.motor_load); "
                          "this dataset was recorded without it: collect it again")
    if df.empty:
        raise ConfigError("force-limit tuning needs a dataset with frames")
    table: dict[str, float] = {}
    for primitive, part in df.groupby("primitive", sort=True):
        part = part.sort_values(["episode_index", "frame_index"], kind="stable")
        episodes = [(np.maximum.accumulate(g["L_Nm"].to_numpy(np.float64)), g["outcome"].to_numpy())
                    for _, g in part.groupby("episode_index", sort=False)]
        candidates = np.unique(np.quantile(part["L_Nm"].to_numpy(np.float64), np.linspace(0, 1, n_candidates)))
        shares = np.zeros(len(candidates))
        for running_max, outcome in episodes:
            first = np.minimum(np.searchsorted(running_max, candidates, side="left"), len(outcome) - 1)
            shares += outcome[first] == OUTCOME_HOLD
        table[str(primitive)] = float(candidates[int(np.argmax(shares))])
    return table


class ModelPolicy(Policy):
    """A trained stop (or hold) model, decided as the service decides (:mod:`graspprim.service.predictor`)."""

    def __init__(self, name: str, folder: Path) -> None:
        from graspprim.service.predictor import DECISION_TASKS, load_model

        folder = Path(folder)
        if not folder.is_dir():
            raise ConfigError(f"model:{name}: no artifact folder {folder}")
        self.model = load_model(name, folder)
        if self.model.task not in DECISION_TASKS:
            raise ConfigError(f"model:{name} is a {self.model.task!r} model; a stop policy needs one of "
                              f"{list(DECISION_TASKS)}")
        self.name = f"model:{name}"
        self._history = None

    def reset(self, context: TrialContext | None = None) -> None:
        from graspprim.service.predictor import History

        self._history = History()

    def decide(self, obs: Observation) -> bool:
        group = (int(obs.M), tuple(int(v) for v in obs.T), tuple(int(v) for v in obs.P), int(obs.A_bin))
        stop, _p = self.model.decide(group, self._history)
        return bool(stop)

    def describe(self) -> dict[str, Any]:
        card = self.model.card
        return {"kind": "model", "model": card.get("model"), "task": self.model.task,
                "history": self.model.history, "version": self.model.version}


class OraclePolicy(Policy):
    """Stop at the first frame whose branched lift-and-hold holds (frames without contact are skipped).

    Args:
        trial: the lift-and-hold the executor scores with (must match it for the bound to be exact).
    """

    name = "oracle"
    privileged = True

    def __init__(self, trial: HoldTrial | None = None) -> None:
        self.trial = trial or HoldTrial()
        self._env: GraspEnv | None = None
        self.n_trials = 0

    def reset(self, context: TrialContext | None = None) -> None:
        if context is None or context.env is None:
            raise ConfigError("the oracle policy needs the trial's environment")
        self._env = context.env

    def decide(self, obs: Observation) -> bool:
        env = self._env
        if env.privileged().squeeze_force_n <= 0.0:  # nothing holds the object: a lift cannot succeed
            return False
        snap = env.save_state()
        result = try_hold(env, self.trial)
        env.restore_state(snap)
        self.n_trials += 1
        return result.outcome == OUTCOME_HOLD


class ServicePolicy(Policy):
    """Stop decisions from a running service's WebSocket ``/v1/stop/stream`` (one connection per trial).

    Args:
        url: the service's base URL (``http://host:port`` or ``ws://host:port``).
        model: the model name (``?model=``).
        api_key: sent as ``X-API-Key`` when the service requires one.
        timeout_s: per-reply timeout (s).
    """

    def __init__(self, url: str, model: str, api_key: str | None = None, timeout_s: float = 10.0) -> None:
        base = str(url).rstrip("/")
        if base.startswith("http://") or base.startswith("https://"):
            base = "ws" + base[len("http"):]
        elif not base.startswith(("ws://", "wss://")):
            base = "ws://" + base
        self.url = f"{base}/v1/stop/stream?model={model}"
        self.name = f"service:{model}"
        self.api_key = api_key
        self.timeout_s = timeout_s
        self._ws = None
        self._cm = None
        self._seq = 0
        self.version: str | None = None

    def reset(self, context: TrialContext | None = None) -> None:
        from websockets.sync.client import connect

        self.close()
        headers = {"X-API-Key": self.api_key} if self.api_key else None
        try:
            self._cm = connect(self.url, additional_headers=headers, open_timeout=self.timeout_s)
            self._ws = self._cm.__enter__()  # the connection lives for one trial; close() exits it
        except Exception as exc:  # noqa: BLE001 - connection refused, handshake rejected (401, 404...)
            raise ConfigError(f"{self.name}: cannot open {self.url}: {exc}") from exc
        self._seq = 0

    def decide(self, obs: Observation) -> bool:
        import json

        self._seq += 1
        message = {"mode": int(obs.M), "tactile": [int(v) for v in obs.T], "pressure": [int(v) for v in obs.P],
                   "angle_deg": float(min(180.0, max(0.0, obs.A_deg))), "seq": self._seq}
        self._ws.send(json.dumps(message))
        reply = json.loads(self._ws.recv(timeout=self.timeout_s))
        if "error" in reply:
            raise ConfigError(f"{self.name}: the service refused a group: {reply['error']}")
        self.version = reply.get("version")
        return bool(reply["stop"])

    def close(self) -> None:
        if self._ws is not None:
            cm, self._cm, self._ws = self._cm, None, None
            cm.__exit__(None, None, None)

    def describe(self) -> dict[str, Any]:
        return {"kind": "service", "url": self.url, "version": self.version}


def make_policy(spec: str, models: Path | None = None, fixed_angle_table: dict[str, int] | None = None,
                dataset: Path | None = None, trial: HoldTrial | None = None, service: str | None = None,
                api_key: str | None = None, force_limit_table: dict[str, float] | None = None) -> Policy:
    """Build a policy from its command-line name.

    Args:
        spec: ``model:<name>``, ``fixed-angle``, ``force-limit``, ``first-contact``, ``oracle``, ``never`` or
            ``service:<name>``.
        models: folder of artifact folders (for ``model:<name>``).
        fixed_angle_table: primitive -> angle bin (for ``fixed-angle``; else tuned on ``dataset``).
        dataset: a collected dataset to tune ``fixed-angle`` and ``force-limit`` on.
        trial: the executor's lift-and-hold (for ``oracle``).
        service: base URL of a running ``graspprim serve`` (for ``service:<name>``).
        api_key: its API key, if it requires one.
        force_limit_table: primitive -> load setting in N·m (for ``force-limit``; else tuned on ``dataset``).

    Raises:
        ConfigError: an unknown name (the message lists the allowed ones) or a missing input.
    """
    spec = str(spec).strip()
    if spec.startswith("model:"):
        name = spec[len("model:"):]
        if not name:
            raise ConfigError("model policy needs a name: model:<name> (an artifact folder under --models)")
        if models is None:
            raise ConfigError(f"{spec} needs --models (the folder holding the artifact folder {name!r})")
        return ModelPolicy(name, Path(models) / name)
    if spec.startswith("service:"):
        name = spec[len("service:"):]
        if not name or service is None:
            raise ConfigError(f"{spec}: service:<name> needs a model name and --service URL")
        return ServicePolicy(service, name, api_key=api_key)
    if spec == "fixed-angle":
        if fixed_angle_table is None:
            if dataset is None:
                raise ConfigError("fixed-angle needs --dataset (tuned on its oracle labels) or a table")
            fixed_angle_table = tune_fixed_angle(Path(dataset))
        return FixedAnglePolicy(fixed_angle_table)
    if spec == "force-limit":
        if force_limit_table is None:
            if dataset is None:
                raise ConfigError("force-limit needs --dataset (its settings are tuned on the oracle labels)")
            force_limit_table = tune_force_limit(Path(dataset))
        return ForceLimitPolicy(force_limit_table)
    if spec == "first-contact":
        return FirstContactPolicy()
    if spec == "oracle":
        return OraclePolicy(trial)
    if spec == "never":
        return NeverPolicy()
    raise ConfigError(f"unknown policy {spec!r}; allowed: {', '.join(POLICY_KINDS)}")


def make_policies(specs: tuple[str, ...], **kwargs: Any) -> list[Policy]:
    """:func:`make_policy` for each name (a picklable factory for worker processes, via ``functools.partial``)."""
    return [make_policy(spec, **kwargs) for spec in specs]
