"""The frame schema of a graspprim dataset (LeRobot v3.0 feature spec) and the episode record the writer takes.

One frame is one "data group" of Wu et al. sampled at a fixed rate: the grasp primitive ``M`` (1 fingertip,
2 palm, 3 wrapping), the 8 tactile switches ``T0..T7``, the 8 suction switches ``P0..P7`` and the drive-motor
angle ``A_deg`` make ``observation.state``; the angle bin, the labels and the privileged ground truth sit
beside it. The LeRobot bookkeeping columns (``timestamp``, ``frame_index``, ``episode_index``, ``index``,
``task_index``) are filled by the writer, never by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "BOOKKEEPING_FEATURES",
    "EPISODE_FEATURES",
    "FEATURES",
    "GEOMETRY_KEYS",
    "N_ANGLE_BINS",
    "OUTCOME_CRUSH",
    "OUTCOME_DROP",
    "OUTCOME_HOLD",
    "OUTCOME_NAMES",
    "STATE_NAMES",
    "EpisodeRecord",
    "flat_columns",
]

TACTILE_NAMES = [f"T{i}" for i in range(8)]
SUCTION_NAMES = [f"P{i}" for i in range(8)]
STATE_NAMES = ["M", *TACTILE_NAMES, *SUCTION_NAMES, "A_deg"]
N_ANGLE_BINS = 36  # 5° bins over 0–180°
# label.outcome: what stopping at a moment gives. "drop" covers slip (> 5 mm relative to the fingertips).
OUTCOME_DROP, OUTCOME_HOLD, OUTCOME_CRUSH = 0, 1, 2
OUTCOME_NAMES = {OUTCOME_DROP: "drop", OUTCOME_HOLD: "hold", OUTCOME_CRUSH: "crush"}
GEOMETRY_KEYS = ("width", "thickness", "smoothness", "curvature", "relative_position", "height")
REQUIRED_META_KEYS = ("object", "category", "primitive", "seed", "draw")


def _ft(dtype: str, names: list[str]) -> dict[str, Any]:
    return {"dtype": dtype, "shape": [len(names)], "names": list(names)}


# Features an EpisodeRecord carries: name -> LeRobot feature spec (dtype, shape, names per dimension).
EPISODE_FEATURES: dict[str, dict[str, Any]] = {
    "observation.state": _ft("float32", STATE_NAMES),
    "observation.angle_bin": _ft("int64", ["A_bin"]),
    "label.stop": _ft("int64", ["stop"]),
    "label.outcome": _ft("int64", ["outcome"]),
    "privileged.squeeze_force_n": _ft("float32", ["squeeze_force_n"]),
    "privileged.deform_rate": _ft("float32", ["deform_rate"]),
    "privileged.object_pos_world": _ft("float32", ["x", "y", "z"]),
    "privileged.touch_n": _ft("float32", TACTILE_NAMES),
    "privileged.vacuum_kpa": _ft("float32", SUCTION_NAMES),
    "privileged.trial_slip_m": _ft("float32", ["trial_slip_m"]),
}

# LeRobot's DEFAULT_FEATURES (lerobot/datasets/utils.py), written by the writer.
BOOKKEEPING_FEATURES: dict[str, dict[str, Any]] = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}

# The full feature spec as it appears in meta/info.json.
FEATURES: dict[str, dict[str, Any]] = {**EPISODE_FEATURES, **BOOKKEEPING_FEATURES}


@dataclass
class EpisodeRecord:
    """One grasp execution, as the collection loop hands it to :class:`DatasetWriter`.

    Attributes:
        episode_index: 0-based, unique in the dataset; LeRobot addresses episodes by position, so a dataset
            is complete when its episodes are exactly ``0..N-1``.
        task: Natural-language task, e.g. ``"grasp paper_cup_70 with wrapping"``.
        frames: Feature name (a key of :data:`EPISODE_FEATURES`) -> array of shape ``(n_frames, *shape)``
            with the declared dtype (integer inputs may be any safely castable integer dtype; shape-``(1,)``
            features may also be given as ``(n_frames,)``). Units: ``A_deg`` in degrees, forces in N,
            positions and slip in m, vacuum in kPa. ``privileged.trial_slip_m`` is NaN where the oracle ran
            no trial for that frame.
        meta: JSON-serialisable: ``object``, ``category``, ``primitive``, ``seed``, ``draw`` (dict) and
            optionally ``geometry`` (dict of floats, keys from :data:`GEOMETRY_KEYS`).
    """

    episode_index: int
    task: str
    frames: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        """Number of frames (the leading dimension of ``observation.state``)."""
        return int(np.asarray(self.frames["observation.state"]).shape[0])


def flat_columns(feature: str) -> list[str]:
    """Flat DataFrame column names for one feature, as :func:`~graspprim.dataset.reader.load_frames` names them.

    Args:
        feature: A key of :data:`EPISODE_FEATURES`.

    Returns:
        One name per dimension: ``observation.state`` -> ``STATE_NAMES``; ``observation.angle_bin`` ->
        ``["A_bin"]``; ``label.*`` -> ``["stop"]``/``["outcome"]``; ``privileged.<x>`` -> ``priv_<x>`` for
        shape-(1,) features and ``priv_<x>_<name>`` for vectors.
    """
    spec = EPISODE_FEATURES[feature]
    if feature.startswith("privileged."):
        base = "priv_" + feature.removeprefix("privileged.")
        return [base] if spec["shape"] == [1] else [f"{base}_{n}" for n in spec["names"]]
    return list(spec["names"])
