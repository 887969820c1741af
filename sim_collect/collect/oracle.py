"""Oracle labels from physics for every sampling moment of one closing execution.

For a frame, the label is the outcome of stopping there: branch the simulation at that frame,
hold the motor, lift and hold (:func:`graspprim.sim_collect.collect.holding.try_hold`). Doing that for
every frame costs a lift-and-hold per frame, so :func:`label_execution` exploits the structure of
closing: outcomes are piecewise constant in the motor angle (drop until the grip suffices, hold,
then possibly crush, or drop again when an object pops out). It evaluates one frame per 5 deg
angle bin, skips frames with no hand-object contact (nothing can lift the object), checks every
``stride`` bins and bisects wherever two checks disagree, then refines the first holding bin to
the frame. ``label_execution(..., exhaustive=True)`` is the full sweep the tests compare against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspprim.sim_collect.collect.holding import OUTCOME_DROP, OUTCOME_HOLD, HoldResult, HoldTrial, try_hold
from graspprim.sim_collect.world.env import GraspEnv, Snapshot


@dataclass
class FrameLabels:
    """Labels of one execution's frames.

    Attributes:
        outcome: (n,) int64, 0 drop/slip, 1 hold, 2 crush: what stopping at the frame gives.
        stop: (n,) int64, 1 only at the first frame whose outcome is hold (the paper's label).
        trial_slip_m: (n,) float32, slip measured by the frame's own trial, NaN where none ran.
        evaluated: (n,) bool, frames whose outcome came from their own trial.
        n_trials: lift-and-hold trials run.
        trial_steps: physics steps spent in trials.
    """

    outcome: np.ndarray
    stop: np.ndarray
    trial_slip_m: np.ndarray
    evaluated: np.ndarray
    n_trials: int
    trial_steps: int


class _Evaluator:
    """Cached lift-and-hold trials on saved frame states."""

    def __init__(self, env: GraspEnv, snaps: list[Snapshot], in_contact: np.ndarray, trial: HoldTrial) -> None:
        self.env, self.snaps, self.in_contact, self.trial = env, snaps, in_contact, trial
        self.results: dict[int, HoldResult | None] = {}
        self.steps = 0

    def outcome(self, frame: int) -> int:
        if frame not in self.results:
            if not self.in_contact[frame]:
                self.results[frame] = None  # no contact: the hand cannot lift the object
            else:
                self.env.restore_state(self.snaps[frame])
                t0 = self.env.data.time
                self.results[frame] = try_hold(self.env, self.trial)
                self.steps += round((self.env.data.time - t0) / self.env.model.opt.timestep)
        result = self.results[frame]
        return OUTCOME_DROP if result is None else result.outcome


def _fill_bins(ev: _Evaluator, reps: list[int], stride: int) -> list[int]:
    """Outcome of each bin's representative frame, assuming constancy between agreeing checks."""
    n = len(reps)
    known: dict[int, int] = {}
    checks = sorted(set(range(0, n, stride)) | {n - 1})
    for i in checks:
        known[i] = ev.outcome(reps[i])

    def bisect(lo: int, hi: int) -> None:  # known[lo] != known[hi]
        if hi - lo <= 1:
            return
        mid = (lo + hi) // 2
        known[mid] = ev.outcome(reps[mid])
        if known[mid] != known[lo]:
            bisect(lo, mid)
        if known[mid] != known[hi]:
            bisect(mid, hi)

    for lo, hi in zip(checks, checks[1:], strict=False):
        if known[lo] != known[hi]:
            bisect(lo, hi)
    out, last = [], known[0]
    for i in range(n):
        last = known.get(i, last)
        out.append(last)
    return out


def label_execution(env: GraspEnv, snaps: list[Snapshot], angle_bins: np.ndarray, in_contact: np.ndarray,
                    trial: HoldTrial | None = None, stride: int = 4, exhaustive: bool = False) -> FrameLabels:
    """Label every frame of an execution whose frame states were saved in ``snaps``.

    Args:
        env: the execution's environment (its state is consumed by the trials).
        snaps: (n,) saved state at each frame.
        angle_bins: (n,) motor angle bin of each frame.
        in_contact: (n,) whether the hand touched the object at the frame (privileged).
        trial: how lift-and-hold trials are run.
        stride: bins between coarse checks (bisection fills in between where checks disagree).
        exhaustive: run a trial at every frame instead (the reference the search is tested against).

    Returns:
        The frames' labels.
    """
    trial = trial or HoldTrial()
    n = len(snaps)
    ev = _Evaluator(env, snaps, np.asarray(in_contact, bool), trial)
    outcome = np.zeros(n, dtype=np.int64)
    if exhaustive:
        for f in range(n):
            outcome[f] = ev.outcome(f)
    else:
        bins = np.asarray(angle_bins)
        # Representative of a bin: its last frame (the most closed state in the bin).
        starts = np.flatnonzero(np.r_[True, bins[1:] != bins[:-1]])
        ends = np.r_[starts[1:] - 1, n - 1]
        bin_outcome = _fill_bins(ev, ends.tolist(), stride)
        for s, e, o in zip(starts, ends, bin_outcome, strict=True):
            outcome[s:e + 1] = o
        first_bin = next((k for k, o in enumerate(bin_outcome) if o == OUTCOME_HOLD), None)
        if first_bin is not None:
            # The first hold lies in this bin's frames: bisect them, holds being monotone within a bin.
            lo, hi = int(starts[first_bin]) - 1, int(ends[first_bin])  # outcome(lo) != hold, outcome(hi) == hold
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if ev.outcome(mid) == OUTCOME_HOLD:
                    hi = mid
                else:
                    lo = mid
            outcome[starts[first_bin]:hi] = ev.outcome(lo) if lo >= 0 else OUTCOME_DROP
            outcome[hi:ends[first_bin] + 1] = OUTCOME_HOLD
        for f, result in ev.results.items():  # a frame's own trial overrides its bin's
            outcome[f] = OUTCOME_DROP if result is None else result.outcome
    stop = np.zeros(n, dtype=np.int64)
    holds = np.flatnonzero(outcome == OUTCOME_HOLD)
    if holds.size:
        stop[holds[0]] = 1
    slip = np.full(n, np.nan, dtype=np.float32)
    evaluated = np.zeros(n, dtype=bool)
    for f, result in ev.results.items():
        evaluated[f] = True
        if result is not None:
            slip[f] = result.slip_m
    n_trials = sum(r is not None for r in ev.results.values())
    return FrameLabels(outcome, stop, slip, evaluated, n_trials, ev.steps)
