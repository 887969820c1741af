"""Errors of the geometric planners; all derive from :class:`graspprim.errors.GraspPrimError`."""

from __future__ import annotations

from graspprim.errors import GraspPrimError


class PlannerError(GraspPrimError):
    """Root of the errors raised by ``graspprim.planners``."""


class PlannerParamsError(PlannerError):
    """A planner parameter is out of range; the message names the field and the allowed range."""


class UnknownPlannerError(PlannerError):
    """No planner is registered under the requested name; the message lists the available names."""

