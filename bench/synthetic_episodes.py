"""Synthetic 150-frame episodes with every feature the dataset declares, for the writer benchmarks.

:func:`graspprim.dataset.synthetic.synthetic_episode` fills the paper's features; the others (the servo load, the
privileged ground truth) get a deterministic ramp of their declared dtype and shape, so the writer stores what a
collected episode holds.
"""

from __future__ import annotations

import numpy as np

from graspprim.dataset.schema import EPISODE_FEATURES, EpisodeRecord
from graspprim.dataset.synthetic import synthetic_episode


def full_synthetic_episode(index: int, n_frames: int = 150) -> EpisodeRecord:
    """Episode ``index`` of ``n_frames`` frames with every feature of :data:`EPISODE_FEATURES`."""
    record = synthetic_episode(index, n_frames=n_frames)
    for name, spec in EPISODE_FEATURES.items():
        if name not in record.frames:
            ramp = np.linspace(0.0, 1.0, n_frames * spec["shape"][0]).reshape(n_frames, spec["shape"][0])
            record.frames[name] = ramp.astype(spec["dtype"])
    return record
