"""Does stopping here hold? Lift-and-hold trials from the current state of a GraspEnv.

The physics that labels the data *and* scores the closed-loop trials (one definition, so a label says exactly
what the executor will score): hold the motor where it is, settle, lift the object 10 cm in 0.5 s and hold it
2 s — a user judges a grasp by whether it survives being carried, and 1 s let slow slips (an apple, a towel)
pass as holds that the executor then scored as slips — and score *drop/slip* (it slid more than ~5 mm
relative to the fingertips, which includes staying on the table), *crush* (squeeze beyond the object's
``deformation_force``, or a soft cup's deform rate beyond 1.1) or *hold*.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from graspprim.dataset.schema import OUTCOME_CRUSH, OUTCOME_DROP, OUTCOME_HOLD, OUTCOME_NAMES
from graspprim.sim_collect.world.env import GraspEnv

__all__ = ("OUTCOME_CRUSH", "OUTCOME_DROP", "OUTCOME_HOLD", "HoldResult", "HoldTrial", "try_hold")

CUP_CRUSH_DEFORM_RATE = 1.1


@dataclass(frozen=True)
class HoldTrial:
    """How a lift is run and judged.

    Attributes:
        settle_s: motor held before the lift (s).
        lift_m: lift height (m).
        lift_s: lift duration (s).
        hold_s: hold after the lift (s).
        slip_tol_m: largest displacement relative to the fingertips that still counts as held (m).
    """

    settle_s: float = 0.1
    lift_m: float = 0.10
    lift_s: float = 0.5
    hold_s: float = 2.0
    slip_tol_m: float = 0.005


@dataclass(frozen=True)
class HoldResult:
    """Outcome of one lift-and-hold trial.

    Attributes:
        outcome: 0 drop/slip, 1 hold, 2 crush.
        slip_m: displacement of the object relative to the fingertips since the lift began (m).
        lifted_m: how far the object rose by the end of the trial (m).
        max_squeeze_n: peak squeeze force during the trial (N).
        max_deform_rate: peak rim deform rate (1.0 for rigid objects).
    """

    outcome: int
    slip_m: float
    lifted_m: float
    max_squeeze_n: float
    max_deform_rate: float

    @property
    def name(self) -> str:
        """``drop``, ``hold`` or ``crush``."""
        return OUTCOME_NAMES[self.outcome]


class _TrialOver(Exception):
    """Raised inside a trial's frame callback once its outcome is decided."""


def try_hold(env: GraspEnv, trial: HoldTrial | None = None,
             on_frame: Callable[[GraspEnv], None] | None = None) -> HoldResult:
    """Run a lift-and-hold from the env's current state (the state is consumed: branch first).

    The first event decides and ends the trial early: *crush* as soon as the squeeze passes the
    object's ``deformation_force`` (or a soft cup's rim deform rate passes 1.1), *drop/slip* as soon
    as the object has moved more than ``slip_tol_m`` relative to the fingertips since the lift
    began; a trial that sees neither through settle, lift and hold is a *hold*.

    Args:
        env: the grasp, stopped where the trial starts.
        trial: how the lift is run and judged.
        on_frame: called after every judged frame (e.g. a policy that tightens the grip while it is carried);
            it may change the motor command (:meth:`GraspEnv.command_motor`), never the judging.
    """
    trial = trial or HoldTrial()
    probe = env.probe
    spec = env.spec
    crush_force = spec.deformation_force if not spec.soft else None
    state = {"squeeze": 0.0, "deform": 1.0, "ref": None, "slip": 0.0, "outcome": OUTCOME_HOLD, "z0": None}

    def watch() -> None:
        if state["z0"] is None:  # read after a step, so a live and a restored branch agree
            state["z0"] = probe.object_position()[2]
        squeeze = probe.squeeze_force()
        deform = probe.deform_rate()
        state["squeeze"] = max(state["squeeze"], squeeze)
        state["deform"] = max(state["deform"], deform)
        if (crush_force is not None and squeeze > crush_force) or (spec.soft and deform > CUP_CRUSH_DEFORM_RATE):
            state["outcome"] = OUTCOME_CRUSH
            raise _TrialOver
        if state["ref"] is not None:
            state["slip"] = math.dist(probe.object_in_fingertip_frame().tolist(), state["ref"])
            if state["slip"] > trial.slip_tol_m:
                state["outcome"] = OUTCOME_DROP
                raise _TrialOver
        if on_frame is not None:
            on_frame(env)

    try:
        env.run(trial.settle_s, on_frame=watch)
        state["ref"] = probe.object_in_fingertip_frame().tolist()
        env.lift(trial.lift_m, trial.lift_s, on_frame=watch)
        env.run(trial.hold_s, on_frame=watch)
    except _TrialOver:
        pass
    lifted = float(probe.object_position()[2] - state["z0"])
    return HoldResult(state["outcome"], state["slip"], lifted, state["squeeze"], state["deform"])
