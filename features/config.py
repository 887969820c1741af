"""Configuration of the grasp-selection pipeline: segmentation, slicing, descriptors and ranking.

Defaults and why (see also ``features/README.md``):

* ``alpha, beta, gamma = 0.3, 0.2, 0.5``: the paper gives no values. h (distance to the centre) is weighted
  most because the paper's stated goal for it is the torque about the grasp (a grasp far from the centre of
  gravity drops the object); s matters for the suction cups; c, a quadratic over the finger length, is the
  coarsest shape cue and gets the smallest weight.
* ``harmonics = 5``: the paper's "five-level Fourier series".
* ``smoothness_threshold = 25.0``: t in s = 1 - m/t, with m the largest |f''| of the fitted series in
  normalised units (position / profile length, width / largest width), 10 % of the length left out at each
  end. In these units every semicircular profile (sphere, ellipsoid, lying pen across its axis) gives the
  same m of about 18; a box or standing cylinder stays below 1 (below ~5 with Kinect-like noise); the
  5-harmonic fit of a 3- or 4-step ladder reaches 35-60. t = 25 puts round objects at s of about 0.3 and
  ladders below 0, as the paper's t separates its box (m = 0.11) and ladder (m = 1.35).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from graspprim.features.errors import SelectionConfigError
from graspprim.features.primitive_rule import PrimitiveRule
from graspprim.sim_collect.hand.config import HandConfig

MIN_POINTS = 50


@dataclass(frozen=True)
class SegmentationConfig:
    """Supporting-plane removal and object clustering.

    Attributes:
        plane_distance: RANSAC inlier distance to the plane (m).
        plane_iterations: RANSAC hypotheses.
        plane_sample: points subsampled to score the hypotheses (the refit uses all inliers).
        max_plane_tilt_deg: a supporting plane's normal must be within this angle of ``up_world``.
        min_plane_fraction: a supporting plane holds at least this fraction of the cloud.
        min_beyond_fraction: at least this fraction of the plane's inliers must lie outside the object's
            footprint (so an object's own flat face is never taken for the table).
        keep_above: points closer than this to a removed plane (or below it) are dropped (m).
        cluster_voxel: voxel edge of the connected-component clustering (m).
        seed: seed of the RANSAC sampling (the result is deterministic for a given cloud).
    """

    plane_distance: float = 0.003
    plane_iterations: int = 200
    plane_sample: int = 2000
    max_plane_tilt_deg: float = 45.0
    min_plane_fraction: float = 0.05
    min_beyond_fraction: float = 0.1
    keep_above: float = 0.005
    cluster_voxel: float = 0.006
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("plane_distance", "keep_above", "cluster_voxel"):
            if not getattr(self, name) > 0:
                raise SelectionConfigError(f"SegmentationConfig.{name} must be > 0 (m), got {getattr(self, name)!r}")
        if self.plane_iterations < 1 or self.plane_sample < 3:
            raise SelectionConfigError(
                f"SegmentationConfig needs plane_iterations >= 1 and plane_sample >= 3, got "
                f"{self.plane_iterations!r} and {self.plane_sample!r}"
            )
        if not 0 < self.max_plane_tilt_deg < 90:
            raise SelectionConfigError(
                f"SegmentationConfig.max_plane_tilt_deg must be in (0, 90), got {self.max_plane_tilt_deg!r}"
            )
        for name in ("min_plane_fraction", "min_beyond_fraction"):
            if not 0 <= getattr(self, name) < 1:
                raise SelectionConfigError(f"SegmentationConfig.{name} must be in [0, 1), got {getattr(self, name)!r}")


@dataclass(frozen=True)
class SelectionConfig:
    """All parameters of :func:`graspprim.features.selection.select_grasps`.

    Attributes:
        alpha: weight of smoothness s in the score w = alpha s + beta c + gamma h.
        beta: weight of curvature c.
        gamma: weight of relative position h.
        harmonics: number of harmonics of the Fourier fit of the width profile.
        smoothness_threshold: t in s = 1 - m/t (dimensionless, see the module docstring).
        smoothness_margin: fraction of the profile length left out at each end when taking m.
        profile_step: height of the fine bins the Fourier and quadratic fits use (m); ``None`` = w / 10.
        min_profile_bins: the fine profile has at least this many bins (short objects get finer bins).
        width_trim: fraction of each fine bin's farthest points ignored when taking its width (robust
            maximum against depth noise; 0 = the plain maximum).
        flat_tolerance: a quadratic whose range over the finger interval is below this is "no extremum"
            (not bending) (m).
        not_bending_curvature: c assigned to the "no extremum" case; ``None`` applies Eq. 3 with m the
            constant width (the paper leaves this case's c undefined).
        open_clearance: candidates wider than ``d - open_clearance`` are dropped (the hand cannot open
            around them) (m).
        up_world: world "up"; the hand approaches along -up unless a supporting plane gives a better up.
        hand: the hand; w, l and d are read from it.
        rule: the primitive rule; ``None`` derives it from ``hand``.
        segmentation: plane removal and clustering parameters.
        min_points: fewer points than this (input or object cluster) is an error.
    """

    alpha: float = 0.3
    beta: float = 0.2
    gamma: float = 0.5
    harmonics: int = 5
    smoothness_threshold: float = 25.0
    smoothness_margin: float = 0.1
    profile_step: float | None = None
    min_profile_bins: int = 24
    width_trim: float = 0.01
    flat_tolerance: float = 0.002
    not_bending_curvature: float | None = None
    open_clearance: float = 0.005
    up_world: tuple[float, float, float] = (0.0, 0.0, 1.0)
    hand: HandConfig = field(default_factory=HandConfig)
    rule: PrimitiveRule | None = None
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    min_points: int = MIN_POINTS

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) < 0:
                raise SelectionConfigError(
                    f"SelectionConfig.{name} must be finite and >= 0, got {getattr(self, name)!r}"
                )
        if self.alpha + self.beta + self.gamma <= 0:
            raise SelectionConfigError("SelectionConfig: alpha + beta + gamma must be > 0")
        if not 1 <= self.harmonics <= 20:
            raise SelectionConfigError(f"SelectionConfig.harmonics must be in 1..20, got {self.harmonics!r}")
        if not self.smoothness_threshold > 0:
            raise SelectionConfigError(
                f"SelectionConfig.smoothness_threshold must be > 0, got {self.smoothness_threshold!r}"
            )
        if not 0 <= self.smoothness_margin < 0.5:
            raise SelectionConfigError(
                f"SelectionConfig.smoothness_margin must be in [0, 0.5), got {self.smoothness_margin!r}"
            )
        if not 0 <= self.width_trim < 0.5:
            raise SelectionConfigError(f"SelectionConfig.width_trim must be in [0, 0.5), got {self.width_trim!r}")
        if self.profile_step is not None and not self.profile_step > 0:
            raise SelectionConfigError(f"SelectionConfig.profile_step must be > 0 (m), got {self.profile_step!r}")
        if self.min_profile_bins < 2 * self.harmonics + 2:
            raise SelectionConfigError(
                f"SelectionConfig.min_profile_bins must be >= 2 * harmonics + 2 = {2 * self.harmonics + 2}, "
                f"got {self.min_profile_bins!r}"
            )
        if self.flat_tolerance < 0 or self.open_clearance < 0:
            raise SelectionConfigError("SelectionConfig.flat_tolerance and open_clearance must be >= 0 (m)")
        up = np.asarray(self.up_world, dtype=float)
        if up.shape != (3,) or not np.all(np.isfinite(up)) or np.linalg.norm(up) < 1e-9:
            raise SelectionConfigError(f"SelectionConfig.up_world must be a non-zero 3-vector, got {self.up_world!r}")
        if self.min_points < 4:
            raise SelectionConfigError(f"SelectionConfig.min_points must be >= 4, got {self.min_points!r}")

    @property
    def primitive_rule(self) -> PrimitiveRule:
        """The rule in use: ``rule`` if given, else derived from ``hand``."""
        return self.rule if self.rule is not None else PrimitiveRule.from_hand(self.hand)

    @property
    def slice_interval(self) -> float:
        """Spacing of the candidate heights, w / 2 (m)."""
        return self.hand.fingertip_thickness / 2

    @property
    def fine_step(self) -> float:
        """Nominal height of the fine profile bins (m)."""
        return self.profile_step if self.profile_step is not None else self.hand.fingertip_thickness / 10
