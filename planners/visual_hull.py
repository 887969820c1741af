"""Paper 003 Sec. III: silhouettes from n viewpoints, bounding-box polyhedron, pseudo-inertia ellipsoid.

Silhouettes are MuJoCo segmentation renders (EGL, 160x120 by default) of a compiled scene: a small MJCF holding a
catalog object's primitive geom at the origin (:func:`render_silhouettes`), or a scene the caller built, e.g. a
trial's table and placed object (:func:`render_views`). Each silhouette's bounding box gives four planes through
the camera centre; their half-spaces A x <= d (eq. 1) bound a polyhedron containing the visual hull. An interior
point comes from a linear programme (Chebyshev centre), the vertices from half-space intersection (scipy/qhull).
The vertices' central moments form the pseudo-inertia tensor whose eigenvectors/values give the axes of an
ellipsoid, enlarged until it wraps every vertex. The object's centre is estimated by least-squares triangulation
of the silhouette centroids' viewing rays.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

from graspprim.planners.errors import PlannerError
from graspprim.planners.object_surface import SUPPORTED_SHAPES, mesh_from_spec


def mjcf_from_spec(spec) -> str:
    """A minimal MJCF (string) with the object's geom at the world origin (no table, no joint)."""
    s = spec.size
    if spec.shape == "sphere":
        geom = f'type="sphere" size="{s["radius"]}"'
    elif spec.shape == "ellipsoid":
        geom = f'type="ellipsoid" size="{s["rx"]} {s["ry"]} {s["rz"]}"'
    elif spec.shape == "box":
        geom = f'type="box" size="{s["x"] / 2} {s["y"] / 2} {s["z"] / 2}"'
    elif spec.shape == "cylinder":
        geom = f'type="cylinder" size="{s["radius"]} {s["height"] / 2}"'
    elif spec.shape == "capsule":
        geom = f'type="capsule" size="{s["radius"]}" fromto="{-s["length"] / 2} 0 0 {s["length"] / 2} 0 0"'
    elif spec.shape == "cup":
        v = np.asarray(mesh_from_spec(spec, resolution=12).vertices)
        verts = " ".join(f"{x:.6f}" for x in v.ravel())
        return (f'<mujoco model="{spec.name}"><asset><mesh name="obj" vertex="{verts}"/></asset>'
                '<worldbody><geom type="mesh" mesh="obj"/></worldbody></mujoco>')
    else:
        raise PlannerError(f"object {spec.name!r}: shape {spec.shape!r} cannot be rendered; "
                           f"supported shapes: {list(SUPPORTED_SHAPES)}")
    return f'<mujoco model="{spec.name}"><worldbody><geom {geom}/></worldbody></mujoco>'


@dataclasses.dataclass
class View:
    """One calibrated view: camera pose, frustum and the silhouette mask (H, W) bool."""

    pos: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    right: np.ndarray
    near: float
    top: float
    bottom: float
    center: float
    width: float
    mask: np.ndarray

    def ray(self, col: float, row: float) -> np.ndarray:
        """Unit viewing direction (3,) through pixel coordinates (col, row)."""
        H, W = self.mask.shape
        xn = self.center + ((col + 0.5) / W * 2.0 - 1.0) * self.width
        yn = (self.top + self.bottom) / 2.0 + (1.0 - (row + 0.5) / H * 2.0) * (self.top - self.bottom) / 2.0
        d = self.near * self.forward + xn * self.right + yn * self.up
        return d / np.linalg.norm(d)


def view_directions(n: int, z_min: float = -1.0, z_max: float = 1.0) -> np.ndarray:
    """n unit vectors (n, 3) from the object towards the cameras, spread (Fibonacci lattice) over the band
    ``z_min <= z <= z_max`` of the sphere (default: the whole sphere)."""
    k = np.arange(n) + 0.5
    z = z_max - (z_max - z_min) * k / n
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def make_renderer(model, width: int = 160, height: int = 120):
    """A ``mujoco.Renderer`` (width x height px) of ``model``; close it when done.

    Raises:
        PlannerError: MuJoCo cannot create a rendering context (set MUJOCO_GL=egl or osmesa).
    """
    import mujoco

    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # noqa: BLE001 - any GL failure
        raise PlannerError(f"MuJoCo rendering unavailable ({exc}); set MUJOCO_GL=egl or osmesa") from exc


def render_views(renderer, data, lookat: np.ndarray, distance: float, directions: np.ndarray,
                 is_object: Callable[[np.ndarray], np.ndarray]) -> list[View]:
    """Calibrated segmentation silhouettes of a compiled MuJoCo scene, one per camera direction.

    Args:
        renderer: a :func:`make_renderer` of the scene's model (its image size is the views').
        data: the scene's ``mujoco.MjData``, forward-computed; world frame, m.
        lookat: point every camera aims at, shape (3,) (m).
        distance: camera distance from ``lookat`` (m).
        directions: unit vectors from ``lookat`` towards the cameras, shape (n, 3).
        is_object: segmentation image (H, W, 2) of (object id, object type), -1 for background -> silhouette
            mask (H, W) bool.
    """
    import mujoco

    views = []
    renderer.enable_segmentation_rendering()
    opt = mujoco.MjvOption()
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance = distance
    for d in directions:
        cam.azimuth = math.degrees(math.atan2(-d[1], -d[0]))
        cam.elevation = math.degrees(math.asin(-np.clip(d[2], -0.999, 0.999)))
        renderer.update_scene(data, cam, scene_option=opt)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        img = renderer.render()
        gl, gl1 = renderer.scene.camera[0], renderer.scene.camera[1]
        fwd, up = np.array(gl.forward, float), np.array(gl.up, float)
        pos = (np.array(gl.pos, float) + np.array(gl1.pos, float)) / 2.0  # mono = mean of the two eyes
        # MuJoCo leaves frustum_width = 0 for perspective cameras and derives it from the aspect ratio
        half_w = float(gl.frustum_width) or ((gl.frustum_top - gl.frustum_bottom) / 2.0 * renderer.width
                                             / renderer.height)
        views.append(View(pos, fwd, up, np.cross(fwd, up), float(gl.frustum_near), float(gl.frustum_top),
                          float(gl.frustum_bottom), float(gl.frustum_center), half_w,
                          np.asarray(is_object(img), dtype=bool)))
    return views


def render_silhouettes(spec, n_views: int = 13, width: int = 160, height: int = 120) -> list[View]:
    """Segmentation renders of the catalog ``spec`` alone from ``n_views`` viewpoints at 4x its bounding radius.

    Raises:
        PlannerError: no rendering context, or the object is invisible in every view.
    """
    import mujoco

    model = mujoco.MjModel.from_xml_string(mjcf_from_spec(spec))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    radius = 0.5 * float(np.linalg.norm(spec.extents()))
    renderer = make_renderer(model, width, height)
    try:
        views = render_views(renderer, data, np.zeros(3), 4.0 * radius, view_directions(n_views),
                             lambda seg: seg[..., 0] >= 0)
    finally:
        renderer.close()
    if not any(v.mask.any() for v in views):
        raise PlannerError(f"object {spec.name!r} is invisible in every view")
    return views


def bounding_planes(views: list[View]) -> tuple[np.ndarray, np.ndarray]:
    """Half-spaces A x <= d (eq. 1) from the silhouettes' bounding boxes: A (4n, 3), d (4n,)."""
    A, d = [], []
    for v in views:
        rows, cols = np.nonzero(v.mask)
        if len(rows) == 0:
            continue
        c0, c1, r0, r1 = cols.min() - 0.5, cols.max() + 0.5, rows.min() - 0.5, rows.max() + 0.5
        centre_ray = v.ray((c0 + c1) / 2, (r0 + r1) / 2)
        for a, b in (((c0, r0), (c0, r1)), ((c1, r0), (c1, r1)), ((c0, r0), (c1, r0)), ((c0, r1), (c1, r1))):
            n = np.cross(v.ray(*a), v.ray(*b))
            n /= np.linalg.norm(n)
            if n @ centre_ray > 0:
                n = -n
            A.append(n)
            d.append(n @ v.pos)
    return np.array(A), np.array(d)


def polyhedron_vertices(A: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Vertices (k, 3) of {x : A x <= d}; the interior point is the Chebyshev centre found by an LP.

    Raises:
        PlannerError: the polyhedron is empty or unbounded.
    """
    norms = np.linalg.norm(A, axis=1)
    res = linprog(c=[0, 0, 0, -1.0], A_ub=np.hstack([A, norms[:, None]]), b_ub=d,
                  bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    if not res.success or res.x[3] <= 0:
        raise PlannerError("the silhouette planes do not enclose a volume")
    hs = HalfspaceIntersection(np.hstack([A, -d[:, None]]), res.x[:3])
    verts = hs.intersections
    if not np.all(np.isfinite(verts)):
        raise PlannerError("the silhouette polyhedron is unbounded; use more views")
    return verts


class VisualHull:
    """The silhouettes' visual hull, cut by known support half-spaces: all views tested at once.

    Args:
        views: calibrated silhouettes of one size (H, W).
        support: half-spaces A x <= d (A (m, 3), d (m,)) the object lies in (e.g. above the table top, which the
            cameras cannot see past); None: none.
    """

    def __init__(self, views: list[View], support: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        stack = lambda name: np.array([getattr(v, name) for v in views], dtype=float)  # noqa: E731
        self.pos, self.forward, self.right, self.up = (stack(n) for n in ("pos", "forward", "right", "up"))
        self.near, self.center, self.width = (stack(n)[:, None] for n in ("near", "center", "width"))
        top, bottom = stack("top")[:, None], stack("bottom")[:, None]
        self.half_h, self.mid = (top - bottom) / 2.0, (top + bottom) / 2.0
        self.masks = np.stack([v.mask for v in views])  # (V, H, W)
        self.support = support

    def contains(self, X: np.ndarray) -> np.ndarray:
        """True for points X (n, 3) in front of every camera, projecting on every silhouette, inside the support."""
        rel = X[None, :, :] - self.pos[:, None, :]  # (V, n, 3)
        zc = np.einsum("vnk,vk->vn", rel, self.forward)
        z = np.where(zc > 1e-9, zc, 1e-9)
        xn = np.einsum("vnk,vk->vn", rel, self.right) * self.near / z
        yn = np.einsum("vnk,vk->vn", rel, self.up) * self.near / z
        _, H, W = self.masks.shape
        c = np.round(((xn - self.center) / self.width + 1.0) / 2.0 * W - 0.5).astype(int)  # pixel column
        r = np.round((1.0 - (yn - self.mid) / self.half_h) / 2.0 * H - 0.5).astype(int)  # pixel row
        ok = (zc > 1e-9) & (c >= 0) & (c < W) & (r >= 0) & (r < H)
        seen = self.masks[np.arange(len(self.masks))[:, None], np.clip(r, 0, H - 1), np.clip(c, 0, W - 1)]
        inside = np.all(ok & seen, axis=0)
        if self.support is not None:
            inside &= np.all(X @ self.support[0].T <= self.support[1], axis=1)
        return inside


def triangulate_centre(views: list[View]) -> np.ndarray:
    """Least-squares intersection (3,) of the rays through the silhouette centroids."""
    M, b = np.zeros((3, 3)), np.zeros(3)
    for v in views:
        rows, cols = np.nonzero(v.mask)
        if len(rows) == 0:
            continue
        r = v.ray(cols.mean(), rows.mean())
        P = np.eye(3) - np.outer(r, r)
        M += P
        b += P @ v.pos
    return np.linalg.solve(M, b)


def preshape_ellipsoid(vertices: np.ndarray, centre: np.ndarray, margin: float = 1.05,
                       axis: np.ndarray | None = None):
    """Ellipsoid from the pseudo-inertia tensor of the polyhedron vertices (central moments mu_ijk).

    Args:
        vertices: polyhedron vertices, shape (k, 3) (m).
        centre: the ellipsoid's centre, shape (3,) (m).
        margin: enlargement beyond the farthest vertex.
        axis: a unit direction (3,) imposed as the first axis (the hand's approach); the other two are then the
            principal directions of the tensor restricted to the plane normal to it. None: all three free.

    Returns:
        (centre (3,), axes (3, 3) columns = principal directions (with ``axis`` None sorted by decreasing
        semi-axis, else ``axis`` first and the other two by decreasing semi-axis), semi_axes (3,) m), enlarged
        by ``margin`` beyond the farthest vertex.
    """
    q = vertices - vertices.mean(axis=0)
    inertia = q.T @ q  # [[mu200, mu110, mu101], [mu110, mu020, mu011], [mu101, mu011, mu002]]
    if axis is None:
        evals, evecs = np.linalg.eigh(inertia)
        order = np.argsort(-evals)
        evals, evecs = evals[order], evecs[:, order]
    else:
        a = np.asarray(axis, float) / np.linalg.norm(axis)
        basis = np.linalg.svd(np.eye(3) - np.outer(a, a))[0][:, :2]  # orthonormal basis of the normal plane
        ev2, vec2 = np.linalg.eigh(basis.T @ inertia @ basis)
        evecs = np.column_stack([a, basis @ vec2[:, ::-1]])
        evals = np.r_[a @ inertia @ a, ev2[::-1]]
    sig = np.sqrt(np.maximum(evals, 1e-18))
    y = (vertices - centre) @ evecs
    scale = float(np.max(np.sqrt(((y / sig) ** 2).sum(axis=1))))
    return centre, evecs, sig * scale * margin
