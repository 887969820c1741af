"""Point-cloud grasp selection (paper 004, Sec. IV): segmentation, box frame, width profiles, s/c/h, ranking.

Public names are imported lazily, so ``from graspprim.features.primitive_rule import PrimitiveRule`` (used by
the data collector and the classifiers) does not pull in SciPy or open3d. Low-level helpers (RANSAC, the
rotating calipers, the Fourier design matrix) stay in their modules and are intentionally not re-exported.
"""

from __future__ import annotations

from graspprim.lazy import lazy_exports

_EXPORTS = {
    "FeaturesError": "graspprim.features.errors",
    "CloudError": "graspprim.features.errors",
    "SegmentationError": "graspprim.features.errors",
    "SelectionConfigError": "graspprim.features.errors",
    "PrimitiveRule": "graspprim.features.primitive_rule",
    "PRIMITIVES": "graspprim.features.primitive_rule",
    "SelectionConfig": "graspprim.features.config",
    "SegmentationConfig": "graspprim.features.config",
    "check_points": "graspprim.features.cloud_io",
    "load_cloud": "graspprim.features.cloud_io",
    "save_cloud": "graspprim.features.cloud_io",
    "ObjectFrame": "graspprim.features.object_frame",
    "WidthProfiles": "graspprim.features.width_profile",
    "GraspCandidate": "graspprim.features.selection",
    "SelectionResult": "graspprim.features.selection",
    "select_grasps": "graspprim.features.selection",
}

__all__, __getattr__, __dir__ = lazy_exports("graspprim.features", _EXPORTS)
