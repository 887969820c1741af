"""graspprim: data-driven grasp primitives for a soft suction gripper.

The top-level folders of the repository are the subpackages ``graspprim.<folder>``:
``sim_collect`` (MuJoCo hand, sensors, objects, environment), ``dataset``, ``features``,
``models``, ``planners``, ``service``, ``bench`` and ``tests``.
"""

from graspprim.errors import GraspPrimError

__version__ = "0.1.0"
__all__ = ("GraspPrimError", "__version__")
