"""The summary blocks of a closed-loop run: outcome rates per policy, per object and per seen/unseen split."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["OUTCOMES", "RATE_KEYS", "policy_block", "rates"]

#: Outcome names of a trial.
OUTCOMES = ("success", "drop", "slip", "crush")
#: The rate keys of every summary block.
RATE_KEYS = ("success_rate", "drop_rate", "crush_rate", "slip_rate")


def rates(rows: list[Any]) -> dict[str, Any]:
    """Outcome rates and means of a list of :class:`~graspprim.sim_collect.execute.executor.TrialResult` rows."""
    n = len(rows)
    if n == 0:
        return {"n_trials": 0, **{k: None for k in RATE_KEYS}}
    count = {o: sum(r.outcome == o for r in rows) for o in OUTCOMES}
    cups = [r.deform_rate for r in rows if r.deform_rate is not None]
    viewed = [r.view_matches_rule for r in rows if r.view_matches_rule is not None]
    return {
        "n_trials": n,
        **{f"{o}_rate": count[o] / n for o in ("success", "drop", "crush", "slip")},
        "mean_stop_angle_deg": float(np.mean([r.stop_angle_deg for r in rows])),
        "mean_frames_to_stop": float(np.mean([r.frames_to_stop for r in rows])),
        "mean_time_to_grasp_s": float(np.mean([r.time_to_grasp_s for r in rows])),
        "mean_cup_deform_rate": float(np.mean(cups)) if cups else None,
        "view_rule_agreement": float(np.mean(viewed)) if viewed else None,
    }


def policy_block(description: dict[str, Any], rows: list[Any], entries, unseen: bool) -> dict[str, Any]:
    """One policy's summary: its rates, ``per_object`` rows and the ``seen``/``unseen`` blocks.

    Args:
        description: the policy's ``describe()``.
        rows: its trial rows.
        entries: ``(ObjectSpec, split)`` of the run, in order.
        unseen: whether the run had unseen objects (else ``unseen`` is ``None``).
    """
    per_object = []
    for spec, split in entries:
        sub = [r for r in rows if r.object == spec.name and r.split == split]
        primitives = sorted({r.primitive for r in sub})
        per_object.append({"object": spec.name, "category": spec.category, "split": split,
                           "primitive": primitives[0] if len(primitives) == 1 else "/".join(primitives),
                           "rule_primitive": sub[0].rule_primitive, **rates(sub)})
    return {**rates(rows), "policy": description, "per_object": per_object,
            "seen": rates([r for r in rows if r.split == "seen"]),
            "unseen": rates([r for r in rows if r.split == "unseen"]) if unseen else None}
