"""Learning: the paper's discretised design matrix, a registry of stop classifiers (decision tree first), the
GRU temporal model, persisted artifacts with model cards, a compiled tree predictor, and primitive choice.

Public names are imported lazily, so ``import graspprim.models`` (and the CLI's ``--help``) does not pull in
torch. Cross-validation, metrics, the information ceiling and reports live in :mod:`graspprim.models.evaluation`,
which imports from here and never the other way round; the ``train`` command (:mod:`.cli`) uses both. Low-level
helpers (tree node checks, the GRU module, window reshaping) stay in their modules and are intentionally not
re-exported.
"""

from __future__ import annotations

from graspprim.lazy import lazy_exports

_EXPORTS = {
    "ModelsError": "graspprim.models.errors",
    "ArtifactError": "graspprim.models.errors",
    "DatasetColumnsError": "graspprim.models.errors",
    "GROUP_FEATURES": "graspprim.models.features",
    "CurrentGroup": "graspprim.models.features",
    "design_matrix": "graspprim.models.features",
    "feature_names": "graspprim.models.features",
    "n_current_features": "graspprim.models.features",
    "MODEL_NAMES": "graspprim.models.registry",
    "make_estimator": "graspprim.models.registry",
    "TemporalClassifier": "graspprim.models.temporal",
    "save_artifact": "graspprim.models.artifacts",
    "load_artifact": "graspprim.models.artifacts",
    "CompiledTree": "graspprim.models.compiled",
    "make_primitive_estimator": "graspprim.models.primitive",
    "compare_with_rule": "graspprim.models.primitive",
}

__all__, __getattr__, __dir__ = lazy_exports("graspprim.models", _EXPORTS)
