"""Paper 003: floating visual grasp -- elastic reconstruction surface + local force-field grasp planner.

1. Preshaping (:mod:`graspprim.planners.visual_hull`): silhouettes -> polyhedron -> enlarged ellipsoid.
2. Elastic net (Sec. IV, eqs. 2-4): n_p parallels x n_m meridians (+ 2 poles) on the ellipsoid, each point a
   mass m with springs k to its 4 cross neighbours and damper b; force F = alpha F_a n towards the centroid,
   alpha <- -eps alpha each time the point enters or leaves the visual hull (all silhouettes).
   Deviation: the paper's b = 0.09e-3 Ns/m lets points overshoot by centimetres at our scale, so b is
   raised (overdamped, integrated semi-implicitly) and a point freezes after ``max_crossings`` crossings.
3. Local planner (Sec. V, eq. 5): per finger f = f_n + f_cm + f_e + f_a + f_b, projected on the tangent
   plane; the finger moves to the 8-neighbour net point best aligned with f' while |f'| > gamma_f. Lengths in
   f_n, f_cm are divided by the object's length scale so that all terms are dimensionless. The kinematic
   barrier has no hand model here: it keeps fingers >= ``finger_gap`` apart, within ``max_aperture`` of
   the grip centre and within ``max_height`` of it along the approach axis (a stand-in for the finger joint
   limits; without it the area term tilts the plane of a tall bottle until it contains the axis).
4. Table I: Q1/Q2/Q3 of the local result vs a global random search over net-point tuples (same constraints).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from graspprim.planners.grasp import Grasp, T_hand_from_axes
from graspprim.planners.object_surface import catalog_object
from graspprim.planners.params import PlannerParams, check_int, check_range
from graspprim.planners.quality import quality_indices
from graspprim.planners.registry import register
from graspprim.planners.visual_hull import (
    View,
    VisualHull,
    bounding_planes,
    polyhedron_vertices,
    preshape_ellipsoid,
    render_silhouettes,
    triangulate_centre,
)


@dataclasses.dataclass(frozen=True)
class FloatingVisualParams(PlannerParams):
    """Inputs of the floating visual grasp (paper 003 Sec. VI values where they transfer)."""

    # catalog object name (default catalog)
    object: str = "water_bottle"
    fingers: int = 3
    n_views: int = 13
    # net resolution: n_p = n_m = grid, n_s = grid^2 + 2 points (paper: 1500)
    grid: int = 20
    mass: float = 1e-3  # kg
    stiffness: float = 30.0  # N/m
    damping: float = 10.0  # Ns/m (see module docstring)
    force: float = 5.0  # F_a (N)
    eps: float = 0.5  # alpha shrink factor in (0, 1)
    dt: float = 1e-3  # s
    max_steps: int = 400
    max_crossings: int = 6
    k_cm: float = 1.0  # 1: grasp plane through the centre of mass; 0: free
    k_n: float = 1.0  # coplanarity gain (paper: 1)
    k_e: float = 1.0  # equilateral gain (paper: 1)
    k_a: float = 1.0  # area-enlarging gain (paper: 1)
    threshold: float = 0.02  # gamma_f
    finger_gap: float = 0.015  # m
    max_aperture: float = 0.12  # m, radius from the grip centre
    # m, joint-limit barrier: fingertip offset from the grip centre along the hand approach axis
    max_height: float = 0.012
    global_samples: int = 600
    seed: int = 0

    def __post_init__(self) -> None:
        check_int("fingers", self.fingers, 3, 4)
        check_int("n_views", self.n_views, 3, 64)
        check_int("grid", self.grid, 6, 60)
        for f in ("mass", "stiffness", "damping", "force", "dt"):
            check_range(f, getattr(self, f), 0.0, 1e6, low_open=True)
        check_range("eps", self.eps, 0.0, 1.0, low_open=True)
        check_int("max_steps", self.max_steps, 1, 100000)
        check_int("max_crossings", self.max_crossings, 1, 100)
        for f in ("k_cm", "k_n", "k_e", "k_a"):
            check_range(f, getattr(self, f), 0.0, 100.0)
        check_range("threshold", self.threshold, 0.0, 10.0)
        check_range("finger_gap", self.finger_gap, 0.0, 1.0)
        check_range("max_aperture", self.max_aperture, 0.0, 2.0, low_open=True)
        check_range("max_height", self.max_height, 0.0, 2.0, low_open=True)
        check_int("global_samples", self.global_samples, 0, 100000)
        check_int("seed", self.seed, 0, 2**32 - 1)


class ElasticNet:
    """Mass-spring-damper net on an ellipsoid (grid x grid points plus 2 poles), eqs. 2-4."""

    def __init__(self, centre, axes, semi, grid: int) -> None:
        self.n = grid
        lat = np.pi * (np.arange(grid) + 1) / (grid + 1)  # parallels (polar angle from the major axis)
        lon = 2 * np.pi * np.arange(grid) / grid  # meridians
        LAT, LON = np.meshgrid(lat, lon, indexing="ij")  # (parallel j, meridian i)
        local = np.stack([np.cos(LAT) * semi[0], np.sin(LAT) * np.cos(LON) * semi[1],
                          np.sin(LAT) * np.sin(LON) * semi[2]], -1)
        poles = np.array([[semi[0], 0, 0], [-semi[0], 0, 0]])
        self.x = np.vstack([local.reshape(-1, 3), poles]) @ axes.T + centre
        self.axes = np.asarray(axes, float)
        self.v = np.zeros_like(self.x)
        self.centre = np.asarray(centre, float)
        N = grid * grid
        idx = np.arange(N).reshape(grid, grid)
        up = np.vstack([np.full((1, grid), N), idx[:-1]])  # previous parallel (pole N before the first)
        down = np.vstack([idx[1:], np.full((1, grid), N + 1)])
        self.nbr = np.stack([up.ravel(), down.ravel(), np.roll(idx, 1, 1).ravel(), np.roll(idx, -1, 1).ravel()], 1)
        self.grid_idx = idx

    def neighbour_sum(self) -> np.ndarray:
        """c(x) = sum of the 4 cross neighbours (the poles use 4 x the mean of their ring)."""
        N = self.n * self.n
        c = np.empty_like(self.x)
        c[:N] = self.x[self.nbr].sum(axis=1)
        c[N] = 4 * self.x[self.grid_idx[0]].mean(axis=0)
        c[N + 1] = 4 * self.x[self.grid_idx[-1]].mean(axis=0)
        return c

    def normals(self) -> np.ndarray:
        """Outward unit normals (grid*grid, 3) of the net's grid points."""
        g = self.x[: self.n * self.n].reshape(self.n, self.n, 3)
        t_lat = np.gradient(g, axis=0)
        t_lon = np.roll(g, -1, 1) - np.roll(g, 1, 1)
        n = np.cross(t_lat, t_lon).reshape(-1, 3)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        flip = np.einsum("ij,ij->i", n, g.reshape(-1, 3) - self.x.mean(axis=0)) < 0
        n[flip] *= -1
        return n


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors: np.cross's arithmetic without its per-call overhead (the planner's hot loop)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class LocalGraspPlanner:
    """Force-field motion of the fingertips on the current net (Sec. V, eq. 5)."""

    def __init__(self, net: ElasticNet, p: FloatingVisualParams, length: float) -> None:
        self.net, self.p, self.L = net, p, length
        j = net.n // 2  # equator: the plane of the two minor axes
        self.fingers = [(j, int(round(f * net.n / p.fingers)) % net.n) for f in range(p.fingers)]
        self.history = [list(self.fingers)]
        self.via_points: list[tuple[np.ndarray, np.ndarray]] = []  # (positions (n_f, 3), outward normals)
        self.approach = net.axes[:, 0]  # the hand approaches along the major axis (firm grasp, Sec. III)

    def _pos(self, f):
        return self.net.x[self.net.grid_idx[f]]

    def forces(self, normals: np.ndarray, fingers: list[int] | None = None) -> np.ndarray:
        """Tangential forces f' (len(fingers), 3) of eq. 5 on ``fingers`` (default all) at the current contacts."""
        p, L = self.p, self.L
        P = np.array([self._pos(f) for f in self.fingers])
        cp = P.mean(axis=0)
        _, _, vt = np.linalg.svd(P - cp)
        nrm = vt[2]
        turn = sum(_cross3(P[i] - cp, P[(i + 1) % len(P)] - cp) for i in range(len(P)))
        if turn @ nrm < 0:  # SVD's sign is arbitrary: orient the plane so the finger order is counter-clockwise
            nrm = -nrm
        proj = P - np.outer((P - cp) @ nrm, nrm)
        cm = self.net.x.mean(axis=0)
        cm_proj = cm - ((cm - cp) @ nrm) * nrm
        out = []
        nf = len(P)
        for i in range(nf) if fingers is None else fingers:
            j = (i + 1) % nf
            ri, rj = P[i] - cp, P[j] - cp
            ang = math.atan2(_cross3(ri, rj) @ nrm, ri @ rj) % (2 * math.pi)
            t = _cross3(nrm, ri)
            t /= max(np.linalg.norm(t), 1e-12)
            f = p.k_n * (proj[i] - P[i]) / L + p.k_cm * (cm - cm_proj) / L
            f = f + p.k_e * (ang - 2 * math.pi / nf) * t + p.k_a * ri / max(np.linalg.norm(ri), 1e-12)
            for k in range(nf):  # kinematic barrier: finger gap and hand aperture
                if k != i:
                    d = P[i] - P[k]
                    dist = np.linalg.norm(d)
                    if dist < p.finger_gap:
                        f = f + (1.0 / max(dist / p.finger_gap, 1e-3) - 1.0) * d / max(dist, 1e-12)
            h = ri @ self.approach  # joint-limit barrier along the approach axis (hyperbolic)
            if abs(h) > 0.5 * p.max_height:
                f = f - (1.0 / max(1.0 - abs(h) / p.max_height, 1e-3) - 2.0) * np.sign(h) * self.approach
            r = np.linalg.norm(ri)
            if r > 0.8 * p.max_aperture:
                f = f - (1.0 / max(1.0 - r / p.max_aperture, 1e-3) - 5.0) * ri / r
            nu = normals[self.net.grid_idx[self.fingers[i]]]
            out.append(f - (f @ nu) * nu)
        return np.array(out)

    def step(self) -> bool:
        """Move each finger in turn (forces recomputed after every move, which avoids the symmetric
        oscillation of simultaneous updates) to its best-aligned 8-neighbour while |f'| > threshold.
        Returns True if any finger moved."""
        normals = self.net.normals()
        idx = [self.net.grid_idx[f] for f in self.fingers]
        self.via_points.append((self.net.x[idx].copy(), normals[idx].copy()))
        moved, n = False, self.net.n
        for k in range(len(self.fingers)):
            f = self.forces(normals, [k])[0]
            j, i = self.fingers[k]
            if np.linalg.norm(f) <= self.p.threshold:
                continue
            here = self._pos((j, i))
            best, best_cos = (j, i), 0.0
            for dj in (-1, 0, 1):
                for di in (-1, 0, 1):
                    jj, ii = j + dj, (i + di) % n
                    if (dj or di) and 0 <= jj < n and (jj, ii) not in self.fingers:
                        d = self._pos((jj, ii)) - here
                        c = d @ f / max(np.linalg.norm(d) * np.linalg.norm(f), 1e-12)
                        if c > best_cos:
                            best, best_cos = (jj, ii), c
            moved |= best != (j, i)
            self.fingers[k] = best
        new = list(self.fingers)
        if new in self.history[-6:]:  # a discrete cycle: local optimum on this net
            moved = False
        self.history.append(new)
        return moved


def fingertip_paths(via_points: list, final: np.ndarray, final_normals: np.ndarray, safety_distance: float = 0.02,
                    window: int = 5, approach_steps: int = 10) -> np.ndarray:
    """Fingertip trajectories (Sec. V-C): the planner's via points low-pass filtered (moving average of
    ``window``), kept ``safety_distance`` m out along the surface normal, then an approach on which the
    distance shrinks to zero at the final contacts (perpendicular to the reconstructed surface).

    Returns:
        shape (t, n_f, 3) (m).
    """
    P = np.array([v[0] for v in via_points] + [final])
    N = np.array([v[1] for v in via_points] + [final_normals])
    kernel = np.ones(window) / window
    pad = np.concatenate([np.repeat(P[:1], window // 2, 0), P, np.repeat(P[-1:], window // 2, 0)])
    smooth = np.stack([np.apply_along_axis(lambda c: np.convolve(c, kernel, "valid"), 0, pad[:, f])
                       for f in range(P.shape[1])], axis=1)[: len(P)]
    floating = smooth + safety_distance * N
    ramp = np.linspace(1.0, 0.0, approach_steps)[:, None, None]
    approach = final[None] + ramp * safety_distance * final_normals[None]
    return np.concatenate([floating, approach])


def run_floating_visual(spec, p: FloatingVisualParams, views: list[View] | None = None,
                        support: tuple[np.ndarray, np.ndarray] | None = None,
                        approach_world: np.ndarray | None = None) -> dict:
    """Preshape, reconstruct and plan in parallel (interleaved); returns contacts, net and timings (s).

    Args:
        spec: catalog object whose silhouettes are rendered when ``views`` is None (unused otherwise).
        p: planner parameters.
        views: calibrated silhouettes of the object (world frame), e.g. MuJoCo renders of a trial's own scene;
            None renders ``spec`` alone (:func:`~graspprim.planners.visual_hull.render_silhouettes`).
        support: half-spaces A x <= d (A (m, 3), d (m,)) the object is known to lie in, e.g. above the table it
            stands on: they bound the polyhedron and the hull where no camera sees (under the object).
        approach_world: unit direction (3,) along which the hand approaches, world frame, imposed as the
            preshape's first axis and so the net's polar axis (fingers start on its equator, the height barrier
            acts along it). None: the major axis (paper 003's firm grasp).

    Returns:
        dict with ``contacts`` (n_f, 3) m and ``normals_in`` (n_f, 3) in the views' frame, the net, planner,
        timings (s) and the preshape.
    """
    t0 = time.perf_counter()
    views = render_silhouettes(spec, p.n_views) if views is None else views
    t_render = time.perf_counter() - t0
    A, d = bounding_planes(views)
    if support is not None:
        A, d = np.vstack([A, support[0]]), np.concatenate([d, support[1]])
    verts = polyhedron_vertices(A, d)
    centre = triangulate_centre(views)
    c, axes, semi = preshape_ellipsoid(verts, centre, axis=approach_world)
    L = float(semi.max())  # the major semi-axis, whatever the polar axis
    net = ElasticNet(c, axes, semi, p.grid)
    planner = LocalGraspPlanner(net, p, L)
    hull = VisualHull(views, support)
    inside = hull.contains(net.x)
    alpha = np.ones(len(net.x))
    crossings = np.zeros(len(net.x), dtype=int)
    steps = 0
    for steps in range(1, p.max_steps + 1):
        active = crossings < p.max_crossings
        if not active.any():
            break
        dirn = net.centre - net.x
        dirn /= np.maximum(np.linalg.norm(dirn, axis=1, keepdims=True), 1e-12)
        F = (alpha * p.force)[:, None] * dirn - p.stiffness * (4 * net.x - net.neighbour_sum())
        net.v = (net.v + p.dt / p.mass * F) / (1.0 + p.dt * p.damping / p.mass)
        net.v[~active] = 0.0
        net.x = net.x + p.dt * net.v
        now = hull.contains(net.x)
        flip = now != inside
        alpha[flip] *= -p.eps
        crossings[flip] += 1
        inside = now
        if steps % 10 == 0:
            planner.step()
    for _ in range(200):  # the reconstruction has settled: let the planner converge
        if not planner.step():
            break
    runtime = time.perf_counter() - t0
    normals = net.normals()
    idx = [net.grid_idx[f] for f in planner.fingers]
    paths = fingertip_paths(planner.via_points, net.x[idx], normals[idx]) if planner.via_points else None
    return {"contacts": net.x[idx], "normals_in": -normals[idx], "net": net, "planner": planner, "views": views,
            "fingertip_paths": paths,
            "length_scale": L, "runtime_s": runtime, "render_s": t_render, "steps": steps,
            "hull_vertices": verts, "ellipsoid": (c, axes, semi)}


def global_search(net: ElasticNet, p: FloatingVisualParams, mu: float, L: float, n_samples: int) -> dict:
    """Best Q1, Q2, Q3 over random n_f-tuples of net points meeting the same hand constraints."""
    rng = np.random.default_rng(p.seed)
    N = net.n * net.n
    X, nrm_in = net.x[:N], -net.normals()
    cm = net.x.mean(axis=0)
    best = {"q1": 0.0, "q2": 0.0, "q3": 0.0}
    tried = 0
    while tried < n_samples:
        ids = rng.choice(N, p.fingers, replace=False)
        P = X[ids]
        cp = P.mean(axis=0)
        gaps = np.linalg.norm(P[:, None] - P[None], axis=-1)[np.triu_indices(p.fingers, 1)]
        if gaps.min() < p.finger_gap or np.linalg.norm(P - cp, axis=1).max() > p.max_aperture:
            continue
        if p.k_cm > 0 and np.linalg.norm(cp - cm) > 0.1 * L:
            continue
        tried += 1
        q = quality_indices(P - cm, nrm_in[ids], mu, length_scale=L)
        for k in best:
            best[k] = max(best[k], float(q[k]))
    return best


def table1_row(spec, p: FloatingVisualParams) -> dict:
    """Local (this planner) vs global Q1/Q2/Q3 for one object, with the local runtime (s)."""
    res = run_floating_visual(spec, p)
    cm = res["net"].x.mean(axis=0)
    q = quality_indices(res["contacts"] - cm, res["normals_in"], spec.friction, length_scale=res["length_scale"])
    glob = global_search(res["net"], p, spec.friction, res["length_scale"], p.global_samples)
    return {"object": spec.name, "fingers": p.fingers, "k_cm": p.k_cm,
            "local": {k: float(q[k]) for k in ("q1", "q2", "q3")}, "global": glob,
            "runtime_s": res["runtime_s"], "render_s": res["render_s"], "paper_runtime_s": 1.5}


def grasp_from_result(spec, res: dict) -> Grasp:
    """The :class:`Grasp` of a :func:`run_floating_visual` result (world = object frame)."""
    cm = res["net"].x.mean(axis=0)
    P, N = res["contacts"], res["normals_in"]
    q = quality_indices(P - cm, N, spec.friction, length_scale=res["length_scale"])
    cp = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - cp)
    T = T_hand_from_axes(cp, P[0] - cp, vt[2])
    extra = {"object": spec.name, "runtime_s": res["runtime_s"], "render_s": res["render_s"],
             "paper_runtime_s": 1.5, "reconstruction_steps": res["steps"],
             "planner_iterations": len(res["planner"].history) - 1, "n_hull_vertices": len(res["hull_vertices"]),
             "ellipsoid_semi_axes_m": res["ellipsoid"][2], "fingertip_paths_m": res["fingertip_paths"]}
    return Grasp("floating-visual", P, N, T, q, extra)


@register("floating-visual", FloatingVisualParams)
def plan_floating_visual(p: FloatingVisualParams) -> Grasp:
    """Floating visual grasp of a catalog object: visual hull, elastic net and local planner (paper 003)."""
    spec = catalog_object(p.object)
    return grasp_from_result(spec, run_floating_visual(spec, p))
