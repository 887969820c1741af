"""Grasp descriptors of paper 004 (Sec. IV-B): smoothness s, curvature c, relative position h.

* **Smoothness** (Eq. 1-2). The width profile is fitted by least squares with a Fourier series
  ``f(x) = a0 + sum_k a_k cos(k w x) + b_k sin(k w x)`` (``harmonics`` terms, 5 by default). Position and
  width are normalised (x = depth below the top / profile length in [0, 1], width / largest width) so that
  the threshold is scale-free; the fundamental is fixed at ``w = pi`` (half a period over the object, so
  the series need not close on itself; the paper fits w as well, which makes the fit non-linear). m is the
  largest |f''| on a dense grid along the profile, leaving out a ``margin`` (10 % of the length) at each
  end, where an unconstrained least-squares series swings freely (boundary effect, not surface shape) and
  where no grasp is centred anyway; ``s = 1 - m / t``.
* **Curvature** (Eq. 3). For each candidate the widths inside the finger interval (from the fingertip
  height up by the finger length l, clipped to the object) are fitted by a quadratic. The extrema of the
  quadratic on that interval, read from the top down, give the paper's five cases
  (``max-min-max``, ``min-max-min``, ``max-min``, ``min-max``, ``none``); for the first four,
  ``c = 1 - 4 (m / d - 0.5)^2`` with m the largest width of the quadratic on the interval and d the hand's
  open distance; ``none`` (range below ``flat_tolerance``) is "not bending". The paper leaves c undefined
  for it; by default the same formula is applied with m the (constant) width, so that a constant-width
  object is still preferred at about d/2 and penalised near d; ``not_bending`` overrides it with a fixed
  value (e.g. 0).
* **Relative position** (Eq. 4). ``h = 1 - |Z - Z_center| / (Z_max - Z_center)``: 1 at the box centre, 0 at
  its top and bottom. The paper writes no absolute value, which would rank positions below the centre
  above it (h up to 2 at the bottom); we read the intent "as close as possible to the centre" literally.
"""

from __future__ import annotations

import numpy as np

CURVATURE_CASES = ("max-min-max", "min-max-min", "max-min", "min-max", "none")
FOURIER_OMEGA = np.pi
_GRID = np.linspace(0.0, 1.0, 201)


def fourier_design(x: np.ndarray, harmonics: int, omega: float = FOURIER_OMEGA) -> np.ndarray:
    """Design matrix [1, cos(k w x), sin(k w x)] of the Fourier series, shape (len(x), 1 + 2 harmonics)."""
    k = np.arange(1, harmonics + 1)
    phase = np.outer(x, k) * omega
    return np.hstack([np.ones((x.shape[0], 1)), np.cos(phase), np.sin(phase)])


def fit_fourier_series(x: np.ndarray, y: np.ndarray, harmonics: int, omega: float = FOURIER_OMEGA) -> np.ndarray:
    """Least-squares Fourier coefficients (a0, a1..aH, b1..bH) of y(x), shape (1 + 2 harmonics,).

    Args:
        x: positions, shape (B,) (normalised to [0, 1]).
        y: values, shape (B,).
        harmonics: H.
        omega: fundamental angular frequency (rad per unit x).
    """
    coeffs, *_ = np.linalg.lstsq(fourier_design(x, harmonics, omega), y, rcond=None)
    return coeffs


def eval_fourier_series(
    coeffs: np.ndarray, x: np.ndarray, derivative: int = 0, omega: float = FOURIER_OMEGA
) -> np.ndarray:
    """Evaluate a fitted series (``derivative`` = 0 or 2) at positions ``x`` (B,), shape (B,)."""
    harmonics = (coeffs.shape[0] - 1) // 2
    k = np.arange(1, harmonics + 1)
    phase = np.outer(x, k) * omega
    a, b = coeffs[1 : harmonics + 1], coeffs[harmonics + 1 :]
    if derivative == 0:
        return coeffs[0] + np.cos(phase) @ a + np.sin(phase) @ b
    if derivative == 2:
        scale = -((k * omega) ** 2)
        return np.cos(phase) @ (scale * a) + np.sin(phase) @ (scale * b)
    raise ValueError(f"derivative must be 0 or 2, got {derivative!r}")


def normalised_profile(z: np.ndarray, widths: np.ndarray, z_top: float, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions (depth below the top / length, in [0, 1]) and widths / max width, shapes (B,) and (B,)."""
    x = (z_top - z) / max(length, 1e-12)
    scale = float(np.max(widths))
    return x, widths / scale if scale > 0 else np.zeros_like(widths)


def smoothness(
    z: np.ndarray,
    widths: np.ndarray,
    z_top: float,
    length: float,
    harmonics: int,
    threshold: float,
    margin: float = 0.1,
) -> tuple[float, float, np.ndarray]:
    """Smoothness s = 1 - m / t of one width profile (Eq. 2).

    Args:
        z: fine-bin heights, shape (B,) (m).
        widths: widths, shape (B,) (m).
        z_top: top of the profile (m).
        length: profile length (m).
        harmonics: Fourier harmonics.
        threshold: t (dimensionless, normalised units).
        margin: fraction of the length left out at each end when looking for m.

    Returns:
        ``(s, m, coeffs)``: the smoothness, the largest |f''| (normalised units) and the series coefficients
        in normalised units (evaluate with :func:`eval_fourier_series` at x = (z_top - z) / length, then
        multiply by ``max(widths)`` for metres).
    """
    x, y = normalised_profile(z, widths, z_top, length)
    coeffs = fit_fourier_series(x, y, harmonics)
    grid = _GRID[(_GRID >= margin - 1e-12) & (_GRID <= 1 - margin + 1e-12)]
    m = float(np.max(np.abs(eval_fourier_series(coeffs, grid, derivative=2))))
    return 1.0 - m / threshold, m, coeffs


def quadratic_curvature(
    z_fine: np.ndarray,
    widths_fine: np.ndarray,
    z_low: np.ndarray,
    z_high: np.ndarray,
    open_distance: float,
    flat_tolerance: float,
    not_bending: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Curvature c (Eq. 3) of the widths inside each candidate's finger interval, vectorised over candidates.

    Args:
        z_fine: fine-bin heights, shape (B,) (m).
        widths_fine: widths, shape (B,) (m).
        z_low: bottom of each candidate's finger interval (the fingertip height), shape (C,) (m).
        z_high: top of each interval (min of fingertip + l and the object top), shape (C,) (m).
        open_distance: d, fingertip distance of the fully open hand (m).
        flat_tolerance: a quadratic varying less than this over the interval has no extremum (m).
        not_bending: c for the "none" case; ``None`` applies Eq. 3 to it as well.

    Returns:
        ``(c, case_index, m)``: shapes (C,), (C,) int (index into :data:`CURVATURE_CASES`), (C,) (m).
    """
    half = 0.5 * (z_fine[0] - z_fine[1]) if z_fine.shape[0] > 1 else 0.0
    inside = (z_fine[None, :] >= z_low[:, None] - half) & (z_fine[None, :] <= z_high[:, None] + half)
    centre = 0.5 * (z_low + z_high)
    u = z_fine[None, :] - centre[:, None]  # centred heights, (C, B)
    weights = inside.astype(float)
    powers = np.stack([np.ones_like(u), u, u * u], axis=-1)  # (C, B, 3)
    normal = np.einsum("cb,cbi,cbj->cij", weights, powers, powers) + 1e-12 * np.eye(3)
    rhs = np.einsum("cb,cbi,b->ci", weights, powers, widths_fine)
    p = np.linalg.solve(normal, rhs[..., None])[..., 0]  # (C, 3): p0 + p1 u + p2 u^2
    half_span = 0.5 * (z_high - z_low)
    f_low = p[:, 0] - p[:, 1] * half_span + p[:, 2] * half_span**2
    f_high = p[:, 0] + p[:, 1] * half_span + p[:, 2] * half_span**2
    with np.errstate(divide="ignore", invalid="ignore"):
        u_vertex = np.where(np.abs(p[:, 2]) > 1e-12, -p[:, 1] / (2 * p[:, 2]), np.inf)
    vertex_inside = np.abs(u_vertex) < half_span
    u_safe = np.where(vertex_inside, u_vertex, 0.0)
    f_vertex = np.where(vertex_inside, p[:, 0] + p[:, 1] * u_safe + p[:, 2] * u_safe**2, f_low)
    values = np.stack([f_low, f_high, f_vertex], axis=1)
    m = values.max(axis=1)
    flat = values.max(axis=1) - values.min(axis=1) < flat_tolerance
    case = np.where(
        vertex_inside,
        np.where(p[:, 2] > 0, 0, 1),  # convex: max-min-max, concave: min-max-min
        np.where(f_high > f_low, 2, 3),  # read top down: max then min, or min then max
    )
    case = np.where(flat, 4, case)
    c = 1.0 - 4.0 * (m / open_distance - 0.5) ** 2
    if not_bending is not None:
        c = np.where(flat, not_bending, c)
    return c, case.astype(np.int64), m


def relative_position(z: np.ndarray, z_center: float, z_max: float) -> np.ndarray:
    """h = 1 - |Z - Z_center| / (Z_max - Z_center) (Eq. 4 with |.|), shape like ``z``."""
    span = max(z_max - z_center, 1e-12)
    return 1.0 - np.abs(np.asarray(z) - z_center) / span
