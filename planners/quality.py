"""Grasp matrix and grasp quality indices (papers 002 eqs. 14-16 and 003 Sec. VI).

Conventions: contacts ``r_i`` (k, 3) in metres in the object frame ``{O}``; ``normals`` (k, 3) inward unit
vectors (the direction a finger pushes). Moments are divided by ``length_scale`` (m) so that forces (N)
and moments (N m / length_scale) are commensurable; with ``length_scale=1`` everything is SI.

* :func:`grasp_matrix` -- G = [[I ... I], [R_1 ... R_m]] in R^{6 x 3m}, R_i = skew(r_i) (002 eqs. 15-16).
* :func:`stability_coefficient` -- w = sqrt(det(G G^T)) (002 eq. 14). The paper states 0 <= w <= 1
  "after normalisation" without giving it. **Normalisation added here:** each moment arm is replaced by its
  unit direction from the object origin, u_i = r_i / |r_i| (a scale-free grasp matrix), and w is divided by
  its upper bound over all such configurations. With G_u built from u_i, det(G_u G_u^T) = m^3 det(M) where
  M = sum_i(|v_i|^2 I - v_i v_i^T), v_i = u_i - mean(u); sum |v_i|^2 <= m, so det(M) <= (m/2)^2 m for
  coplanar arms (planar grasp) and (2m/3)^3 otherwise. Hence w = 1 exactly for m unit arms of zero mean
  and isotropic spread (e.g. four contacts 90 deg apart), and w -> 0 as contacts cluster.
* :func:`q1_min_singular_value` -- Q1, smallest singular value of G.
* :func:`q2_ellipsoid_volume` -- Q2, volume of the wrench ellipsoid {G f : |f| <= 1} = V_6 prod(sigma_i),
  V_6 = pi^3 / 6 the volume of the unit 6-ball.
* :func:`q3_epsilon` -- Q3, Ferrari-Canny epsilon: radius of the largest origin-centred ball inside the convex
  hull of the primitive contact wrenches of linearised friction cones (unit normal force, >= 8 edges).
* :func:`is_force_closure` -- origin strictly inside that hull.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial import ConvexHull, QhullError

from graspprim.planners.errors import PlannerError
from graspprim.planners.grasp import check_points

UNIT_6BALL_VOLUME = np.pi**3 / 6.0


def skew(r: npt.ArrayLike) -> np.ndarray:
    """Skew matrix R of r (3,) with R v = r x v (paper 002 eq. 16)."""
    x, y, z = np.asarray(r, dtype=np.float64)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def grasp_matrix(contacts: npt.ArrayLike, length_scale: float = 1.0) -> np.ndarray:
    """Grasp matrix G (6, 3m) of paper 002 eq. 15 for point contacts with friction.

    Args:
        contacts: shape (m, 3), contact positions r_i in the object frame (m).
        length_scale: moments are divided by it (m); 1 keeps SI units.

    Returns:
        G: shape (6, 3m); column block i is [I; R_i / length_scale].
    """
    r = check_points(contacts, "contacts")
    if length_scale <= 0:
        raise PlannerError(f"length_scale must be > 0, got {length_scale}")
    blocks = [np.vstack([np.eye(3), skew(ri / length_scale)]) for ri in r]
    return np.hstack(blocks) if blocks else np.zeros((6, 0))


def _is_planar(points: np.ndarray, tol: float = 1e-9) -> bool:
    """True if the points and the origin lie in one plane."""
    if len(points) < 3:
        return True
    s = np.linalg.svd(np.vstack([points, np.zeros(3)]) - 0.0, compute_uv=False)
    return bool(s[-1] <= tol * max(s[0], 1e-300))


def stability_coefficient(
    contacts: npt.ArrayLike, *, normalise: bool = True, planar: bool | None = None
) -> float:
    """Grasp stability coefficient w = sqrt(det(G G^T)) (paper 002 eq. 14).

    Args:
        contacts: shape (m, 3), contact positions in the object frame, origin at the object centre (m).
        normalise: use unit moment arms and divide by the bound (module docstring) so that 0 <= w <= 1;
            False returns the raw SI value sqrt(det(G G^T)) of eq. 14.
        planar: use the planar bound; None decides from the geometry (arms coplanar with the origin).

    Returns:
        w (dimensionless when normalised; N^3 (N m)^3 scale otherwise).
    """
    r = check_points(contacts, "contacts")
    m = len(r)
    if m < 2:
        return 0.0
    if not normalise:
        G = grasp_matrix(r)
        return float(np.sqrt(max(np.linalg.det(G @ G.T), 0.0)))
    norms = np.linalg.norm(r, axis=1)
    if np.any(norms < 1e-12):
        raise PlannerError("stability_coefficient: a contact coincides with the object origin")
    u = r / norms[:, None]
    G = grasp_matrix(u)
    det = max(np.linalg.det(G @ G.T), 0.0)
    if planar is None:
        planar = _is_planar(u, tol=1e-7)
    bound = m**3 * ((m / 2.0) ** 2 * m if planar else (2.0 * m / 3.0) ** 3)
    return float(min(np.sqrt(det / bound), 1.0))


def q1_min_singular_value(contacts: npt.ArrayLike, length_scale: float = 1.0) -> float:
    """Q1: smallest singular value of G (distance from singular grasps, Li & Sastry)."""
    G = grasp_matrix(contacts, length_scale)
    if G.shape[1] < 6:
        return 0.0
    return float(np.linalg.svd(G, compute_uv=False)[-1])


def q2_ellipsoid_volume(contacts: npt.ArrayLike, length_scale: float = 1.0) -> float:
    """Q2: volume of the wrench-space ellipsoid {G f : |f|_2 <= 1} = V_6 sqrt(det(G G^T))."""
    G = grasp_matrix(contacts, length_scale)
    return float(UNIT_6BALL_VOLUME * np.sqrt(max(np.linalg.det(G @ G.T), 0.0)))


def tangent_basis(normal: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (t1, t2) completing ``normal`` (3,) to a right-handed orthonormal frame."""
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def primitive_wrenches(
    contacts: npt.ArrayLike,
    normals: npt.ArrayLike,
    mu: float,
    n_edges: int = 8,
    length_scale: float = 1.0,
) -> np.ndarray:
    """Wrenches of the friction-cone edges, unit normal force each.

    Args:
        contacts: shape (m, 3), contact points (m).
        normals: shape (m, 3), inward unit normals.
        mu: Coulomb friction coefficient (>= 0).
        n_edges: edges of the linearised cone (>= 3; Q3 in the issue uses >= 8).
        length_scale: moments are divided by it (m).

    Returns:
        shape (m * n_edges, 6): rows [f; (r x f) / length_scale] with f = n + mu (cos t1 + sin t2).
    """
    r = check_points(contacts, "contacts")
    n = check_points(normals, "normals")
    if r.shape != n.shape:
        raise PlannerError(f"normals shape {n.shape} differs from contacts shape {r.shape}")
    if mu < 0:
        raise PlannerError(f"mu must be >= 0, got {mu}")
    if n_edges < 3:
        raise PlannerError(f"n_edges must be >= 3, got {n_edges}")
    angles = 2.0 * np.pi * np.arange(n_edges) / n_edges
    rows = []
    for ri, ni in zip(r, n, strict=True):
        ni = ni / np.linalg.norm(ni)
        t1, t2 = tangent_basis(ni)
        f = ni[None, :] + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)
        tau = np.cross(ri / length_scale, f)
        rows.append(np.hstack([f, tau]))
    return np.vstack(rows) if rows else np.zeros((0, 6))


def q3_epsilon(
    contacts: npt.ArrayLike,
    normals: npt.ArrayLike,
    mu: float,
    n_edges: int = 8,
    length_scale: float = 1.0,
) -> float:
    """Q3: Ferrari-Canny epsilon (largest perturbation wrench resisted in every direction).

    The convex hull of :func:`primitive_wrenches` is computed with qhull; epsilon is the smallest distance
    from the origin to a facet plane if the origin is inside, else 0.

    Returns:
        epsilon >= 0 (0 when the grasp is not force closure or the wrenches do not span R^6).
    """
    W = primitive_wrenches(contacts, normals, mu, n_edges, length_scale)
    if len(W) < 7 or np.linalg.matrix_rank(W, tol=1e-9) < 6:
        return 0.0
    try:
        hull = ConvexHull(W)
    except QhullError:
        return 0.0
    offsets = hull.equations[:, -1]  # facet: normal . x + offset <= 0 inside, |normal| = 1
    if np.any(offsets >= -1e-12):
        return 0.0
    return float(np.min(-offsets))


def is_force_closure(
    contacts: npt.ArrayLike, normals: npt.ArrayLike, mu: float, n_edges: int = 8, length_scale: float = 1.0
) -> bool:
    """True if the origin of wrench space is strictly inside the hull of the primitive wrenches."""
    return q3_epsilon(contacts, normals, mu, n_edges, length_scale) > 1e-12


def quality_indices(
    contacts: npt.ArrayLike,
    normals: npt.ArrayLike,
    mu: float,
    *,
    length_scale: float = 1.0,
    n_edges: int = 8,
) -> dict[str, float | bool]:
    """All indices at once: ``q1``, ``q2``, ``q3``, ``w`` (normalised), ``force_closure``, ``length_scale``."""
    r = check_points(contacts, "contacts")
    q3 = q3_epsilon(r, normals, mu, n_edges, length_scale)
    try:
        w = stability_coefficient(r)
    except PlannerError:
        w = 0.0
    return {
        "q1": q1_min_singular_value(r, length_scale),
        "q2": q2_ellipsoid_volume(r, length_scale),
        "q3": q3,
        "w": w,
        "force_closure": bool(q3 > 1e-12),
        "length_scale": float(length_scale),
        "mu": float(mu),
        "n_edges": int(n_edges),
    }
