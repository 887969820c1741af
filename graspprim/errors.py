"""Root exception of the package; every subpackage derives its own errors from it."""


class GraspPrimError(Exception):
    """Base class of every error graspprim raises on purpose."""
