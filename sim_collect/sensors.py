"""Sensor models of the soft hand, from the paper's hardware (paper 004 Sec. II and V).

* Tactile switches (OMRON B3F-4005): T_i = 1 when the pad's touch force passes the switch's
  operating force, drawn once per hand instance from the spec 2.55 +- 0.69 N (uniform over the
  tolerance band, seeded).
* Suction cups: each cup's vacuum follows a first-order lag toward the supply vacuum while the
  pad is covered by the object and leaks back toward 0 kPa when it is not. The paper says the
  pressure "changes slowly" and reaches -40 kPa "rapidly" once covered; we take tau_cover = 80 ms
  and tau_leak = 150 ms (randomised per execution). P_i = 1 once the vacuum passes 40 kPa.
  "Covered" is decided from the pad's contacts with the object (see :func:`pad_coverage`), never
  from a label. The adhesion (suction) force follows the vacuum level.
* Motor angle A (deg) and its bin floor(A / 5) in 0..35 live in :mod:`hand_config`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.hand_config import N_PADS


@dataclass(frozen=True)
class SensorConfig:
    """Parameters of the tactile and suction models.

    Attributes:
        switch_force_mean_n: nominal operating force of a tactile switch (N).
        switch_force_tol_n: half-width of the operating-force tolerance band (N).
        vacuum_supply_kpa: vacuum a sealed cup settles at (kPa below ambient).
        vacuum_threshold_kpa: P_i = 1 once the vacuum passes this (kPa).
        tau_cover_s: time constant of evacuation while covered (s).
        tau_leak_s: time constant of the leak back to ambient when uncovered (s).
        cover_cos_min: a contact seals the cup only if its normal is within acos(this) of the pad's.
        cup_radius: radius around the pad centre the contacts' centroid must fall in (m).
    """

    switch_force_mean_n: float = 2.55
    switch_force_tol_n: float = 0.69
    vacuum_supply_kpa: float = 60.0
    vacuum_threshold_kpa: float = 40.0
    tau_cover_s: float = 0.08
    tau_leak_s: float = 0.15
    cover_cos_min: float = math.cos(math.radians(25.0))
    cup_radius: float = 0.008

    def __post_init__(self) -> None:
        if not 0 < self.switch_force_tol_n < self.switch_force_mean_n:
            raise ConfigError("SensorConfig.switch_force_tol_n must be in (0, switch_force_mean_n)")
        if not 0 < self.vacuum_threshold_kpa < self.vacuum_supply_kpa:
            raise ConfigError("SensorConfig.vacuum_threshold_kpa must be in (0, vacuum_supply_kpa)")
        if min(self.tau_cover_s, self.tau_leak_s, self.cup_radius) <= 0:
            raise ConfigError("SensorConfig time constants and cup_radius must be > 0")


def draw_switch_thresholds(cfg: SensorConfig, rng: np.random.Generator) -> np.ndarray:
    """Operating forces of the 8 switches of one hand instance, shape (8,), N."""
    lo = cfg.switch_force_mean_n - cfg.switch_force_tol_n
    hi = cfg.switch_force_mean_n + cfg.switch_force_tol_n
    return rng.uniform(lo, hi, size=N_PADS)


class SuctionCups:
    """The vacuum state of the 8 cups, advanced once per control frame.

    Args:
        cfg: sensor parameters.
        tau_scale: per-execution multiplier of both time constants (suction lag randomisation).
    """

    def __init__(self, cfg: SensorConfig, tau_scale: float = 1.0) -> None:
        self.cfg = cfg
        self.tau_cover_s = cfg.tau_cover_s * tau_scale
        self.tau_leak_s = cfg.tau_leak_s * tau_scale
        self.vacuum_kpa = np.zeros(N_PADS)

    def update(self, covered: np.ndarray, dt: float, enabled: bool = True) -> None:
        """Advance the exact first-order lag by ``dt`` seconds given which cups are covered (8,)."""
        target = np.where(covered & enabled, self.cfg.vacuum_supply_kpa, 0.0)
        tau = np.where(covered & enabled, self.tau_cover_s, self.tau_leak_s)
        self.vacuum_kpa += (target - self.vacuum_kpa) * (1.0 - np.exp(-dt / tau))

    def bits(self) -> np.ndarray:
        """P: 1 where the vacuum has passed the threshold, shape (8,), uint8."""
        return (self.vacuum_kpa >= self.cfg.vacuum_threshold_kpa).astype(np.uint8)

    def suction_level(self) -> np.ndarray:
        """Adhesion control in 0..1, proportional to the vacuum, shape (8,)."""
        return np.clip(self.vacuum_kpa / self.cfg.vacuum_supply_kpa, 0.0, 1.0)


def pad_coverage(
    contact_pos_world: np.ndarray,
    contact_normal_world: np.ndarray,
    contact_pad: np.ndarray,
    pad_center_world: np.ndarray,
    pad_normal_world: np.ndarray,
    cfg: SensorConfig,
) -> np.ndarray:
    """Which cups the object seals, from the pads' contacts with it.

    A cup is covered when the pad has contacts with the object whose normals are aligned with the
    pad's normal and whose centroid lies within ``cup_radius`` of the pad centre in the pad plane
    (a surface that spans the cup, not an edge grazing the pad).

    Args:
        contact_pos_world: (k, 3) positions of pad-object contacts (m).
        contact_normal_world: (k, 3) contact normals.
        contact_pad: (k,) pad index 0..7 of each contact.
        pad_center_world: (8, 3) pad centres (m).
        pad_normal_world: (8, 3) inward unit normals of the pads.
        cfg: sensor parameters.

    Returns:
        (8,) bool.
    """
    covered = np.zeros(N_PADS, dtype=bool)
    if contact_pad.size == 0:
        return covered
    align = np.abs(np.einsum("ij,ij->i", contact_normal_world, pad_normal_world[contact_pad]))
    ok = align >= cfg.cover_cos_min
    if not ok.any():
        return covered
    pads = contact_pad[ok]
    counts = np.bincount(pads, minlength=N_PADS)
    sums = np.zeros((N_PADS, 3))
    np.add.at(sums, pads, contact_pos_world[ok])
    has = counts > 0
    centroid = sums[has] / counts[has, None]
    offset = centroid - pad_center_world[has]
    normal = pad_normal_world[has]
    in_plane = offset - np.einsum("ij,ij->i", offset, normal)[:, None] * normal
    covered[has] = np.linalg.norm(in_plane, axis=1) <= cfg.cup_radius
    return covered
