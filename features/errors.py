"""Errors of the point-cloud grasp-selection package; all derive from :class:`FeaturesError`."""

from graspprim.errors import GraspPrimError


class FeaturesError(GraspPrimError):
    """Root of the errors raised by ``graspprim.features``."""


class CloudError(FeaturesError):
    """A point cloud is unusable: wrong shape, empty, non-finite values, too few points, unreadable file."""


class SegmentationError(FeaturesError):
    """No object cluster could be separated from the cloud (e.g. only a plane, or too few points left)."""


class SelectionConfigError(FeaturesError):
    """A configuration value of the selection pipeline is out of its allowed range."""
