"""Where a suction cup seals, and the suction force it then exerts: only between the sealed pad and the object.

A real cup seals only where the object's surface spans its rim: a bellows cup tolerates a little curvature and
unevenness under its lip, not an edge, a pen or a marble smaller than itself. The test (:meth:`SuctionSeals.sealed`)
casts rays from ``n_rim_rays`` points on the cup's rim (radius ``cup_radius`` around the pad centre, in the pad
plane) along the pad normal; the cup seals when every ray meets the *object* (never the table, the stand or the
hand) within ``seal_gap_m`` of the pad face, and the pad's net contact force on the object is pressed on (within
acos(``cover_cos_min``) of the normal), not dragged. ``seal_gap_m`` = 1.5 mm is the lip travel of a small bellows
cup: a can's side (radius 33 mm) sags 1.0 mm under a 16 mm cup and seals, a 10 mm pen leaves the rim in the air.

The suction force (:meth:`SuctionSeals.apply`) is the vacuum level times ``suction_gain`` (N), pulling the object
toward the pad at the seal and the pad toward the object, equal and opposite, through ``qfrc_applied`` — so a cup
pressed on the table pulls nothing, and a tip pad touching the table and the object pulls only the object.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from graspprim.sim_collect.hand.config import PAD_NAMES

__all__ = ["SealConfig", "SuctionSeals"]

_RAY_BEHIND_FACE_M = 0.002  # rays start this far behind the pad face, so a pressed-in surface still registers


@dataclass(frozen=True)
class SealConfig:
    """Geometry of the seal test.

    Attributes:
        cup_radius: radius of the cup's rim (m).
        n_rim_rays: rays cast from the rim.
        seal_gap_m: largest gap between the pad face and the object under any rim point that still seals (m).
        cover_cos_min: the pad's net contact force must lie within acos(this) of its normal.
    """

    cup_radius: float = 0.008
    n_rim_rays: int = 8
    seal_gap_m: float = 0.0015
    cover_cos_min: float = math.cos(math.radians(25.0))


class SuctionSeals:
    """Seal tests and suction forces for one compiled grasp scene.

    Args:
        model, data: the scene.
        pad_geom_ids: the 8 pad geoms (``PAD_NAMES`` order).
        pad_signs: +1 where the pad's inner face is the link's +x, -1 where it is -x.
        object_body_id: the rigid object's body, or ``None`` for a soft cup.
        flex_id: the soft cup's flex, or ``None``.
        cfg: seal geometry.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, pad_geom_ids: Sequence[int],
                 pad_signs: Sequence[float], object_body_id: int | None, flex_id: int | None,
                 cfg: SealConfig | None = None) -> None:
        self.model, self.data = model, data
        self.cfg = cfg or SealConfig()
        self.pad_geoms = [int(g) for g in pad_geom_ids]
        self.pad_signs = [float(s) for s in pad_signs]
        self.pad_bodies = [int(model.geom_bodyid[g]) for g in self.pad_geoms]
        self.object_body_id = object_body_id
        self.flex_id = flex_id
        if flex_id is not None:
            adr, num = model.flex_nodeadr[flex_id], model.flex_nodenum[flex_id]
            self._node_bodies = model.flex_nodebodyid[adr:adr + num].copy()
        angles = np.linspace(0.0, 2.0 * math.pi, self.cfg.n_rim_rays, endpoint=False)
        # (n, 2) rim points in the pad plane
        self._rim_uv = np.stack([np.cos(angles), np.sin(angles)], axis=1) * self.cfg.cup_radius
        self._group0 = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # objects and the table; not the hand
        self._geomid = np.array([-1], dtype=np.int32)
        self._force = np.zeros(3)
        self._torque = np.zeros(3)
        if len(self.pad_geoms) != len(PAD_NAMES):
            raise ValueError(f"expected {len(PAD_NAMES)} pad geoms, got {len(self.pad_geoms)}")

    def pad_frame(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pad ``i``'s face centre (m), inward unit normal and in-plane axes (3, 2), in the world frame."""
        d = self.data
        g = self.pad_geoms[i]
        rot = d.geom_xmat[g].reshape(3, 3)
        normal = self.pad_signs[i] * rot[:, 0]
        face = d.geom_xpos[g] + normal * self.model.geom_size[g, 0]  # the box pad's half thickness
        return face, normal, rot[:, 1:3]

    def _hit_m(self, start: np.ndarray, direction: np.ndarray) -> float:
        """Distance along ``direction`` from ``start`` to the object (inf when the ray meets something else)."""
        m, d = self.model, self.data
        if self.flex_id is not None:
            dist = mujoco.mj_rayFlex(m, d, 0, False, False, True, False, self.flex_id, start, direction)
            return dist if dist >= 0 else math.inf
        dist = mujoco.mj_ray(m, d, start, direction, self._group0, 1, -1, self._geomid)
        if dist < 0 or m.geom_bodyid[self._geomid[0]] != self.object_body_id:
            return math.inf
        return dist

    def sealed(self, i: int, net_force_world: Sequence[float]) -> bool:
        """Whether pad ``i``'s cup seals on the object now, given the pad's net contact force on it (N, (3,))."""
        force = np.asarray(net_force_world, dtype=float)
        face, normal, axes = self.pad_frame(i)
        mag2 = float(force @ force)
        fn = float(force @ normal)
        if mag2 <= 0.0 or fn * fn < self.cfg.cover_cos_min**2 * mag2:
            return False
        reach = _RAY_BEHIND_FACE_M + self.cfg.seal_gap_m
        starts = face - normal * _RAY_BEHIND_FACE_M + self._rim_uv @ axes.T
        return all(self._hit_m(start, normal) <= reach for start in starts)

    def apply(self, levels: Sequence[float], sealed: Sequence[bool], suction_gain_n: float) -> None:
        """Set ``qfrc_applied`` to the suction forces of the sealed cups at vacuum ``levels`` (0..1, 8 values).

        A sealed cup with vacuum pulls the object toward its pad face centre and the pad toward the object with
        ``level * suction_gain_n`` newtons; an unsealed cup (its vacuum leaking away) pulls nothing.
        """
        m, d = self.model, self.data
        d.qfrc_applied[:] = 0.0
        for i, level in enumerate(levels):
            if level <= 0.0 or not sealed[i]:
                continue
            face, normal, _ = self.pad_frame(i)
            target = self._object_body_near(face)
            if target is None:
                continue
            self._force[:] = normal * (-level * suction_gain_n)  # on the object: toward the pad
            mujoco.mj_applyFT(m, d, self._force, self._torque, face, target, d.qfrc_applied)
            self._force *= -1.0
            mujoco.mj_applyFT(m, d, self._force, self._torque, face, self.pad_bodies[i], d.qfrc_applied)

    def _object_body_near(self, point: np.ndarray) -> int | None:
        """The body the suction pulls on: the rigid object, or the soft cup's flex node nearest ``point``."""
        if self.flex_id is None:
            return self.object_body_id
        nodes = self.data.xpos[self._node_bodies]
        return int(self._node_bodies[int(np.argmin(((nodes - point) ** 2).sum(axis=1)))])
