"""Tracking when limits bind (the characteristic length, the limit margin, their scenarios).

References: a minimum-norm inverse kinematics of each scenario's path written here with
Pinocchio alone (it shows that the path is reachable within 80 % of the velocity limits, so
that a limit the controller touches is its own doing); closed forms of the metric; the kernel
against the Python path.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wbc.config import load_scenario
from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.formulations.base import SingularityDamping, length_scale, task_cost
from wbc.resources import shipped
from wbc.tasks.base import TaskContext, VariableLayout
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.limit_margin import LimitMarginTask, smooth_activation
from wbc.tasks.posture import PostureTask

SCENARIOS = shipped("scenarios")
sys.path.insert(0, str(shipped("benchmarks")))
import error_sharing  # noqa: E402  (benchmarks/error_sharing.py: the compromise's state)


def min_norm_ik_velocity_ratio(path: Path, task: str = "tool", dt: float = 1e-3,
                               gain: float = 50.0) -> np.ndarray:
    """max_t |q̇_j| / q̇max_j of q̇ = J⁺ (ẋ_d + k e) along the task's reference (world-aligned
    frame Jacobian, log-map orientation error), integrated with Pinocchio over the run."""
    scenario = load_scenario(path)
    model = scenario.model
    pm = model.pin_model
    pd = pm.createData()
    frame_task = next(t for t in scenario.controller.tasks if t.name == task)
    ref = frame_task.reference
    fid = pm.getFrameId(frame_task.frame)
    q = scenario.q0.copy()
    worst = np.zeros(pm.nv)
    for k in range(round(scenario.duration / dt)):
        t = k * dt
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
        p, R = ref.position.sample(t), ref.orientation.sample(t)
        oMf = pd.oMf[fid]
        error = np.concatenate([p.value - oMf.translation, pin.log3(R.rotation @ oMf.rotation.T)])
        dq = np.linalg.lstsq(J, np.concatenate([p.velocity, R.omega]) + gain * error,
                             rcond=None)[0]
        worst = np.maximum(worst, np.abs(dq) / model.v_max)
        q = pin.integrate(pm, q, dq * dt)
    return worst


@pytest.mark.parametrize("name", ["wam_pose_sequence", "wam_circle_horizontal"])
def test_the_scenario_paths_are_reachable_within_80_percent_of_the_velocity_limits(name):
    ratio = min_norm_ik_velocity_ratio(SCENARIOS / f"{name}.yaml")
    assert ratio.max() <= 0.80, np.round(ratio, 3)


# ------------------------------------------------------------------ the characteristic length
def compromise(wam, formulation: str, length: float, backend: str = "python"):
    """benchmarks/error_sharing.py's state: the WAM at `ready` asked for a tool acceleration
    (10 mm and 0.05 rad away, kp 400) that the box |v̇| ≤ 10 rad/s² cannot give (three joints
    at the box): (controller, tool, x)."""
    c, tool, out = error_sharing.compromise(wam, formulation, length, backend)
    assert out.ok, out.solution.status
    return c, tool, out.solution.x


def residuals(wam, tool: FramePoseTask, x: np.ndarray) -> tuple[float, float]:
    return error_sharing.tool_residuals(wam, tool, x[:7])


@pytest.mark.parametrize("length", [0.0, 0.3])
def test_weighted_qp_minimises_the_length_scaled_cost_checked_with_daqp(wam, length):
    """x of the weighted QP = the minimiser, by DAQP, of the cost written out from the module
    docstring: Λ = (J M⁻¹ Jᵀ)⁻¹, S = diag(1, 1, 1, s, s, s), s² = max(1, L² m̄ / ī)."""
    daqp = pytest.importorskip("daqp")
    c, tool, x = compromise(wam, "weighted", length)
    q0 = wam.keyframe("ready")
    wam.update(q0, np.zeros(7))
    ctx = TaskContext(wam, VariableLayout(7), 0.0, 1e-3)
    term = tool.compute(ctx)
    J = term.A
    Lam = np.linalg.inv(J @ np.linalg.inv(wam.M) @ J.T)
    s_sq = max(1.0, length**2 * np.mean(np.diag(Lam)[:3]) / np.mean(np.diag(Lam)[3:]))
    S = np.diag([1.0, 1.0, 1.0] + [np.sqrt(s_sq)] * 3)
    W = S @ Lam @ S
    posture = c.tasks[2].compute(ctx)
    H = tool.weight * J.T @ W @ J + c.tasks[2].weight * wam.M
    g = -tool.weight * J.T @ W @ term.b - c.tasks[2].weight * wam.M @ posture.b
    H = H + 1e-10 * np.max(np.diag(H)) * np.eye(7)
    box = np.full(7, 10.0)
    ref, _, status, _ = daqp.solve(H, g, np.eye(7), box, -box, np.zeros(7, dtype=np.int32))
    assert status == 1
    assert np.sum(np.abs(np.abs(ref) - 10.0) < 1e-6) >= 2  # the box binds
    np.testing.assert_allclose(x, ref, atol=1e-6)
    if length > 0:
        assert s_sq > 10.0  # at ready mean Λ_lin / mean Λ_ang ≈ 230 m⁻²: √(ī/m̄) ≈ 0.07 m < L


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_the_length_moves_the_unavoidable_error_from_orientation_to_position(wam, formulation):
    """Λ alone gives up orientation first (L ‖e_ang‖ several times ‖e_lin‖, in acceleration);
    with L = 0.3 m part of the error moves from orientation into position."""
    lin0, ang0 = residuals(wam, *compromise(wam, formulation, 0.0)[1:])
    lin, ang = residuals(wam, *compromise(wam, formulation, 0.3)[1:])
    assert 0.3 * ang0 > 5.0 * lin0       # Λ: the orientation takes the error (measured 6.8)
    assert ang < 0.8 * ang0 and lin > 1.5 * lin0  # measured: 0.69 and 2.3


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_the_kernel_scales_like_the_python_path(wam, formulation):
    pytest.importorskip("wbc.compiled._kernel")
    x_py = compromise(wam, formulation, 0.3, "python")[2]
    x_c = compromise(wam, formulation, 0.3, "compiled")[2]
    # the hierarchy's Python levels stop at ProxSuite's tolerance (a joint 2.4e-4 inside the
    # box); the kernel's active-set steps land on it
    np.testing.assert_allclose(x_c, x_py, atol=1e-7 if formulation == "weighted" else 1e-3)
    x_unscaled = compromise(wam, formulation, 0.0, "compiled")[2]
    assert np.max(np.abs(x_c - x_unscaled)) > 1.0  # and the length changes the kernel's x


def test_length_scale_leaves_orientation_only_and_zero_length_tasks_alone(wam):
    q0 = wam.keyframe("ready")
    wam.update(q0, np.zeros(7))
    layout = VariableLayout(7)
    ctx = TaskContext(wam, layout, 0.0, 1e-3)
    for task in (FrameOrientationTask("o", "ee", characteristic_length=0.3),
                 FramePoseTask("p", "ee", characteristic_length=0.0)):
        task.initialize(wam, q0)
        term = task.compute(ctx)
        assert length_scale(task, np.ones(term.rows)) is None
        cost = task_cost(wam, layout, task, term, "dynamic", SingularityDamping())
        # Λ (to the floor δ of base.residual_weight, amplified by Λ's conditioning)
        np.testing.assert_allclose(cost.W, np.linalg.inv(term.A @ wam.M_inv @ term.A.T),
                                   rtol=1e-4)
    with pytest.raises(ValueError, match="characteristic_length"):
        FramePoseTask("p", "ee", characteristic_length=-1.0)


# ------------------------------------------------------------------ the limit margin
def margin_term(wam, q, v, **kw):
    task = LimitMarginTask("margin", **kw)
    task.initialize(wam, wam.keyframe("ready"))
    wam.update(q, v)
    return task.compute(TaskContext(wam, VariableLayout(7), 0.0, 1e-3))


def test_the_margin_is_absent_inside_its_bands_and_continuous_at_their_edges(wam):
    q = wam.keyframe("ready")
    vmax = wam.v_max[wam.actuated]
    term = margin_term(wam, q, 0.59 * vmax)
    assert term.rows == 14 and not np.any(term.A) and not np.any(term.b)
    edge = margin_term(wam, q, 0.6 * vmax * (1 + 1e-6))
    assert np.max(np.abs(edge.A)) < 1e-10 and np.max(np.abs(edge.b)) < 1e-10
    full = margin_term(wam, q, vmax)
    np.testing.assert_allclose(np.diag(full.A[:7, :7]), 1.0)
    np.testing.assert_allclose(full.b[:7], -20.0 * 0.4 * vmax)  # back towards 60 %
    assert not np.any(full.A[7:])  # ready is far from every position limit
    # position: 1 % of the range from q_max (band 5 %): pushed back, partly faded in
    j = 3
    q_near = q.copy()
    q_near[j] = wam.q_max[j] - 0.01 * (wam.q_max[j] - wam.q_min[j])
    near = margin_term(wam, q_near, np.zeros(7))
    a = smooth_activation(np.array(0.8))
    assert near.A[7 + j, j] == pytest.approx(a)
    assert near.b[7 + j] / a == pytest.approx(-100.0 * 0.04 * (wam.q_max[j] - wam.q_min[j]))


def test_smooth_activation_is_c1():
    u = np.linspace(-0.5, 1.5, 2001)
    a = smooth_activation(u)
    assert a[0] == 0.0 and a[-1] == 1.0
    slope = np.diff(a) / np.diff(u)
    assert np.max(np.abs(np.diff(slope))) < 1e-2  # no jump in the slope


def test_the_analytic_osc_ignores_the_margin(wam):
    tasks = [LimitMarginTask("margin", level=2),
             FramePoseTask("tool", "ee", kp=400.0, kd=40.0, level=1),
             PostureTask("posture", kp=25.0, target="ready", level=2)]
    for backend in ("python", "compiled"):
        if backend == "compiled":
            pytest.importorskip("wbc.compiled._kernel")
        c = Controller(wam, tasks, make_formulation("osc"), dt=1e-3, backend=backend)
        c.initialize(wam.keyframe("ready"))
        v = 0.9 * wam.v_max  # the margin would act
        out = c.step(0.0, wam.keyframe("ready"), v)
        ref = Controller(wam, tasks[1:], make_formulation("osc"), dt=1e-3, backend=backend)
        ref.initialize(wam.keyframe("ready"))
        np.testing.assert_allclose(out.tau, ref.step(0.0, wam.keyframe("ready"), v).tau,
                                   atol=1e-12)


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_the_kernels_margin_gives_the_python_paths_torques(wam, formulation):
    """The default WAM stack (margin beside the posture) at a state where every velocity row
    and a position row are active: compiled and Python steps agree."""
    pytest.importorskip("wbc.compiled._kernel")
    q = wam.keyframe("ready").copy()
    q[3] = wam.q_max[3] - 0.02 * (wam.q_max[3] - wam.q_min[3])  # in J4's position margin
    v = 0.8 * wam.v_max * np.array([1, -1, 1, -0.5, 1, -1, 1])
    taus = []
    for backend in ("python", "compiled"):
        tasks = [LimitMarginTask("margin", level=2, weight=1e-2),
                 FramePoseTask("tool", "ee", kp=400.0, kd=40.0, level=1),
                 PostureTask("posture", kp=25.0, target="ready", level=2)]
        c = Controller(wam, tasks, make_formulation(formulation), dt=1e-3, backend=backend)
        c.initialize(wam.keyframe("ready"))
        assert c.path == backend
        out = c.step(0.0, q, v)
        assert out.ok
        taus.append(out.tau)
    np.testing.assert_allclose(taus[1], taus[0], rtol=1e-7, atol=1e-7)
