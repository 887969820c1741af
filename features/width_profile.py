"""Slicing an object cloud from the top down into width profiles (paper 004, Sec. IV-A, Fig. 3).

For a closing direction (a horizontal object axis k) the object is cut into horizontal slices; the width at
a slice is, as in the paper's single-view setting, *twice the distance from the box centre to the farthest
seen surface point along the closing axis*: ``width = 2 max |p_k|`` over the slice's points. With a single
view of a symmetric object this equals the full width; for an asymmetric one it over-estimates (the paper
notes the same limitation).

Two resolutions are computed in one pass over the points sorted by height:

* *candidate slices* every w/2 from the top (w = fingertip thickness): the grasp positions, each slice
  w/2 high, its width is the width of that candidate;
* *fine bins* (default w/10, nested in the slices, at least ``min_profile_bins`` of them) feeding the
  Fourier and quadratic fits, which need more samples than a short object has candidate slices. Empty fine
  bins are filled by linear interpolation (their ``counts`` are 0).

Everything is vectorised (one ``argsort`` per closing axis groups the points by bin and orders each bin);
a per-slice Python loop is kept only in ``bench/features_speed.py`` as the baseline. With noise the plain
maximum over-estimates by about 2 x 3 sigma, so by default the largest ``trim`` = 1 % of each bin's values
are ignored (a robust maximum; exact on clean faces perpendicular to the closing axis, and at most 1 % of
the width short on faces seen only along it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CLOSING_AXES = (0, 1)


@dataclass(frozen=True)
class WidthProfiles:
    """Width profiles of one object along each horizontal closing axis.

    Heights ``z`` are object-frame heights (m) along the object z (up) axis; index 0 is the top.

    Attributes:
        z_top: top of the box (m).
        z_bottom: bottom of the box (m).
        z_fine: centres of the fine bins, shape (B,), decreasing.
        widths_fine: fine-bin widths, shape (2, B) (m), row k for closing along object axis k.
        counts_fine: points per fine bin, shape (B,).
        z_candidates: centres of the candidate slices, shape (C,), decreasing.
        widths_candidates: candidate widths, shape (2, C) (m).
        counts_candidates: points per candidate slice, shape (C,).
    """

    z_top: float
    z_bottom: float
    z_fine: np.ndarray
    widths_fine: np.ndarray
    counts_fine: np.ndarray
    z_candidates: np.ndarray
    widths_candidates: np.ndarray
    counts_candidates: np.ndarray

    @property
    def length(self) -> float:
        """Extent of the profile along the slicing axis (m)."""
        return self.z_top - self.z_bottom


def _trimmed_max_per_bin(values: np.ndarray, bins: np.ndarray, n_bins: int, trim: float) -> np.ndarray:
    """Per-bin robust maximum of ``values`` (N,) >= 0: the largest after dropping ``round(trim * count)``.

    Args:
        values: non-negative values, shape (N,).
        bins: bin index of each value in ``0..n_bins-1``, shape (N,).
        n_bins: number of bins.
        trim: fraction of each bin's largest values treated as outliers (0 = plain maximum).

    Returns:
        Shape (n_bins,), NaN for empty bins.
    """
    counts = np.bincount(bins, minlength=n_bins)
    top = float(values.max()) if values.size else 0.0
    # One sort groups the bins and orders each bin's values (values scaled into [0, 0.5) of a bin step).
    order = np.argsort(bins + values * (0.5 / (top + 1e-300)), kind="stable")
    ends = np.cumsum(counts)
    out = np.full(n_bins, np.nan)
    filled = counts > 0
    rank = ends[filled] - 1 - np.round(trim * counts[filled]).astype(np.int64)
    out[filled] = values[order[rank]]
    return out


def _fill_empty(z: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Linearly interpolate NaN entries of ``values`` (B,) over ``z`` (B,) decreasing; all-NaN becomes 0."""
    out = values.copy()
    valid = np.isfinite(out)
    if not valid.any():
        return np.zeros_like(out)
    if not valid.all():
        out[~valid] = np.interp(-z[~valid], -z[valid], out[valid])
    return out


def width_profiles(
    points_object: np.ndarray,
    extents: np.ndarray,
    slice_interval: float,
    fine_step: float,
    min_fine_bins: int = 24,
    trim: float = 0.0,
) -> WidthProfiles:
    """Slice an object-frame cloud into width profiles along both horizontal axes.

    The fine bins nest in the candidate slices (j fine bins per slice, j = round(slice_interval /
    fine_step), raised until there are ``min_fine_bins``); a candidate's width is the largest of its fine
    bins' widths.

    Args:
        points_object: shape (N, 3), object frame centred on the box (m), z up.
        extents: box extents, shape (3,) (m); the box spans z in [-extents[2]/2, extents[2]/2].
        slice_interval: spacing and height of the candidate slices, w/2 (m).
        fine_step: nominal fine-bin height (m).
        min_fine_bins: minimum number of fine bins.
        trim: per fine bin, this fraction of the largest |coordinates| is ignored (robust maximum).

    Returns:
        The profiles.
    """
    z_top, z_bottom = 0.5 * float(extents[2]), -0.5 * float(extents[2])
    length = max(z_top - z_bottom, 1e-9)
    n_cand = max(1, int(np.floor(length / slice_interval + 0.5)))
    per_slice = max(1, int(round(slice_interval / fine_step)))
    per_slice = max(per_slice, int(np.ceil(min_fine_bins * slice_interval / length - 1e-9)))
    step_fine = slice_interval / per_slice
    n_fine = max(int(np.floor(length / step_fine + 0.5)), 1)  # a remainder under half a bin joins the last

    depth = z_top - points_object[:, 2]  # distance below the top, >= 0
    fine_bins = np.clip((depth / step_fine).astype(np.int64), 0, n_fine - 1)
    cand_of_fine = np.minimum(np.arange(n_fine) // per_slice, n_cand - 1)
    fine_counts = np.bincount(fine_bins, minlength=n_fine)
    cand_counts = np.bincount(cand_of_fine, weights=fine_counts, minlength=n_cand).astype(np.int64)
    z_fine = z_top - (np.arange(n_fine) + 0.5) * step_fine
    z_fine[-1] = 0.5 * (z_top - (n_fine - 1) * step_fine + z_bottom)  # the last bin may be partial
    z_cand = z_top - (np.arange(n_cand) + 0.5) * slice_interval
    z_cand[-1] = max(z_cand[-1], z_bottom)

    widths_fine = np.empty((2, n_fine))
    widths_cand = np.empty((2, n_cand))
    for k in CLOSING_AXES:
        fine_max = 2.0 * _trimmed_max_per_bin(np.abs(points_object[:, k]), fine_bins, n_fine, trim)
        cand = np.full(n_cand, -np.inf)
        np.maximum.at(cand, cand_of_fine, np.nan_to_num(fine_max, nan=-np.inf))
        widths_fine[k] = _fill_empty(z_fine, fine_max)
        empty = ~np.isfinite(cand)  # an empty candidate slice takes the fine profile's value at its height
        cand[empty] = np.interp(-z_cand[empty], -z_fine, widths_fine[k])
        widths_cand[k] = cand
    return WidthProfiles(
        z_top=z_top,
        z_bottom=z_bottom,
        z_fine=z_fine,
        widths_fine=widths_fine,
        counts_fine=fine_counts,
        z_candidates=z_cand,
        widths_candidates=widths_cand,
        counts_candidates=cand_counts,
    )
