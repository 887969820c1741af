"""Small convex-polygon helpers (2-D): half-plane clipping, area, fine triangulation."""

from __future__ import annotations

import numpy as np


def clip_halfplanes(polygon: np.ndarray, halfplanes: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Clip a convex polygon (p, 2) by half-planes {q : n . (q - p0) >= 0} (Sutherland-Hodgman).

    Args:
        polygon: shape (p, 2), counter-clockwise vertices.
        halfplanes: list of (n (2,), p0 (2,)).

    Returns:
        shape (p', 2), possibly (0, 2) when the intersection is empty.
    """
    poly = np.asarray(polygon, dtype=np.float64)
    for n, p0 in halfplanes:
        if len(poly) == 0:
            break
        s = (poly - p0) @ n
        out = []
        for i in range(len(poly)):
            j = (i + 1) % len(poly)
            if s[i] >= 0:
                out.append(poly[i])
            if (s[i] >= 0) != (s[j] >= 0):
                t = s[i] / (s[i] - s[j])
                out.append(poly[i] + t * (poly[j] - poly[i]))
        poly = np.array(out) if out else np.zeros((0, 2))
    if len(poly) < 3 or polygon_area(poly) < 1e-14:
        return np.zeros((0, 2))
    return poly


def polygon_area(poly: np.ndarray) -> float:
    """Area (units^2) of a simple polygon (p, 2) by the shoelace formula."""
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def triangulate_fine(poly: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Fan-triangulate a convex polygon and split each triangle into n^2 congruent small triangles.

    Returns:
        centres (t, 2) and areas (t,) of the small triangles.
    """
    centres, areas = [], []
    a0 = poly[0]
    for k in range(1, len(poly) - 1):
        b, c = poly[k], poly[k + 1]
        e1, e2 = (b - a0) / n, (c - a0) / n
        area = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0])
        for i in range(n):
            for j in range(n - i):
                p = a0 + i * e1 + j * e2
                centres.append(p + (e1 + e2) / 3.0)  # upward triangle
                areas.append(area)
                if i + j < n - 1:
                    centres.append(p + 2.0 * (e1 + e2) / 3.0)  # downward triangle
                    areas.append(area)
    if not centres:
        return np.zeros((0, 2)), np.zeros(0)
    return np.array(centres), np.array(areas)
