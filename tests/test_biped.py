"""Closed-loop planar biped: base equality at every step, QP forces against MuJoCo's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wbc.config import load_scenario
from wbc.metrics_contact import contact_forces_world
from wbc.scenario import run

ROOT = Path(__file__).resolve().parents[1]
STAND = ROOT / "scenarios" / "biped_stand.yaml"
SITES = ["left_heel", "left_toe", "right_heel", "right_toe"]

pytestmark = pytest.mark.slow


def _stand_run(formulation: str, duration: float):
    scenario = load_scenario(STAND, formulation=formulation, duration=duration)
    if formulation == "weighted":
        # ProxSuite's default eps_abs = 1e-8 applies to its equilibrated problem: the base rows
        # (units N, entries ~ 10) then hold to ~1e-7 N only; 1e-10 brings them below 1e-8 N
        scenario.controller.formulation.solver.tolerance = 1e-10
    ctrl = scenario.controller
    layout = ctrl.layout
    unactuated = np.setdiff1d(np.arange(scenario.model.nv), scenario.model.actuated)
    log = {"residual": [], "qp": [], "mj": [], "t": []}

    def hook(t, plant, controller, out):
        model = controller.model
        x = out.solution.x
        assert out.solution is not None and x is not None, out.status
        gen = model.M @ x[layout.dv] + model.h
        for c in layout.contacts:
            gen -= model.frame_jacobian(c.frame)[:3].T @ x[layout.force(c.name)]
        log["residual"].append(float(np.max(np.abs(gen[unactuated]))))
        log["t"].append(t)
        log["qp"].append(np.array([x[layout.force(s)] for s in SITES]))
        forces = contact_forces_world(plant, [f"{s}_geom" for s in SITES])
        log["mj"].append(np.array([forces.get(f"{s}_geom", (np.zeros(3), 0))[0]
                                   for s in SITES]))

    result = run(scenario, on_step=hook)
    return result, {k: np.array(v) for k, v in log.items()}


@pytest.fixture(scope="module", params=["weighted", "hierarchical"])
def stand(request):
    return request.param, *_stand_run(request.param, 3.0)


def test_base_equality_every_step(stand):
    """M_u v̇ + h_u = J_{c,u}ᵀ f on the unactuated rows at every solved step (≤ 1e-8)."""
    formulation, result, log = stand
    assert result.metrics["solver.failures"] == 0
    assert len(log["residual"]) == result.steps
    assert np.max(log["residual"]) <= 1e-8, formulation


def test_qp_forces_match_mujoco_in_quiet_standing(stand):
    """After settling, the QP's forces equal MuJoCo's within 2 %.

    Normal forces per contact point; tangential forces per foot (heel + toe): the split of the
    tangential force between two points of one rigid foot is statically indeterminate, so only
    the foot's total is physical.
    """
    formulation, _, log = stand
    sel = log["t"] >= 2.0
    qp, mj = log["qp"][sel].mean(axis=0), log["mj"][sel].mean(axis=0)
    weight = qp[:, 2].sum()
    assert weight == pytest.approx(14.2248 * 9.81, rel=1e-3)
    np.testing.assert_allclose(mj[:, 2], qp[:, 2], rtol=0.02, err_msg=formulation)
    for foot in (slice(0, 2), slice(2, 4)):
        assert abs(mj[foot, 0].sum() - qp[foot, 0].sum()) <= 0.02 * weight / 4
    # per step too, not only on average
    err = np.abs(log["mj"][sel][:, :, 2] - log["qp"][sel][:, :, 2]) / log["qp"][sel][:, :, 2]
    assert np.max(err) <= 0.02, formulation


def test_lip_bound_closed_form():
    """m ω d at the stand keyframe: CoM over the middle of the 0.23 m feet, d = 0.115 m."""
    from wbc.model import RobotModel
    from wbc.push_sweep import lip_bound

    model = RobotModel.from_mjcf(ROOT / "robots" / "planar_biped" / "planar_biped.xml")
    q = model.keyframe("stand")
    for direction in (1.0, -1.0):
        bound, omega, d = lip_bound(model, q, direction)
        assert d == pytest.approx(0.115, abs=1e-9)
        assert omega == pytest.approx(np.sqrt(9.81 / 0.94725291), rel=1e-6)
        assert bound == pytest.approx(model.mass * omega * 0.115, rel=1e-9)
