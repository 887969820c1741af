"""Paper 002: soft-finger models (eqs. 1-12, Table 1) and DWA with the global-path error term (eq. 13)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from graspprim.planners import soft_finger as sf
from graspprim.planners.cli import app
from graspprim.planners.dwa import GOAL, START, DWAParams, OccupancyGrid, astar, compare_dwa
from graspprim.planners.errors import PlannerParamsError


@pytest.mark.parametrize("shore,E", [(30, 1.1468), (50, 2.4661), (70, 5.5445)])
def test_eq1_reproduces_table1(shore, E):
    assert sf.young_modulus_mpa(shore) == pytest.approx(E, abs=5e-5)


def test_bending_and_force_fits_at_given_pressure():
    assert sf.bending_angle_deg(30, 50.0) == pytest.approx(3.13366 * 50 + 3.08763)
    assert sf.bending_angle_deg(70, 50.0, "fea") == pytest.approx(0.51338 * 50 + 1.105)
    assert sf.fingertip_force_n(30, 60.0) == pytest.approx(0.00926 * 60 - 0.06067)
    # softer fingers bend more and push harder at the same pressure (Sec. 3.2)
    assert sf.fingertip_force_n(30, 80) > sf.fingertip_force_n(50, 80) > sf.fingertip_force_n(70, 80)
    with pytest.raises(PlannerParamsError, match="shore"):
        sf.fingertip_force_n(40, 10.0)
    with pytest.raises(PlannerParamsError, match="pressure_kpa"):
        sf.bending_angle_deg(30, 500.0)


def test_tip_arc_eq12():
    s = 0.088
    assert np.allclose(sf.fingertip_position(0.0, s), [0.0, -s], atol=1e-9)  # straight finger
    assert np.allclose(sf.fingertip_position(math.pi, s), [-2 * s / math.pi, 0.0], atol=1e-9)  # half circle
    tr = sf.tip_trajectory(s)
    R = s / np.linspace(1e-9, math.pi, len(tr))[1:]
    # every tip lies on its own circle of radius R centred at (-R, 0)
    assert np.allclose(np.hypot(tr[1:, 0] + R, tr[1:, 1]), R, rtol=1e-9)


@pytest.fixture(scope="module")
def dwa_result():
    return compare_dwa(DWAParams())


def test_error_term_reduces_cumulative_path_error(dwa_result):
    plain, ours = dwa_result["plain"], dwa_result["error_term"]
    assert plain["reached_goal"] and ours["reached_goal"]
    assert ours["cumulative_error"][-1] < plain["cumulative_error"][-1]


def test_astar_path_is_collision_free_and_connects_start_goal(dwa_result):
    grid = dwa_result["grid"]
    path = dwa_result["global_path"]
    assert np.allclose(path[0], START) and np.allclose(path[-1], GOAL)
    assert grid.clearance(path[1:-1, 0], path[1:-1, 1]).min() > 0.2
    blocked = OccupancyGrid(boxes=[(3.0, -3.0, 3.4, 1.5)])
    with pytest.raises(Exception, match="no global path"):
        astar(blocked, START, GOAL, 0.3)


def test_cli_soft_finger_and_dwa_params():
    out = CliRunner().invoke(app, ["soft-finger", "--json"])
    assert out.exit_code == 0
    assert json.loads(out.output)["shore"]["30"]["young_mpa"] == pytest.approx(1.1468, abs=5e-5)
    with pytest.raises(PlannerParamsError, match="gamma"):
        DWAParams(gamma=-1.0)
