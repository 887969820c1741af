"""Errors of the simulation and data-collection package."""

from graspprim.errors import GraspPrimError


class SimCollectError(GraspPrimError):
    """Root of the errors raised by ``graspprim.sim_collect``."""


class CatalogError(SimCollectError):
    """An object catalog is malformed; the message names the object and the field."""


class ConfigError(SimCollectError):
    """A configuration value is out of its allowed range."""


class SimulationError(SimCollectError):
    """MuJoCo reported a warning or an unstable state."""
