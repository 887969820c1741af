"""Paper 002 Sec. 4.3: contact angles on an elliptical section maximising the stability coefficient w.

Contacts lie on the ellipse x^2/a^2 + y^2/b^2 = 1 (z = 0). The paper's text defines theta as "the angle
between the line from the origin to the point and the x axis" (the polar angle) while eq. 22 writes the
parametric form x = a cos(theta), y = b sin(theta); both are available (``angle`` = "polar" | "parametric").
One contact is fixed at theta = pi/4 and a real-coded genetic algorithm (tournament selection, blend
crossover, Gaussian mutation, elitism; 100 generations as in the paper) optimises the others. w is that of
:func:`graspprim.planners.quality.stability_coefficient` (normalised, see there) or the raw SI value
sqrt(det(G G^T)) (``objective="raw"``). :func:`multistart_optimum` is the deterministic reference
(Nelder-Mead from a seeded Sobol set of starts).

Paper's Fig. 14 result: thetas [0.785, -0.77, -2.317, 2.396] (a=100 mm, b=40 mm) and
[0.785, -0.783, 2.359, -2.352] (a=50 mm, b=40 mm) with w = 0.99983 and 0.999999.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from graspprim.planners.grasp import Grasp
from graspprim.planners.params import PlannerParams, check_choice, check_int, check_range
from graspprim.planners.quality import quality_indices
from graspprim.planners.registry import register

THETA_FIXED = math.pi / 4.0
PAPER_FIG14 = {
    (0.100, 0.040): {"thetas": [0.785, -0.77, -2.317, 2.396], "w": 0.99983},
    (0.050, 0.040): {"thetas": [0.785, -0.783, 2.359, -2.352], "w": 0.999999},
}


def ellipse_points(thetas: np.ndarray, a: float, b: float, angle: str = "polar") -> np.ndarray:
    """Contact points (..., m, 3) on the ellipse for angles ``thetas`` (..., m) (rad); a, b semi-axes (m)."""
    t = np.asarray(thetas, dtype=np.float64)
    if angle == "parametric":
        x, y = a * np.cos(t), b * np.sin(t)
    else:
        r = a * b / np.sqrt((b * np.cos(t)) ** 2 + (a * np.sin(t)) ** 2)
        x, y = r * np.cos(t), r * np.sin(t)
    return np.stack([x, y, np.zeros_like(x)], axis=-1)


def ellipse_inward_normals(thetas: np.ndarray, a: float, b: float, angle: str = "polar") -> np.ndarray:
    """Inward unit normals (..., m, 3) of the ellipse at the contacts of :func:`ellipse_points`."""
    p = ellipse_points(thetas, a, b, angle)
    n = -np.stack([p[..., 0] / a**2, p[..., 1] / b**2, np.zeros(p.shape[:-1])], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def batch_w(points: np.ndarray, normalise: bool = True) -> np.ndarray:
    """Stability coefficient for a batch of planar grasps, points (N, m, 3) -> w (N,).

    Same definition as :func:`graspprim.planners.quality.stability_coefficient` (planar bound), vectorised.
    """
    p = np.asarray(points, dtype=np.float64)
    m = p.shape[1]
    if normalise:
        p = p / np.linalg.norm(p, axis=-1, keepdims=True)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    zero = np.zeros_like(x)
    R = np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2
    )  # (N, m, 3, 3)
    N = p.shape[0]
    GGt = np.zeros((N, 6, 6))
    GGt[:, :3, :3] = m * np.eye(3)
    sumR = R.sum(axis=1)
    GGt[:, 3:, :3] = sumR
    GGt[:, :3, 3:] = np.swapaxes(sumR, 1, 2)
    GGt[:, 3:, 3:] = np.einsum("nkij,nklj->nil", R, R)
    det = np.clip(np.linalg.det(GGt), 0.0, None)
    if not normalise:
        return np.sqrt(det)
    bound = m**3 * (m / 2.0) ** 2 * m
    return np.minimum(np.sqrt(det / bound), 1.0)


def _wrap(t: np.ndarray) -> np.ndarray:
    return (np.asarray(t) + np.pi) % (2.0 * np.pi) - np.pi


@dataclasses.dataclass(frozen=True)
class StabilityGAParams(PlannerParams):
    """Inputs of the stability-coefficient GA (paper 002 Fig. 14)."""

    # ellipse semi-axis along x (m); Fig. 14 uses 0.100 and 0.050
    a: float = 0.100
    # ellipse semi-axis along y (m); Fig. 14 uses 0.040
    b: float = 0.040
    # number of contacts (fingers), one of which is fixed at theta = pi/4
    contacts: int = 4
    # GA seed
    seed: int = 0
    # GA population size and generations (the paper runs 100 generations)
    population: int = 60
    generations: int = 100
    # "normalised" (0 <= w <= 1, see quality.py) or "raw" (sqrt(det(G G^T)) in SI units)
    objective: str = "normalised"
    # "polar" (the paper's text) or "parametric" (eq. 22) meaning of theta
    angle: str = "polar"
    # friction used for the reported Q3 index
    mu: float = 0.5

    def __post_init__(self) -> None:
        check_range("a", self.a, 0.0, 10.0, low_open=True)
        check_range("b", self.b, 0.0, 10.0, low_open=True)
        check_int("contacts", self.contacts, 2, 8)
        check_int("seed", self.seed, 0, 2**32 - 1)
        check_int("population", self.population, 4, 10000)
        check_int("generations", self.generations, 1, 100000)
        check_choice("objective", self.objective, ("normalised", "raw"))
        check_choice("angle", self.angle, ("polar", "parametric"))
        check_range("mu", self.mu, 0.0, 5.0)


def _objective(p: StabilityGAParams):
    def f(free: np.ndarray) -> np.ndarray:
        free = np.atleast_2d(free)
        th = np.hstack([np.full((free.shape[0], 1), THETA_FIXED), free])
        return batch_w(ellipse_points(th, p.a, p.b, p.angle), normalise=p.objective == "normalised")

    return f


def run_ga(p: StabilityGAParams) -> dict:
    """Genetic algorithm over the m-1 free angles. Returns thetas (m,), w, and the best-w history."""
    rng = np.random.default_rng(p.seed)
    f = _objective(p)
    n_free, pop_n = p.contacts - 1, p.population
    pop = rng.uniform(-np.pi, np.pi, (pop_n, n_free))
    fit = f(pop)
    history = []
    n_elite = max(1, pop_n // 20)
    for gen in range(p.generations):
        order = np.argsort(-fit)
        elite = pop[order[:n_elite]]
        i, j = rng.integers(0, pop_n, (2, pop_n)), rng.integers(0, pop_n, (2, pop_n))
        pa = pop[np.where(fit[i[0]] > fit[i[1]], i[0], i[1])]
        pb = pop[np.where(fit[j[0]] > fit[j[1]], j[0], j[1])]
        # blend crossover (BLX-0.5) on the shorter arc between parents
        diff = _wrap(pb - pa)
        u = rng.uniform(-0.5, 1.5, pa.shape)
        child = _wrap(pa + u * diff)
        sigma = 0.3 * (1.0 - gen / p.generations) + 0.01
        mutate = rng.random(child.shape) < 0.2
        child = _wrap(child + mutate * rng.normal(0.0, sigma, child.shape))
        child[:n_elite] = elite
        pop, fit = child, f(child)
        history.append(float(fit.max()))
    best = int(np.argmax(fit))
    thetas = np.concatenate([[THETA_FIXED], pop[best]])
    return {"thetas": thetas, "w": float(fit[best]), "history": history}


def multistart_optimum(p: StabilityGAParams, n_starts: int = 32) -> dict:
    """Deterministic reference optimum: Nelder-Mead from ``n_starts`` scrambled-Sobol starts (seed 0)."""
    f = _objective(p)
    starts = qmc.Sobol(d=p.contacts - 1, scramble=True, seed=0).random(n_starts) * 2 * np.pi - np.pi
    best_x, best_w = None, -np.inf
    for x0 in starts:
        res = minimize(lambda x: -f(x)[0], x0, method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-12,
                                                                              "maxiter": 4000})
        if -res.fun > best_w:
            best_w, best_x = -res.fun, _wrap(res.x)
    return {"thetas": np.concatenate([[THETA_FIXED], best_x]), "w": float(best_w)}


def paper_reference(a: float, b: float) -> dict | None:
    """The Fig. 14 configuration the paper reports for semi-axes (a, b) in metres, or None."""
    for (pa, pb), ref in PAPER_FIG14.items():
        if abs(pa - a) < 1e-9 and abs(pb - b) < 1e-9:
            return ref
    return None


@register("stability-ga", StabilityGAParams)
def plan_stability_ga(p: StabilityGAParams) -> Grasp:
    """Contact angles on an ellipse maximising w = sqrt(det(G G^T)) by a genetic algorithm (paper 002)."""
    ga = run_ga(p)
    th = ga["thetas"]
    pts = ellipse_points(th, p.a, p.b, p.angle)
    nrm = ellipse_inward_normals(th, p.a, p.b, p.angle)
    quality = quality_indices(pts, nrm, p.mu, length_scale=max(p.a, p.b))
    quality["w"] = ga["w"] if p.objective == "normalised" else quality["w"]
    extra = {"thetas": th, "w": ga["w"], "objective": p.objective, "angle": p.angle, "history": ga["history"]}
    ref = paper_reference(p.a, p.b)
    if ref is not None:
        paper_pts = ellipse_points(np.array([ref["thetas"]]), p.a, p.b, p.angle)
        extra["paper_thetas"] = ref["thetas"]
        extra["paper_w"] = ref["w"]
        extra["w_of_paper_thetas"] = float(batch_w(paper_pts, normalise=p.objective == "normalised")[0])
    return Grasp("stability-ga", pts, nrm, np.eye(4), quality, extra)
