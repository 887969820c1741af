"""Synthetic point clouds with known answers: surface samples of simple shapes resting on the table z = 0.

Used by the tests, the figures and the benchmark. Each sampler returns ``(points, normals)``, both (N, 3),
world frame (m), the object centred on the z axis with its bottom on z = 0. :func:`visible_from` keeps the
points a single camera would see (front-facing; exact for convex shapes and for the stepped ladder seen
from above), :func:`with_table` adds a table patch around the object, :func:`rigid_transform` moves a cloud.
"""

from __future__ import annotations

import numpy as np

_FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)


def box_surface(size: tuple[float, float, float], n: int, rng: np.random.Generator, z0: float = 0.0):
    """Uniform samples of a box surface, full extents ``size`` (m), bottom at ``z0``; (points, normals)."""
    sx, sy, sz = size
    areas = np.array([sy * sz, sy * sz, sx * sz, sx * sz, sx * sy, sx * sy])
    face = rng.choice(6, size=n, p=areas / areas.sum())
    uv = rng.uniform(-0.5, 0.5, size=(n, 3)) * np.array(size)
    normals = _FACES[face]
    points = np.where(normals != 0, normals * 0.5 * np.array(size), uv)
    points[:, 2] += z0 + 0.5 * sz
    return points, normals.copy()


def cylinder_surface(radius: float, height: float, n: int, rng: np.random.Generator):
    """Standing cylinder (axis z) with caps; (points, normals)."""
    side, cap = 2 * np.pi * radius * height, np.pi * radius**2
    part = rng.choice(3, size=n, p=np.array([side, cap, cap]) / (side + 2 * cap))
    theta = rng.uniform(0, 2 * np.pi, n)
    r = np.where(part == 0, radius, radius * np.sqrt(rng.uniform(0, 1, n)))
    z = np.where(part == 0, rng.uniform(0, height, n), np.where(part == 1, height, 0.0))
    points = np.stack([r * np.cos(theta), r * np.sin(theta), z], axis=1)
    normals = np.zeros_like(points)
    normals[part == 0, 0], normals[part == 0, 1] = np.cos(theta[part == 0]), np.sin(theta[part == 0])
    normals[part == 1, 2], normals[part == 2, 2] = 1.0, -1.0
    return points, normals


def lying_cylinder_surface(radius: float, length: float, n: int, rng: np.random.Generator):
    """Cylinder lying along x (a pen), resting on z = 0; (points, normals)."""
    points, normals = cylinder_surface(radius, length, n, rng)
    points[:, 2] -= 0.5 * length
    swap = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], dtype=float)  # z axis -> x axis
    points, normals = points @ swap.T, normals @ swap.T
    points[:, 2] += radius
    return points, normals


def sphere_surface(radius: float, n: int, rng: np.random.Generator):
    """Sphere resting on z = 0; (points, normals)."""
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals * radius + np.array([0.0, 0.0, radius]), normals


def ladder_surface(
    tier_widths: tuple[float, ...], depth: float, tier_height: float, n: int, rng: np.random.Generator
):
    """Stepped "ladder": centred boxes stacked bottom (widest, along x) to top; (points, normals).

    Points of a tier's surface inside another tier (the shared faces) are removed.
    """
    boxes = [((w, depth, tier_height), i * tier_height) for i, w in enumerate(tier_widths)]
    areas = np.array([2 * (w * d + w * h + d * h) for (w, d, h), _ in boxes])
    counts = np.round(n * areas / areas.sum()).astype(int)
    pts, nrm = [], []
    for ((size, z0), count) in zip(boxes, counts, strict=True):
        p, q = box_surface(size, int(count), rng, z0)
        pts.append(p)
        nrm.append(q)
    points, normals = np.vstack(pts), np.vstack(nrm)
    keep = np.ones(points.shape[0], dtype=bool)
    eps = 1e-9
    for i, ((w, d, h), z0) in enumerate(boxes):
        inside = (np.abs(points[:, 0]) < w / 2 - eps) & (np.abs(points[:, 1]) < d / 2 - eps)
        inside &= (points[:, 2] > z0 - eps) & (points[:, 2] < z0 + h + eps)
        # A point on tier j's top face lying under tier j+1 is hidden; so is the bottom face of j+1.
        own = np.zeros(points.shape[0], dtype=bool)
        start = int(sum(counts[:i]))
        own[start : start + int(counts[i])] = True
        keep &= ~(inside & ~own)
    return points[keep], normals[keep]


def visible_from(points: np.ndarray, normals: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """Mask of the points whose surface faces the camera position ``camera`` (3,)."""
    return np.einsum("ij,ij->i", normals, np.asarray(camera)[None, :] - points) > 0


def with_table(
    points: np.ndarray, n_table: int, rng: np.random.Generator, half_size: float = 0.2, margin: float = 0.002
) -> np.ndarray:
    """Add ``n_table`` points of the table z = 0 around the object (none under its footprint box)."""
    lo, hi = points[:, :2].min(axis=0) - margin, points[:, :2].max(axis=0) + margin
    table = rng.uniform(-half_size, half_size, size=(int(n_table * 1.3) + 10, 2))
    under = np.all((table >= lo) & (table <= hi), axis=1)
    table = table[~under][:n_table]
    return np.vstack([points, np.column_stack([table, np.zeros(table.shape[0])])])


def rotation_z(yaw: float) -> np.ndarray:
    """Rotation about z by ``yaw`` (rad), shape (3, 3)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues rotation about the unit ``axis`` (3,) by ``angle`` (rad), shape (3, 3)."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def rigid_transform(points: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """``rotation @ p + translation`` for every row p of ``points`` (N, 3)."""
    return points @ np.asarray(rotation).T + np.asarray(translation)[None, :]
