"""Does stopping here hold? Lift-and-hold trials from the current state of a GraspEnv.

The physics that labels the data: hold the motor where it is, settle, lift the object ~10 cm and
hold it ~1 s, then score *drop/slip* (it fell, or slid more than ~5 mm relative to the
fingertips), *crush* (squeeze beyond the object's ``deformation_force``, or a soft cup's deform
rate beyond 1.1) or *hold*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspprim.sim_collect.env import GraspEnv

OUTCOME_DROP, OUTCOME_HOLD, OUTCOME_CRUSH = 0, 1, 2
OUTCOME_NAMES = ("drop", "hold", "crush")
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
    hold_s: float = 1.0
    slip_tol_m: float = 0.005


@dataclass(frozen=True)
class HoldResult:
    """Outcome of one lift-and-hold trial.

    Attributes:
        outcome: 0 drop/slip, 1 hold, 2 crush.
        slip_m: displacement of the object relative to the fingertips over the trial (m).
        lifted_m: how far the object rose (m).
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


def try_hold(env: GraspEnv, trial: HoldTrial | None = None) -> HoldResult:
    """Run a lift-and-hold from the env's current state (the state is consumed: branch first)."""
    trial = trial or HoldTrial()
    probe = env.probe
    start_z = probe.object_position()[2]
    peaks = {"squeeze": probe.squeeze_force(), "deform": probe.deform_rate()}

    def track() -> None:
        peaks["squeeze"] = max(peaks["squeeze"], probe.squeeze_force())
        peaks["deform"] = max(peaks["deform"], probe.deform_rate())

    env.run(trial.settle_s, on_frame=track)
    ref = probe.object_in_fingertip_frame()
    env.lift(trial.lift_m, trial.lift_s, on_frame=track)
    env.run(trial.hold_s, on_frame=track)
    slip = float(np.linalg.norm(probe.object_in_fingertip_frame() - ref))
    lifted = float(probe.object_position()[2] - start_z)
    spec = env.spec
    if spec.soft:
        crushed = peaks["deform"] > CUP_CRUSH_DEFORM_RATE
    else:
        crushed = spec.deformation_force is not None and peaks["squeeze"] > spec.deformation_force
    if crushed:
        outcome = OUTCOME_CRUSH
    elif slip > trial.slip_tol_m or lifted < 0.5 * trial.lift_m:
        outcome = OUTCOME_DROP
    else:
        outcome = OUTCOME_HOLD
    return HoldResult(outcome, slip, lifted, peaks["squeeze"], peaks["deform"])
