"""Reading contacts and ground truth out of a grasp scene's MjData, vectorised.

The sensor models (suction coverage) and the privileged ground truth (squeeze force, object
position, cup deform rate, slip relative to the fingertips) all come from here.
"""

from __future__ import annotations

import mujoco
import numpy as np

from graspprim.sim_collect.hand_config import PAD_NAMES
from graspprim.sim_collect.scene import CUP_FLEX, OBJECT_BODY
from graspprim.sim_collect.sensors import SensorConfig, pad_coverage


class ContactProbe:
    """Precomputed id tables for one compiled grasp scene.

    Args:
        model: the compiled scene (see :func:`graspprim.sim_collect.scene.scene_xml`).
        data: its MjData.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        hand_root = model.body("hand_base").id
        self.hand_geom = model.body_rootid[model.geom_bodyid] == hand_root
        self.pad_geom_ids = np.array([model.geom(f"{p}_pad").id for p in PAD_NAMES])
        self.pad_of_geom = np.full(model.ngeom, -1)
        self.pad_of_geom[self.pad_geom_ids] = np.arange(len(PAD_NAMES))
        # Inner face of a left pad is +x of its link frame, of a right pad -x.
        self.pad_sign = np.array([1.0 if p.startswith("left") else -1.0 for p in PAD_NAMES])
        self.tip_body_ids = np.array([model.body("left_tip").id, model.body("right_tip").id])
        self.hand_body_id = model.body("hand").id
        self.soft = model.nflex > 0
        if self.soft:
            self.flex_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, CUP_FLEX)
            adr, num = model.flex_vertadr[self.flex_id], model.flex_vertnum[self.flex_id]
            self.vert_slice = slice(adr, adr + num)
            self.object_geom = np.zeros(model.ngeom, dtype=bool)
            self.rim_vert_ids = self._rim_vertices()
        else:
            self.object_body_id = model.body(OBJECT_BODY).id
            self.object_geom = model.geom_bodyid == self.object_body_id

    def _rim_vertices(self) -> np.ndarray:
        """Indices of the cup's top ring (highest z, on the outer radius) in the rest pose."""
        mujoco.mj_forward(self.model, self.data)
        verts = self.data.flexvert_xpos[self.vert_slice]
        z = verts[:, 2]
        top = z > z.max() - 1e-5
        r = np.linalg.norm(verts[:, :2] - verts[top, :2].mean(axis=0), axis=1)
        return np.flatnonzero(top & (r > r[top].max() - 1e-4))

    # -- contacts ------------------------------------------------------------------------------
    def _hand_object_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Indices of hand-object contacts, and the hand-side geom and object-side flag per contact."""
        d = self.data
        n = d.ncon
        if n == 0:
            empty = np.zeros(0, dtype=int)
            return empty, empty, empty
        con = d.contact
        g1, g2 = con.geom1, con.geom2
        if self.soft:
            f1, f2 = con.flex[:, 0], con.flex[:, 1]
            obj1, obj2 = f1 == self.flex_id, f2 == self.flex_id
        else:
            obj1 = (g1 >= 0) & self.object_geom[np.maximum(g1, 0)]
            obj2 = (g2 >= 0) & self.object_geom[np.maximum(g2, 0)]
        hand1 = (g1 >= 0) & self.hand_geom[np.maximum(g1, 0)]
        hand2 = (g2 >= 0) & self.hand_geom[np.maximum(g2, 0)]
        sel = (hand1 & obj2) | (hand2 & obj1)
        idx = np.flatnonzero(sel & (con.efc_address >= 0))
        hand_geom = np.where(hand1[idx], g1[idx], g2[idx])
        return idx, hand_geom, con.efc_address[idx]

    def squeeze_force(self) -> float:
        """Half the summed normal force of all hand-object contacts (N): the pinch force of a
        symmetric two-finger grasp."""
        idx, _, efc = self._hand_object_contacts()
        if idx.size == 0:
            return 0.0
        return 0.5 * float(np.abs(self.data.efc_force[efc]).sum())

    def covered_pads(self, cfg: SensorConfig) -> np.ndarray:
        """(8,) bool: cups sealed by the object, from the pads' contacts (see :func:`pad_coverage`)."""
        idx, hand_geom, _ = self._hand_object_contacts()
        pad = self.pad_of_geom[hand_geom]
        keep = pad >= 0
        d = self.data
        pad_xmat = d.geom_xmat[self.pad_geom_ids].reshape(-1, 3, 3)
        pad_normal = pad_xmat[:, :, 0] * self.pad_sign[:, None]
        con = d.contact
        return pad_coverage(con.pos[idx[keep]], con.frame[idx[keep], :3], pad[keep],
                            d.geom_xpos[self.pad_geom_ids], pad_normal, cfg)

    # -- ground truth --------------------------------------------------------------------------
    def object_position(self) -> np.ndarray:
        """Object centre in the world frame (m), shape (3,); the vertex mean for a soft cup."""
        if self.soft:
            return self.data.flexvert_xpos[self.vert_slice].mean(axis=0)
        return self.data.xpos[self.object_body_id].copy()

    def object_in_fingertip_frame(self) -> np.ndarray:
        """Object centre relative to the fingertips' midpoint, in the hand frame (m), shape (3,).

        Slip is measured against this, not the wrist, because the soft fingers sag under load.
        """
        d = self.data
        mid = d.xpos[self.tip_body_ids].mean(axis=0)
        rot = d.xmat[self.hand_body_id].reshape(3, 3)
        return rot.T @ (self.object_position() - mid)

    def deform_rate(self) -> float:
        """Long over short axis of the cup's rim (>= 1), from the rim vertices' covariance.

        The square root of the ratio of the two largest eigenvalues of the rim ring's 3-D
        covariance: 1.0 for a circle, robust to a tilted cup (ENVIRONMENT.md prefers it to a
        max/min caliper). Rigid objects return 1.0.
        """
        if not self.soft:
            return 1.0
        rim = self.data.flexvert_xpos[self.vert_slice][self.rim_vert_ids]
        ev = np.linalg.eigvalsh(np.cov((rim - rim.mean(axis=0)).T))
        return float(np.sqrt(ev[2] / max(ev[1], 1e-12)))
