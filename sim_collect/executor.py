"""Closed-loop grasp execution: close frame by frame, let a policy say stop, then lift, hold and score.

One *trial* is (object, trial number): its randomisation (object pose error, friction, mass, switch
thresholds, suction time constants) is drawn from ``SeedSequence([seed, object_index, trial])``, so every
policy of a run sees the same physical trials. A trial builds the
:class:`~graspprim.sim_collect.env.GraspEnv` for the object's primitive (paper 004's width/thickness rule,
:func:`~graspprim.sim_collect.rule.rule_primitive`, unless one is given), approaches the pre-grasp pose, then
closes at the motor's speed one 10 ms frame at a time, asking the policy on every frame's group
{M, T, P, A}; it stops at the first yes or at full closure (180 deg) and scores the stop with
:func:`~graspprim.sim_collect.holding.try_hold` (lift 10 cm, hold 2 s): ``success`` (held, not crushed),
``drop`` (includes slip: the object moved more than 5 mm relative to the fingertips) or ``crush``.

Not covered here (issue 8): the grasp pose comes from the object's planned pose (``plan_grasp``), not from
the simulated depth view and ``/v1/grasp``. Policies run in process or, as ``service:<name>``, over a running
service's WebSocket ``/v1/stop/stream`` (:class:`~graspprim.sim_collect.policies.ServicePolicy`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from graspprim.sim_collect.catalog import ObjectSpec
from graspprim.sim_collect.env import GraspEnv, Randomization
from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.hand_config import MOTOR_ANGLE_MAX_DEG, HandConfig
from graspprim.sim_collect.holding import OUTCOME_CRUSH, OUTCOME_HOLD, HoldTrial, try_hold
from graspprim.sim_collect.policies import Policy
from graspprim.sim_collect.rule import rule_primitive

__all__ = ["OUTCOMES", "RATE_KEYS", "TrialResult", "run_execution", "run_trial"]

#: Outcome names of a trial (``slip`` is scored as ``drop``; ``slip_rate`` is kept at 0 in the summary).
OUTCOMES = ("success", "drop", "crush")
#: The rate keys of every summary block.
RATE_KEYS = ("success_rate", "drop_rate", "crush_rate", "slip_rate")
#: The lift-and-hold every trial is scored with.
EXECUTION_TRIAL = HoldTrial(hold_s=2.0)


@dataclass(frozen=True)
class TrialResult:
    """One policy's execution of one trial.

    Attributes:
        policy: policy name.
        object: catalog object.
        category: its category.
        split: ``seen`` (the training catalog) or ``unseen``.
        trial: trial number for this object.
        primitive: the primitive executed.
        outcome: ``success``, ``drop`` or ``crush``.
        stopped_by_policy: False when closing reached 180 deg without a stop.
        stop_angle_deg: motor angle at the stop (deg).
        stop_bin: its 5-degree bin.
        frames_to_stop: closing frames before the stop.
        time_to_grasp_s: simulated closing time from the pre-grasp pose to the stop (s).
        slip_m, lifted_m, max_squeeze_n: from the lift-and-hold.
        deform_rate: peak rim deform rate during the lift-and-hold for soft cups, else ``None``.
    """

    policy: str
    object: str
    category: str
    split: str
    trial: int
    primitive: str
    outcome: str
    stopped_by_policy: bool
    stop_angle_deg: float
    stop_bin: int
    frames_to_stop: int
    time_to_grasp_s: float
    slip_m: float
    lifted_m: float
    max_squeeze_n: float
    deform_rate: float | None


def trial_draw(seed: int, object_index: int, trial: int) -> Randomization:
    """The randomisation of trial ``trial`` of object ``object_index`` (the same for every policy)."""
    return Randomization.draw(np.random.default_rng(np.random.SeedSequence([seed, object_index, trial])))


def run_trial(spec: ObjectSpec, policy: Policy, draw: Randomization, primitive: str | None = None,
              hand: HandConfig | None = None, hold: HoldTrial = EXECUTION_TRIAL, trial: int = 0,
              split: str = "seen") -> TrialResult:
    """Approach, close until ``policy`` says stop (or 180 deg), lift, hold and score one trial."""
    primitive = primitive or rule_primitive(spec, hand)
    env = GraspEnv(spec, primitive, hand=hand, randomization=draw)
    obs = env.reset()
    t0 = obs.time_s
    policy.reset(env)
    rate = env.hand.motor_speed_deg_s * env.frame_dt
    cmd, frames, stopped = 0.0, 0, False
    try:
        while True:
            if policy.decide(obs):
                stopped = True
                break
            if cmd >= MOTOR_ANGLE_MAX_DEG:
                break
            cmd = min(MOTOR_ANGLE_MAX_DEG, cmd + rate)
            obs = env.step(cmd)
            frames += 1
    finally:
        policy.close()
    result = try_hold(env, hold)
    outcome = {OUTCOME_HOLD: "success", OUTCOME_CRUSH: "crush"}.get(result.outcome, "drop")
    return TrialResult(
        policy=policy.name, object=spec.name, category=spec.category, split=split, trial=trial, primitive=primitive,
        outcome=outcome, stopped_by_policy=stopped, stop_angle_deg=float(obs.A_deg), stop_bin=int(obs.A_bin),
        frames_to_stop=frames, time_to_grasp_s=float(obs.time_s - t0), slip_m=float(result.slip_m),
        lifted_m=float(result.lifted_m), max_squeeze_n=float(result.max_squeeze_n),
        deform_rate=float(result.max_deform_rate) if spec.soft else None)


def _rates(rows: list[TrialResult]) -> dict[str, Any]:
    n = len(rows)
    if n == 0:
        return {"n_trials": 0, **{k: None for k in RATE_KEYS}}
    count = {o: sum(r.outcome == o for r in rows) for o in OUTCOMES}
    cups = [r.deform_rate for r in rows if r.deform_rate is not None]
    return {
        "n_trials": n,
        "success_rate": count["success"] / n,
        "drop_rate": count["drop"] / n,
        "crush_rate": count["crush"] / n,
        "slip_rate": 0.0,  # slip is scored as a drop (try_hold does not tell them apart)
        "mean_stop_angle_deg": float(np.mean([r.stop_angle_deg for r in rows])),
        "mean_frames_to_stop": float(np.mean([r.frames_to_stop for r in rows])),
        "mean_time_to_grasp_s": float(np.mean([r.time_to_grasp_s for r in rows])),
        "mean_cup_deform_rate": float(np.mean(cups)) if cups else None,
    }


def run_execution(objects: Sequence[ObjectSpec], trials: int, seed: int, policies: Sequence[Policy],
                  unseen: Sequence[ObjectSpec] | None = None, primitive: str | None = None,
                  hand: HandConfig | None = None, hold: HoldTrial = EXECUTION_TRIAL,
                  progress: Callable[[TrialResult], None] | None = None) -> dict[str, Any]:
    """Run every policy on the same trials and summarise.

    Args:
        objects: the seen objects (the training catalog).
        trials: trials per object.
        seed: the run's seed (trial draws use ``SeedSequence([seed, object_index, trial])``, indices over
            ``objects`` then ``unseen``).
        policies: the policies (distinct names).
        unseen: objects the models were not trained on (reported as the ``unseen`` split).
        primitive: execute this primitive on every object instead of the rule's.
        progress: called after each policy's trial.

    Returns:
        ``{"config", "policies", "trials"}``: ``policies[name]`` has ``success_rate``, ``drop_rate``,
        ``crush_rate``, ``slip_rate`` (and means of stop angle, frames, time to grasp, cup deform rate),
        ``per_object`` rows, and ``seen``/``unseen`` blocks (``unseen`` is ``None`` without unseen objects).
    """
    if trials < 1:
        raise ConfigError(f"trials must be >= 1, got {trials}")
    if not policies:
        raise ConfigError("at least one policy is needed")
    names = [p.name for p in policies]
    if len(set(names)) != len(names):
        raise ConfigError(f"policy names must be distinct, got {names}")
    entries = [(o, "seen") for o in objects] + [(o, "unseen") for o in (unseen or [])]
    if not entries:
        raise ConfigError("no objects to execute")
    rows: list[TrialResult] = []
    for k, (spec, split) in enumerate(entries):
        for j in range(trials):
            draw = trial_draw(seed, k, j)
            for policy in policies:
                row = run_trial(spec, policy, draw, primitive=primitive, hand=hand, hold=hold, trial=j, split=split)
                rows.append(row)
                if progress is not None:
                    progress(row)
    summary_policies: dict[str, Any] = {}
    for policy in policies:
        mine = [r for r in rows if r.policy == policy.name]
        per_object = []
        for spec, split in entries:
            sub = [r for r in mine if r.object == spec.name and r.split == split]
            per_object.append({"object": spec.name, "category": spec.category, "split": split,
                               "primitive": sub[0].primitive, **_rates(sub)})
        seen = [r for r in mine if r.split == "seen"]
        unseen_rows = [r for r in mine if r.split == "unseen"]
        summary_policies[policy.name] = {
            **_rates(mine),
            "policy": policy.describe(),
            "per_object": per_object,
            "seen": _rates(seen),
            "unseen": _rates(unseen_rows) if unseen else None,
        }
    config = {"seed": seed, "trials_per_object": trials, "hold": asdict(hold), "primitive": primitive or "rule",
              "objects": [o.name for o in objects], "unseen_objects": [o.name for o in (unseen or [])],
              "policies": names}
    return {"config": config, "policies": summary_policies, "trials": [asdict(r) for r in rows]}
