"""Closed-loop planar biped: base equality at every step, QP forces against MuJoCo's."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.config import load_scenario
from wbc.metrics_contact import contact_forces_world
from wbc.resources import data_root
from wbc.scenario import run

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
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
    from wbc.mjcf import load_robot_model
    from wbc.push_sweep import lip_bound

    model = load_robot_model(ROOT / "robots" / "planar_biped" / "planar_biped.xml")
    q = model.keyframe("stand")
    for direction in (1.0, -1.0):
        bound, omega, d = lip_bound(model, q, direction)
        assert d == pytest.approx(0.115, abs=1e-9)
        assert omega == pytest.approx(np.sqrt(9.81 / 0.94725291), rel=1e-6)
        assert bound == pytest.approx(model.mass * omega * 0.115, rel=1e-9)


FOOT_LIFT = ROOT / "scenarios" / "biped_foot_lift.yaml"


def test_release_ramp_bounds_the_torque_jump():
    """At the end of the release ramp the torque jump is within the documented bound.

    The bound (wbc.tasks.point_contact): a released contact loses at most fz_max · dt / duration of
    normal force per step, so |Δτ| ≤ Σ_c ‖S J_cᵀ‖ · fz_max · dt / duration over the released
    contacts, plus the step-to-step change the motion itself causes (measured before the
    ramp starts). Without the ramp the whole ~70 N rear-foot load would vanish in one step.
    """
    scenario = load_scenario(FOOT_LIFT, duration=2.32)
    ctrl = scenario.controller
    released = [t for t in ctrl.tasks if getattr(t, "release_at", None) is not None]
    assert len(released) == 2
    release_end = released[0].release_at + released[0].release_duration
    log = {"t": [], "tau": [], "bound": [], "fz": []}

    def hook(t, plant, controller, out):
        m = controller.model
        bound = 0.0
        for task in released:
            J = m.frame_jacobian(task.frame)[:3]
            bound += np.linalg.norm(J[:, m.actuated].T, 2) * (
                task.fz_max_nominal * controller.dt / task.release_duration)
        log["t"].append(t)
        log["tau"].append(out.tau.copy())
        log["bound"].append(bound)
        log["fz"].append(sum(out.solution.x[controller.layout.force(task.contact.name)][2]
                             for task in released))

    result = run(scenario, on_step=hook)
    assert result.metrics["solver.failures"] == 0
    t, tau = np.array(log["t"]), np.array(log["tau"])
    jump = np.r_[0.0, np.max(np.abs(np.diff(tau, axis=0)), axis=1)]
    quiet = np.max(jump[(t > 1.9) & (t < 2.0)])  # the motion's own step-to-step change
    at_switch = np.argmin(np.abs(t - release_end))
    window = (t >= release_end - 0.01) & (t <= release_end + 0.01)
    assert np.max(jump[window]) <= log["bound"][at_switch] + quiet
    assert log["fz"][np.argmin(np.abs(t - 2.0))] > 30.0  # the rear foot carried load
    assert abs(log["fz"][-1]) < 1e-6  # and none after the switch
