"""graspprim: data-driven grasp primitives for a soft suction gripper.

The top-level folders of the repository are the subpackages ``graspprim.<folder>``:
``sim_collect`` (the MuJoCo hand and world, data collection, closed-loop execution), ``dataset``,
``features``, ``models`` (with ``models.evaluation``), ``planners`` and ``service``; this folder holds the
root exception, the ``graspprim`` command and ``demo``. ``bench/`` and ``tests/`` are not installed.
docs/architecture.md gives the layering: which package may import which.
"""

import os

# MuJoCo picks its OpenGL backend when it is first imported; pictures (grasp --png, executor frames, the visual
# hull) render offscreen on a headless machine only with EGL, so choose it before any submodule imports MuJoCo.
os.environ.setdefault("MUJOCO_GL", "egl")

from graspprim.errors import GraspPrimError  # noqa: E402

__version__ = "0.1.0"
__all__ = ("GraspPrimError", "__version__")
