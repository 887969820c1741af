"""Geometric grasp planners of papers 000-003 and the grasp quality indices.

Run a planner by name (the CLI ``graspprim plan`` and the HTTP service do this)::

    from graspprim.planners import get_planner
    grasp = get_planner("stability-ga").run({"a": 0.1, "b": 0.04, "seed": 0})

Analyses that are not grasp planners (soft-finger models, DWA) live in :mod:`.soft_finger` and :mod:`.dwa`;
plotting helpers and the flat-object procedure/kinematics modules are intentionally not re-exported.
"""

from graspprim.planners.errors import PlannerError, PlannerParamsError, UnknownPlannerError
from graspprim.planners.flat_object import FlatObjectParams
from graspprim.planners.floating_visual import FloatingVisualParams
from graspprim.planners.grasp import Grasp
from graspprim.planners.params import PlannerParams
from graspprim.planners.quality import (
    grasp_matrix,
    is_force_closure,
    q1_min_singular_value,
    q2_ellipsoid_volume,
    q3_epsilon,
    quality_indices,
    stability_coefficient,
)
from graspprim.planners.registry import PlannerEntry, get_planner, list_planners, register
from graspprim.planners.stability_ga import StabilityGAParams
from graspprim.planners.three_finger import ThreeFingerParams

__all__ = (
    "FlatObjectParams",
    "FloatingVisualParams",
    "Grasp",
    "PlannerEntry",
    "PlannerError",
    "PlannerParams",
    "PlannerParamsError",
    "StabilityGAParams",
    "ThreeFingerParams",
    "UnknownPlannerError",
    "get_planner",
    "grasp_matrix",
    "is_force_closure",
    "list_planners",
    "q1_min_singular_value",
    "q2_ellipsoid_volume",
    "q3_epsilon",
    "quality_indices",
    "register",
    "stability_coefficient",
)
