"""Contact geometry of paper 000's soft fingers on a triangulated surface.

Cross-section of a mesh by the grasp plane, the contact of a finger circle sliding along an approach line,
local quadric fits (normal, principal curvatures), friction-cone wedges and the acceptable polygon, and
the Hertzian contact area of a soft finger (f = L h^{3/2}, paper 000 eq. 1).
"""

from __future__ import annotations

import math

import numpy as np

from graspprim.planners.errors import PlannerError
from graspprim.planners.polygon import clip_halfplanes


def cross_section(vertices: np.ndarray, triangles: np.ndarray, z0: float, spacing: float) -> np.ndarray:
    """Points (k, 2) densely sampled (``spacing`` m) on the intersection of the mesh with the plane z = z0."""
    v = vertices[triangles]  # (t, 3, 3)
    d = v[:, :, 2] - z0
    # each crossing triangle contributes one segment: pair the two crossing points
    crossing = ((d[:, 0] * d[:, 1] < 0).astype(int) + (d[:, 1] * d[:, 2] < 0) + (d[:, 2] * d[:, 0] < 0)) == 2
    segs = []
    for tri in v[crossing]:
        dd = tri[:, 2] - z0
        p = [tri[a, :2] + dd[a] / (dd[a] - dd[b]) * (tri[b, :2] - tri[a, :2])
             for a, b in ((0, 1), (1, 2), (2, 0)) if dd[a] * dd[b] < 0]
        segs.append(p)
    out = []
    for p, q in segs:
        n = max(2, int(math.ceil(np.linalg.norm(q - p) / spacing)) + 1)
        out.append(p + np.linspace(0.0, 1.0, n)[:, None] * (q - p))
    if not out:
        raise PlannerError(f"the grasp plane z = {z0:.4f} m does not cut the surface")
    return np.vstack(out)


def quadric_geometry(
    points: np.ndarray, centre: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Outward normal (3,), principal curvatures (2,) (1/m, ascending, positive = convex) and principal
    directions (2, 3) at ``p`` from a quadric fit h = c0 + c1 x + c2 y + c3 x^2 + c4 xy + c5 y^2 to the
    neighbourhood ``points`` (n, 3); ``centre`` is a point inside the object, used to orient the normal."""
    q = points - p
    _, _, vt = np.linalg.svd(q - q.mean(axis=0), full_matrices=False)
    n = vt[2] if np.dot(vt[2], p - centre) > 0 else -vt[2]
    for _ in range(2):
        e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        x, y, h = q @ e1, q @ e2, q @ n
        A = np.column_stack([np.ones_like(x), x, y, x * x, x * y, y * y])
        c = np.linalg.lstsq(A, h, rcond=None)[0]
        n_new = n - c[1] * e1 - c[2] * e2
        n = n_new / np.linalg.norm(n_new)
    H = np.array([[2 * c[3], c[4]], [c[4], 2 * c[5]]]) / (1.0 + c[1] ** 2 + c[2] ** 2) ** 1.5
    kappa, vecs = np.linalg.eigh(-H)  # h < 0 around a convex point (outward normal)
    dirs = np.stack([vecs[0, k] * e1 + vecs[1, k] * e2 for k in range(2)])
    return n, kappa, dirs


def cone_wedge(n_in: np.ndarray, mu: float) -> tuple[np.ndarray, float] | None:
    """In-plane axis (2,) and half-angle (rad) of the friction cone with axis ``n_in`` cut by the horizontal
    plane through its apex; None if the cone only touches the plane at the apex (normal tilted >= atan mu)."""
    beta = math.atan(mu)
    psi = math.asin(min(abs(n_in[2]), 1.0))
    if psi >= beta:
        return None
    d = n_in[:2] / np.linalg.norm(n_in[:2])
    return d, math.acos(min(math.cos(beta) / math.cos(psi), 1.0))


def acceptable_polygon(contacts2: np.ndarray, normals_in: np.ndarray, mu: float, bound: float) -> np.ndarray:
    """Polygon (p, 2) = grasp plane cap the three friction cones, clipped to a square of half-size ``bound``
    around the contacts' centroid; shape (0, 2) when empty."""
    halfplanes = []
    for p, n in zip(contacts2, normals_in, strict=True):
        w = cone_wedge(n, mu)
        if w is None:
            return np.zeros((0, 2))
        d, g = w
        c, s = math.cos(g), math.sin(g)
        b_minus = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        b_plus = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
        halfplanes.append((np.array([-b_minus[1], b_minus[0]]), p))  # cross(b-, q - p) >= 0
        halfplanes.append((np.array([b_plus[1], -b_plus[0]]), p))  # cross(q - p, b+) >= 0
    m = contacts2.mean(axis=0)
    square = m + bound * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    return clip_halfplanes(square, halfplanes)


def hertz_area(f_n: np.ndarray, R_e: np.ndarray, e_star: float) -> np.ndarray:
    """Contact area pi a b (m^2) of a Hertzian contact: f_n = L h^{3/2} with L = 4/3 E* sqrt(R_e)."""
    return np.pi * (3.0 * np.clip(f_n, 0.0, None) * R_e / (4.0 * e_star)) ** (2.0 / 3.0)
