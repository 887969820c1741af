"""Paper 002 Fig. 14: the GA against a deterministic multi-start optimum and the paper's configuration."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from graspprim.planners.cli import app
from graspprim.planners.errors import PlannerParamsError, UnknownPlannerError
from graspprim.planners.quality import stability_coefficient
from graspprim.planners.registry import get_planner, list_planners
from graspprim.planners.stability_ga import StabilityGAParams, batch_w, ellipse_points, multistart_optimum, run_ga


@pytest.mark.parametrize("a,b,objective", [(0.1, 0.04, "raw"), (0.05, 0.04, "raw"), (0.1, 0.04, "normalised")])
def test_ga_within_one_percent_of_multistart(a, b, objective):
    p = StabilityGAParams(a=a, b=b, objective=objective, seed=3)
    ga, ref = run_ga(p), multistart_optimum(p, n_starts=16)
    assert ga["w"] >= 0.99 * ref["w"]
    assert ga["thetas"][0] == pytest.approx(np.pi / 4)


def test_batch_w_matches_quality_module():
    th = np.array([[0.785, -0.77, -2.317, 2.396]])
    pts = ellipse_points(th, 0.1, 0.04)
    assert batch_w(pts)[0] == pytest.approx(stability_coefficient(pts[0]), rel=1e-10)
    assert batch_w(pts, normalise=False)[0] == pytest.approx(stability_coefficient(pts[0], normalise=False), rel=1e-9)


@pytest.mark.parametrize("a", [0.1, 0.05])
def test_normalised_optimum_is_the_papers_configuration(a):
    """With the documented normalisation the optimum is +-pi/4, +-3pi/4 for both ellipses, as in Fig. 14."""
    g = run_ga(StabilityGAParams(a=a, b=0.04, seed=1))
    paper = np.sort([0.785, -0.77, -2.317, 2.396])
    assert np.allclose(np.sort(g["thetas"]), paper, atol=0.05)
    assert g["w"] > 0.999


def test_cli_json_and_param_errors():
    out = CliRunner().invoke(app, ["stability-ga", "--a", "0.1", "--b", "0.04", "--contacts", "4", "--seed", "2",
                                   "--json"])
    assert out.exit_code == 0, out.output
    d = json.loads(out.output)
    assert len(d["thetas"]) == 4 and 0 <= d["w"] <= 1
    with pytest.raises(PlannerParamsError, match="contacts"):
        StabilityGAParams(contacts=1)
    with pytest.raises(PlannerParamsError, match="objective"):
        StabilityGAParams(objective="best")


def test_registry_lists_names_on_unknown():
    assert {"three-finger", "flat-object", "stability-ga", "floating-visual"} <= set(list_planners())
    with pytest.raises(UnknownPlannerError, match="available planners: .*flat-object"):
        get_planner("four-finger")


def test_public_api_names_resolve():
    import graspprim.planners as planners

    missing = [name for name in planners.__all__ if not hasattr(planners, name)]
    assert missing == []
