"""Sensor models of the soft hand, from the paper's hardware (paper 004 Sec. II and V).

* Tactile switches (OMRON B3F-4005): T_i = 1 when the pad's touch force passes the switch's
  operating force, drawn once per hand instance from the spec 2.55 +- 0.69 N (uniform over the
  tolerance band, seeded).
* Suction cups: each cup's vacuum follows a first-order lag toward the supply vacuum while the
  pad is covered by the object and leaks back toward 0 kPa when it is not. The paper says the
  pressure "changes slowly" and reaches -40 kPa "rapidly" once covered; we take tau_cover = 80 ms
  and tau_leak = 150 ms (randomised per execution). P_i = 1 once the vacuum passes 40 kPa.
  "Covered" means the object's surface spans the cup's rim (:mod:`.suction_seal`, rays from the rim),
  never a label. The suction force follows the vacuum level and acts only between the sealed pad and
  the object.
* Drive servo load L (N·m): :mod:`.motor_load`.
* Motor angle A (deg) and its bin floor(A / 5) in 0..35 live in :mod:`graspprim.sim_collect.hand.config`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from graspprim.sim_collect.errors import ConfigError
from graspprim.sim_collect.hand.config import N_PADS
from graspprim.sim_collect.world.motor_load import MotorLoadConfig
from graspprim.sim_collect.world.suction_seal import SealConfig


@dataclass(frozen=True)
class SensorConfig:
    """Parameters of the tactile, suction and motor-load models.

    Attributes:
        switch_force_mean_n: nominal operating force of a tactile switch (N).
        switch_force_tol_n: half-width of the operating-force tolerance band (N).
        vacuum_supply_kpa: vacuum a sealed cup settles at (kPa below ambient).
        vacuum_threshold_kpa: P_i = 1 once the vacuum passes this (kPa).
        tau_cover_s: time constant of evacuation while covered (s).
        tau_leak_s: time constant of the leak back to ambient when uncovered (s).
        seal: where a cup seals (:class:`~graspprim.sim_collect.world.suction_seal.SealConfig`).
        motor_load: the servo load reading (:class:`~graspprim.sim_collect.world.motor_load.MotorLoadConfig`).
    """

    switch_force_mean_n: float = 2.55
    switch_force_tol_n: float = 0.69
    vacuum_supply_kpa: float = 60.0
    vacuum_threshold_kpa: float = 40.0
    tau_cover_s: float = 0.08
    tau_leak_s: float = 0.15
    seal: SealConfig = field(default_factory=SealConfig)
    motor_load: MotorLoadConfig = field(default_factory=MotorLoadConfig)

    def __post_init__(self) -> None:
        if not 0 < self.switch_force_tol_n < self.switch_force_mean_n:
            raise ConfigError("SensorConfig.switch_force_tol_n must be in (0, switch_force_mean_n)")
        if not 0 < self.vacuum_threshold_kpa < self.vacuum_supply_kpa:
            raise ConfigError("SensorConfig.vacuum_threshold_kpa must be in (0, vacuum_supply_kpa)")
        if min(self.tau_cover_s, self.tau_leak_s) <= 0:
            raise ConfigError("SensorConfig time constants must be > 0")


def draw_switch_thresholds(cfg: SensorConfig, rng: np.random.Generator) -> np.ndarray:
    """Operating forces of the 8 switches of one hand instance, shape (8,), N."""
    lo = cfg.switch_force_mean_n - cfg.switch_force_tol_n
    hi = cfg.switch_force_mean_n + cfg.switch_force_tol_n
    return rng.uniform(lo, hi, size=N_PADS)


class SuctionCups:
    """The vacuum state of the 8 cups, advanced once per control frame.

    The state is 8 plain floats: updating it runs every frame of every execution, and Python arithmetic
    on 8 numbers is several times faster than numpy's per-call overhead.

    Args:
        cfg: sensor parameters.
        tau_scale: per-execution multiplier of both time constants (suction lag randomisation).
    """

    def __init__(self, cfg: SensorConfig, tau_scale: float = 1.0) -> None:
        self.cfg = cfg
        self.tau_cover_s = cfg.tau_cover_s * tau_scale
        self.tau_leak_s = cfg.tau_leak_s * tau_scale
        self._vacuum = [0.0] * N_PADS
        self.idle = True  # no cup covered and every vacuum at ambient: updates change nothing
        self._gain_dt = -1.0
        self._gains = (0.0, 0.0)

    @property
    def vacuum_kpa(self) -> np.ndarray:
        """The 8 cups' vacuum below ambient (kPa), shape (8,) (a copy)."""
        return np.array(self._vacuum)

    def update(self, covered: Sequence[bool], dt: float, enabled: bool = True) -> None:
        """Advance the exact first-order lag by ``dt`` seconds given which cups are covered (8,)."""
        if dt != self._gain_dt:  # the frame period is fixed, so the exp() is computed once
            self._gain_dt = dt
            self._gains = (1.0 - math.exp(-dt / self.tau_cover_s), 1.0 - math.exp(-dt / self.tau_leak_s))
        any_sealed = enabled and any(covered)
        if self.idle and not any_sealed:
            return
        gain_cover, gain_leak = self._gains
        supply = self.cfg.vacuum_supply_kpa
        vac = self._vacuum
        for i in range(N_PADS):
            if any_sealed and covered[i]:
                vac[i] += (supply - vac[i]) * gain_cover
            else:
                vac[i] -= vac[i] * gain_leak
        if not any_sealed and max(vac) < 1e-9:
            self._vacuum = [0.0] * N_PADS
            self.idle = True
        else:
            self.idle = False

    def set_vacuum(self, vacuum_kpa: Sequence[float]) -> None:
        """Set the 8 cups' vacuum (kPa), e.g. when a branch is restored."""
        self._vacuum = [float(v) for v in vacuum_kpa]
        self.idle = not any(self._vacuum)

    def bits(self) -> np.ndarray:
        """P: 1 where the vacuum has passed the threshold, shape (8,), uint8."""
        threshold = self.cfg.vacuum_threshold_kpa
        return np.array([v >= threshold for v in self._vacuum], dtype=np.uint8)

    def suction_level(self) -> list[float]:
        """Suction level in 0..1 (the share of the supply vacuum), 8 values.

        The lag keeps the vacuum between 0 and the supply level, so no clipping is needed.
        """
        scale = 1.0 / self.cfg.vacuum_supply_kpa
        return [v * scale for v in self._vacuum]
