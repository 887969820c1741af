"""Paper 002 Sec. 4.1 / 5.1: dynamic-window local planner with the global-path error term (eq. 13).

Scenario (Fig. 16): start (0.1, -0.19) m, goal (6.5, -1.45) m, limits of Table 5, an 8-connected A* global
path on an occupancy grid with box obstacles (the paper's map is not published; ours is a corridor with
offset obstacles that makes the global path zig-zag). Both planners share the classic DWA objective
(heading to a look-ahead point on the global path, obstacle clearance, forward speed); the paper's variant
adds J_error = gamma (e_1 + e_2 + e_3 + e_4) (eq. 13): five points L_0..L_4 equally spaced by arc length on
each candidate trajectory (L_0 = robot) are matched to H_0..H_4 on the global path, H_0 the closest path
point and |H_k H_k+1| = |L_k L_k+1|; e_k = |L_k - H_k|. The score reported is the cumulative error: the
running sum over the executed trajectory of the distance to the global path (Fig. 16b).
"""

from __future__ import annotations

import dataclasses
import heapq
import math

import numpy as np
from scipy.ndimage import distance_transform_edt

from graspprim.planners.errors import PlannerError
from graspprim.planners.params import PlannerParams, check_range

START = (0.1, -0.19)
GOAL = (6.5, -1.45)


@dataclasses.dataclass(frozen=True)
class DWAParams(PlannerParams):
    """Limits (Table 5) and cost weights."""

    v_max: float = 0.5  # m/s
    v_min: float = 0.0
    w_max: float = 3.0  # rad/s
    w_min: float = -3.0
    acc_v_max: float = 0.5  # m/s^2
    acc_v_min: float = -2.0
    acc_w_max: float = 3.0  # rad/s^2
    acc_w_min: float = -4.0
    dt: float = 0.1  # s
    horizon: float = 2.0  # s, trajectory prediction
    heading_weight: float = 1.0
    clearance_weight: float = 0.2
    velocity_weight: float = 1.0
    gamma: float = 2.0  # weight of the error term (eq. 13)
    lookahead: float = 1.0  # m along the global path
    robot_radius: float = 0.2  # m
    resolution: float = 0.05  # m per grid cell

    def __post_init__(self) -> None:
        check_range("v_max", self.v_max, 0.0, 10.0, low_open=True)
        check_range("w_max", self.w_max, 0.0, 20.0, low_open=True)
        check_range("dt", self.dt, 0.0, 1.0, low_open=True)
        check_range("horizon", self.horizon, self.dt, 20.0)
        check_range("gamma", self.gamma, 0.0, 1e3)
        check_range("lookahead", self.lookahead, 0.0, 10.0, low_open=True)
        check_range("robot_radius", self.robot_radius, 0.0, 2.0)
        check_range("resolution", self.resolution, 0.005, 1.0)


class OccupancyGrid:
    """Boolean grid over [x0, x1] x [y0, y1] with ``res`` m cells; obstacles are axis-aligned boxes."""

    def __init__(self, bounds=(-0.5, 7.2, -3.0, 1.5), res=0.05, boxes=None) -> None:
        self.x0, self.x1, self.y0, self.y1 = bounds
        self.res = res
        self.nx, self.ny = int(round((self.x1 - self.x0) / res)), int(round((self.y1 - self.y0) / res))
        self.occ = np.zeros((self.nx, self.ny), dtype=bool)
        self.occ[[0, -1], :] = True
        self.occ[:, [0, -1]] = True
        self.boxes = list(boxes if boxes is not None else default_obstacles())
        for bx0, by0, bx1, by1 in self.boxes:
            i0, j0 = self.index(bx0, by0)
            i1, j1 = self.index(bx1, by1)
            self.occ[max(i0, 0) : i1 + 1, max(j0, 0) : j1 + 1] = True
        self.dist = distance_transform_edt(~self.occ) * res  # m to the nearest obstacle cell

    def index(self, x, y):
        """Cell indices of world point(s) (m), clipped to the grid."""
        i = np.clip(np.floor((np.asarray(x) - self.x0) / self.res).astype(int), 0, self.nx - 1)
        j = np.clip(np.floor((np.asarray(y) - self.y0) / self.res).astype(int), 0, self.ny - 1)
        return i, j

    def centre(self, i, j) -> np.ndarray:
        return np.array([self.x0 + (i + 0.5) * self.res, self.y0 + (j + 0.5) * self.res])

    def clearance(self, x, y) -> np.ndarray:
        """Distance (m) to the nearest obstacle at world point(s)."""
        return self.dist[self.index(x, y)]


def default_obstacles() -> list[tuple[float, float, float, float]]:
    """Boxes (x0, y0, x1, y1) (m) forcing a zig-zag path between START and GOAL."""
    return [(1.2, -3.0, 1.6, -0.9), (2.6, -0.3, 3.0, 1.5), (4.0, -3.0, 4.4, -1.0), (5.3, -0.7, 5.7, 1.5)]


def astar(grid: OccupancyGrid, start, goal, inflate: float) -> np.ndarray:
    """8-connected A* on ``grid`` with obstacles inflated by ``inflate`` m; returns the path (n, 2) (m).

    Raises:
        PlannerError: start or goal blocked, or no path.
    """
    free = grid.dist > inflate
    s, g = tuple(int(v) for v in grid.index(*start)), tuple(int(v) for v in grid.index(*goal))
    for name, c in (("start", s), ("goal", g)):
        if not free[c]:
            raise PlannerError(f"{name} cell {c} is inside an (inflated) obstacle")
    moves = [(di, dj, math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]
    h = lambda c: math.hypot(c[0] - g[0], c[1] - g[1])  # noqa: E731
    openq, came, cost = [(h(s), s)], {s: None}, {s: 0.0}
    while openq:
        _, c = heapq.heappop(openq)
        if c == g:
            break
        for di, dj, w in moves:
            n = (c[0] + di, c[1] + dj)
            if not (0 <= n[0] < grid.nx and 0 <= n[1] < grid.ny) or not free[n]:
                continue
            nc = cost[c] + w
            if nc < cost.get(n, math.inf):
                cost[n], came[n] = nc, c
                heapq.heappush(openq, (nc + h(n), n))
    if g not in came:
        raise PlannerError("A*: no global path between start and goal")
    path, c = [], g
    while c is not None:
        path.append(grid.centre(*c))
        c = came[c]
    path = np.array(path[::-1])
    path[0], path[-1] = start, goal
    return path


def _arc_positions(path: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])


def _interp(path: np.ndarray, s_path: np.ndarray, s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, s_path[-1])
    return np.stack([np.interp(s, s_path, path[:, 0]), np.interp(s, s_path, path[:, 1])], axis=-1)


def distance_to_path(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance (m) of points (n, 2) to the polyline ``path`` (k, 2)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(np.einsum("nkd,kd->nk", points[:, None] - a[None], ab) / np.maximum((ab**2).sum(1), 1e-12), 0, 1)
    proj = a[None] + t[..., None] * ab[None]
    return np.min(np.linalg.norm(points[:, None] - proj, axis=-1), axis=1)


def run_dwa(p: DWAParams, use_error_term: bool, grid: OccupancyGrid | None = None,
            path: np.ndarray | None = None, max_steps: int = 800) -> dict:
    """Drive from START to GOAL with DWA (``use_error_term`` adds eq. 13). Returns the executed trajectory
    (n, 2), the per-step distance to the global path, its cumulative sum and whether the goal was reached."""
    grid = grid or OccupancyGrid(res=p.resolution)
    path = astar(grid, START, GOAL, p.robot_radius + 0.1) if path is None else path
    s_path = _arc_positions(path)
    x, y = START
    yaw = math.atan2(path[min(5, len(path) - 1), 1] - y, path[min(5, len(path) - 1), 0] - x)
    v = w = 0.0
    n_pred = int(round(p.horizon / p.dt))
    traj, reached = [(x, y)], False
    for _ in range(max_steps):
        vs = np.linspace(max(p.v_min, v + p.acc_v_min * p.dt), min(p.v_max, v + p.acc_v_max * p.dt), 7)
        ws = np.linspace(max(p.w_min, w + p.acc_w_min * p.dt), min(p.w_max, w + p.acc_w_max * p.dt), 21)
        V, W = (a.ravel() for a in np.meshgrid(vs, ws))
        k = np.arange(1, n_pred + 1) * p.dt
        th = yaw + W[:, None] * k[None]
        dx = V[:, None] * np.cos(th) * p.dt
        dy = V[:, None] * np.sin(th) * p.dt
        px, py = x + np.cumsum(dx, axis=1), y + np.cumsum(dy, axis=1)
        clear = grid.clearance(px, py).min(axis=1)
        ok = clear > p.robot_radius
        # progress along the global path: closest point to the robot, then the look-ahead target
        s0 = s_path[int(np.argmin(np.linalg.norm(path - [x, y], axis=1)))]
        target = _interp(path, s_path, np.array([s0 + p.lookahead]))[0]
        ang = np.arctan2(target[1] - py[:, -1], target[0] - px[:, -1]) - th[:, -1]
        heading = np.abs(np.arctan2(np.sin(ang), np.cos(ang))) / math.pi
        cost = p.heading_weight * heading + p.clearance_weight / np.maximum(clear, 1e-3) * 0.1 \
            + p.velocity_weight * (p.v_max - V) / p.v_max
        if use_error_term:
            pts = np.stack([np.concatenate([[x] * len(V)]), np.concatenate([[y] * len(V)])], 1)
            L = np.concatenate([pts[:, None], np.stack([px, py], -1)], axis=1)  # (c, n+1, 2)
            seg = np.linalg.norm(np.diff(L, axis=1), axis=-1)
            s_loc = np.concatenate([np.zeros((len(V), 1)), np.cumsum(seg, axis=1)], axis=1)
            picks = s_loc[:, -1:] * np.linspace(0.0, 1.0, 5)[None]  # arc length of L_0..L_4
            Lk = np.stack([np.stack([np.interp(picks[c], s_loc[c], L[c, :, 0]),
                                     np.interp(picks[c], s_loc[c], L[c, :, 1])], -1) for c in range(len(V))])
            Hk = _interp(path, s_path, s0 + picks)
            cost = cost + p.gamma * np.linalg.norm(Lk[:, 1:] - Hk[:, 1:], axis=-1).sum(axis=1)
        if not np.any(ok):
            v, w = 0.0, p.w_max  # rotate in place to escape
        else:
            best = int(np.argmin(np.where(ok, cost, np.inf)))
            v, w = float(V[best]), float(W[best])
        yaw += w * p.dt
        x, y = x + v * math.cos(yaw) * p.dt, y + v * math.sin(yaw) * p.dt
        traj.append((x, y))
        if math.hypot(x - GOAL[0], y - GOAL[1]) < 0.15:
            reached = True
            break
    traj = np.array(traj)
    err = distance_to_path(traj, path)
    return {"trajectory": traj, "error": err, "cumulative_error": np.cumsum(err) * p.dt,
            "reached_goal": reached, "steps": len(traj) - 1, "global_path": path}


def compare_dwa(p: DWAParams = DWAParams()) -> dict:
    """Plain DWA vs DWA with the error term on the paper's scenario (shared grid and A* path)."""
    grid = OccupancyGrid(res=p.resolution)
    path = astar(grid, START, GOAL, p.robot_radius + 0.1)
    plain = run_dwa(p, False, grid, path)
    ours = run_dwa(p, True, grid, path)
    return {"plain": plain, "error_term": ours, "global_path": path, "grid": grid}


def summarize(result: dict) -> dict:
    """JSON-ready numbers of :func:`compare_dwa`: cumulative error (m s), mean error (m), steps, reached."""
    out = {}
    for key in ("plain", "error_term"):
        r = result[key]
        out[key] = {"cumulative_error_m_s": float(r["cumulative_error"][-1]), "mean_error_m": float(r["error"].mean()),
                    "max_error_m": float(r["error"].max()), "steps": r["steps"], "reached_goal": r["reached_goal"]}
    out["start"], out["goal"] = list(START), list(GOAL)
    return out


def plot_dwa(result: dict, out_dir) -> list:
    """Fig. 16: (a) trajectories over the map with the A* path, (b) cumulative error over time."""
    from graspprim.planners.plotting import pyplot, save

    plt = pyplot()
    grid = result["grid"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    a1.imshow(grid.occ.T, origin="lower", extent=(grid.x0, grid.x1, grid.y0, grid.y1), cmap="Greys")
    a1.plot(*result["global_path"].T, "b-", label="A* route")
    a1.plot(*result["plain"]["trajectory"].T, "r--", label="DWA")
    a1.plot(*result["error_term"]["trajectory"].T, "c--", label="DWA + error term")
    a1.legend(fontsize=7)
    a1.set(xlabel="x (m)", ylabel="y (m)", title="Fig. 16a")
    for key, lab in (("plain", "DWA"), ("error_term", "DWA + error term")):
        ce = result[key]["cumulative_error"]
        a2.plot(np.arange(len(ce)) * 0.1, ce, label=lab)
    a2.set(xlabel="t (s)", ylabel="cumulative error (m s)", title="Fig. 16b")
    a2.legend(fontsize=7)
    return [save(fig, out_dir, "dwa_fig16.png")]
