"""Grasp matrix, stability coefficient and Q1/Q2/Q3 (papers 002 and 003), Q3 checked against LPs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from graspprim.planners.errors import PlannerError
from graspprim.planners.quality import (
    grasp_matrix,
    is_force_closure,
    primitive_wrenches,
    q1_min_singular_value,
    q3_epsilon,
    quality_indices,
    stability_coefficient,
)


def _square(radius=0.05, phase=np.pi / 4):
    th = phase + np.arange(4) * np.pi / 2
    r = np.c_[np.cos(th), np.sin(th), np.zeros(4)] * radius
    return r, -r / radius


def _ray_distance(W: np.ndarray, u: np.ndarray) -> float:
    """LP: the largest t with t u in conv(W) (independent of qhull)."""
    k = len(W)
    c = np.zeros(k + 1)
    c[-1] = -1.0
    A_eq = np.vstack([np.hstack([W.T, -u[:, None]]), np.r_[np.ones(k), 0.0]])
    b_eq = np.r_[np.zeros(6), 1.0]
    res = linprog(c, A_eq=A_eq, b_eq=b_eq, bounds=[(0, None)] * k + [(None, None)], method="highs")
    return float(res.x[-1]) if res.success else 0.0


def test_grasp_matrix_blocks_follow_eqs_15_16():
    """Column block i is [I; skew(r_i)] so that G f = (sum f, sum r x f)."""
    r = np.array([[0.1, 0.2, 0.3], [-0.3, 0.1, 0.0]])
    G = grasp_matrix(r)
    assert G.shape == (6, 6)
    f = np.array([1.0, -2.0, 0.5, 0.3, 0.2, -1.0])
    wrench = G @ f
    assert np.allclose(wrench[:3], f[:3] + f[3:])
    assert np.allclose(wrench[3:], np.cross(r[0], f[:3]) + np.cross(r[1], f[3:]))


def test_w_is_one_for_four_contacts_ninety_degrees_apart_and_scale_free():
    r, _ = _square()
    assert stability_coefficient(r) == pytest.approx(1.0, abs=1e-12)
    assert stability_coefficient(r * 7.0) == pytest.approx(1.0, abs=1e-12)


def test_w_bounded_and_drops_when_contacts_cluster():
    rng = np.random.default_rng(2345)
    for _ in range(200):
        th = rng.uniform(-np.pi, np.pi, 4)
        r = np.c_[np.cos(th), np.sin(th), np.zeros(4)] * rng.uniform(0.01, 0.2, (4, 1))
        assert 0.0 <= stability_coefficient(r) <= 1.0 + 1e-12
    th = np.deg2rad([40.0, 45.0, 50.0, 55.0])
    clustered = np.c_[np.cos(th), np.sin(th), np.zeros(4)]
    assert stability_coefficient(clustered) < 0.1


def test_raw_w_is_eq_14():
    r, _ = _square(0.05)
    G = grasp_matrix(r)
    assert stability_coefficient(r, normalise=False) == pytest.approx(np.sqrt(np.linalg.det(G @ G.T)))


def test_q1_is_smallest_singular_value():
    r, _ = _square(1.0)
    G = grasp_matrix(r)
    assert q1_min_singular_value(r) == pytest.approx(np.linalg.svd(G, compute_uv=False).min())


@pytest.mark.parametrize("mu", [0.3, 0.6, 1.0])
def test_q3_matches_lp_ray_distances(mu):
    """eps <= LP distance to the hull boundary along any ray, and their minimum over rays equals eps."""
    rng = np.random.default_rng(2345)
    th = np.array([0.3, 2.3, 4.1])
    r = np.c_[np.cos(th), 0.8 * np.sin(th), [0.1, -0.05, 0.0]]
    n = -r / np.linalg.norm(r, axis=1, keepdims=True)
    W = primitive_wrenches(r, n, mu, 8)
    eps = q3_epsilon(r, n, mu, 8)
    assert eps > 0
    dirs = rng.normal(size=(60, 6))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    rho = np.array([_ray_distance(W, u) for u in dirs])
    assert np.all(rho >= eps - 1e-7)
    f = lambda x: _ray_distance(W, x / np.linalg.norm(x))  # noqa: E731
    best = min(minimize(f, dirs[i], method="Nelder-Mead", options={"maxiter": 600}).fun for i in np.argsort(rho)[:3])
    assert best == pytest.approx(eps, rel=0.03)


def test_force_closure_agrees_with_lp_feasibility():
    """Origin strictly inside conv(W) iff an LP finds lambda >= 0.01 (normalised) with W^T lambda = 0."""
    rng = np.random.default_rng(7)
    for _ in range(15):
        th = rng.uniform(0, 2 * np.pi, 3)
        r = np.c_[np.cos(th), np.sin(th), rng.normal(0, 0.2, 3)]
        n = -r / np.linalg.norm(r, axis=1, keepdims=True)
        mu = rng.uniform(0.1, 0.8)
        W = primitive_wrenches(r, n, mu, 8)
        k = len(W)
        res = linprog(np.zeros(k), A_eq=np.vstack([W.T, np.ones(k)]), b_eq=np.r_[np.zeros(6), 1.0],
                      bounds=[(1e-4, None)] * k, method="highs")
        lp_closure = res.success and np.linalg.matrix_rank(W) == 6
        assert is_force_closure(r, n, mu) == lp_closure


def test_frictionless_two_finger_grasp_is_not_force_closure():
    r = np.array([[0.05, 0, 0], [-0.05, 0, 0]])
    n = np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    assert q3_epsilon(r, n, 0.0) == 0.0
    assert not quality_indices(r, n, 0.0)["force_closure"]


def test_bad_shapes_raise_planner_error():
    with pytest.raises(PlannerError, match=r"shape \(k, 3\)"):
        grasp_matrix(np.zeros((3, 2)))
    with pytest.raises(PlannerError, match="n_edges"):
        primitive_wrenches(np.zeros((1, 3)), [[0, 0, 1.0]], 0.5, n_edges=2)
