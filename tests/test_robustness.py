"""Robustness machinery: the frame tasks' integral action, per-joint plant friction, push sweep.

The integral term (wbc/tasks/frame.py) against its closed form, its anti-windup clamp and
its once-per-step advance; in closed loop on the WAM, a held tool pose under an unmodelled
2 kg payload: PD leaves the steady error m g / (Λ K_p), PID removes it.
"""


import numpy as np
import pytest

from wbc.config import ConfigError, load_scenario
from wbc.mjcf import load_robot_model
from wbc.push_sweep import lip_bound
from wbc.references import FixedOrientation, SetPoint
from wbc.resources import data_root
from wbc.scenario import run
from wbc.sim import Plant, PlantError
from wbc.tasks.base import TaskContext, VariableLayout
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.frame_position import FramePositionTask

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
DT = 1e-3


def context(wam, t: float) -> TaskContext:
    return TaskContext(wam, VariableLayout(wam.nv), t, DT, wam.h.copy())


def displaced_pose_task(wam, offset, rot_offset=(0.0, 0.0, 0.0), **kw):
    """A frame_pose task on ee whose target is displaced by (offset; rot_offset) [m; rad]."""
    import pinocchio as pin

    q = wam.keyframe("ready")
    task = FramePoseTask("t", "ee", **kw)
    task.initialize(wam, q)
    wam.update(q, np.zeros(7))
    p, R = wam.frame_position("ee").copy(), wam.frame_rotation("ee").copy()
    task.set_reference(PoseReference(SetPoint(p + np.asarray(offset)),
                                     FixedOrientation(pin.exp3(np.asarray(rot_offset)) @ R)))
    return task


def test_integral_term_closed_form(wam) -> None:
    """At a fixed state with error e: b_k − b_PD = clip((k+1) K_i e Δt, ±ν_max), A unchanged."""
    e = np.array([0.01, -0.02, 0.005, 0.02, -0.01, 0.03])
    ki = np.array([100.0, 200.0, 300.0, 50.0, 60.0, 70.0])
    limit = np.array([1e-2, 1e-2, 1e-2, 1e-3, 1e-2, 1e-2])
    pid = displaced_pose_task(wam, e[:3], e[3:], kp=400.0, ki=ki, integral_limit=limit)
    pd = displaced_pose_task(wam, e[:3], e[3:], kp=400.0)
    # the displaced orientation target gives log(R_d Rᵀ) = rot_offset exactly
    err, _, _ = pid.reference_errors(wam, 0.0)
    np.testing.assert_allclose(err, e, atol=1e-12)
    for k in range(12):
        t = k * DT
        term, ref = pid.compute(context(wam, t)), pd.compute(context(wam, t))
        np.testing.assert_array_equal(term.A, ref.A)
        expected = np.clip((k + 1) * ki * e * DT, -limit, limit)
        np.testing.assert_allclose(term.b - ref.b, expected, rtol=1e-12, atol=1e-15)
    # the slowest axis has not saturated, the clamped ones sit at ±ν_max
    assert np.all(np.abs(pid.integral_term) <= limit)
    assert pid.integral_term[3] == pytest.approx(limit[3])
    # evaluating the task again at the same control time does not integrate again
    before = pid.integral_term.copy()
    pid.compute(context(wam, 11 * DT))
    np.testing.assert_array_equal(pid.integral_term, before)
    pid.reset_integral()
    np.testing.assert_array_equal(pid.integral_term, 0.0)


def test_integral_in_task_frame_and_mask(wam) -> None:
    """ν integrates Σ R_tᵀ e (local axes); unselected axes keep ν = 0."""
    offset = np.array([0.01, 0.02, -0.03])
    q = wam.keyframe("ready")
    task = FramePositionTask("t", "ee", kp=100.0, ki=1000.0, integral_limit=100.0,
                             mask=[True, False, True], task_frame="local")
    task.initialize(wam, q)
    wam.update(q, np.zeros(7))
    task.set_reference(SetPoint(wam.frame_position("ee") + offset))
    R = wam.frame_rotation("ee")
    for k in range(5):
        task.compute(context(wam, k * DT))
    expected = 5 * 1000.0 * (R.T @ offset) * DT
    expected[1] = 0.0
    np.testing.assert_allclose(task.integral_term, expected, rtol=1e-12, atol=1e-15)
    # a rotated copy of the same offset gives the same b only through R_tᵀ: check the rows
    term = task.compute(context(wam, 5 * DT))
    assert term.A.shape[0] == 2


def test_integral_off_by_default_and_validated(wam) -> None:
    task = FrameOrientationTask("t", "ee")
    assert not np.any(task.ki)
    task.initialize(wam, wam.keyframe("ready"))
    wam.update(wam.keyframe("ready"), np.zeros(7))
    task.compute(context(wam, 0.0))
    np.testing.assert_array_equal(task.integral_term, 0.0)
    with pytest.raises(ValueError, match="ki"):
        FramePoseTask("t", "ee", ki=-1.0)
    with pytest.raises(ValueError, match="integral_limit"):
        FramePositionTask("t", "ee", ki=1.0, integral_limit=[1.0, 2.0])


FORCE = np.array([12.0, -5.0, -15.0])  # [N], world axes, on the tool's centre of mass


def hold_under_constant_push(ki: list[float], limit: list[float] | None = None,
                             duration: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """(e at the end, −d / K_p): the tool holds its initial pose while the plant alone feels
    a constant force F on the tool body (at its CoM, the ``tool_tip`` site) from t = 0.

    The exact model otherwise, gains of wam_circle_robustness (K_p = 1600 on all six axes,
    K_d = 80) and integral gains ``ki`` (``limit``: ``integral_limit``, default the
    file's). The hierarchical QP realises J v̇ = ẍ* exactly, so
    the plant's tool acceleration is ẍ* + d with d = J_ee M⁻¹ J_tipᵀ F, and PD settles at
    e_ss = −d / K_p (6-D: position [m]; rotation vector [rad]).
    """
    scenario = load_scenario(
        ROOT / "scenarios/wam_circle_robustness.yaml", duration=duration,
        settings=[f"disturbances=[{{body: wam_tool, start: 0.0, duration: {duration + 1}, "
                  f"force: {FORCE.tolist()}}}]", f"overrides.tool.ki={ki}"]
        + ([f"overrides.tool.integral_limit={limit}"] if limit is not None else []))
    model, tool = scenario.model, scenario.controller.task("tool")
    model.update(scenario.q0, np.zeros(model.nv))  # hold the initial pose instead of the circle
    tool.set_reference(PoseReference(SetPoint(model.frame_position("ee").copy()),
                                     FixedOrientation(model.frame_rotation("ee").copy())))
    run(scenario)
    q, _ = scenario.plant.true_joint_state()
    model.update(q, np.zeros(model.nv))
    err, _, _ = tool.reference_errors(model, duration)
    J_tip = model.frame_jacobian("tool_tip")[:3]
    d = model.frame_jacobian("ee") @ np.linalg.solve(model.M, J_tip.T @ FORCE)
    return err, -d / tool.kp


def test_integral_removes_steady_error_of_constant_unknown_load(wam) -> None:
    """Closed loop: PD settles at the closed form −d / K_p (mm), PID converges to ~0."""
    pd, predicted = hold_under_constant_push([0.0] * 6)
    assert np.linalg.norm(predicted[:3]) > 2e-3  # millimetres: a meaningful load
    np.testing.assert_allclose(pd, predicted, atol=0.05 * np.abs(predicted).max())
    pid, _ = hold_under_constant_push([12800.0] * 6, limit=[1000.0] * 6)
    assert np.linalg.norm(pid[:3]) < 0.01 * np.linalg.norm(pd[:3])
    assert np.linalg.norm(pid[3:]) < 0.01 * np.linalg.norm(pd[3:])


def test_integral_clamp_leaves_the_excess_load(wam) -> None:
    """Anti-windup: with |d_i| > ν_max the integral stops at ∓ν_max and
    e_i = −(d_i − sign(d_i) ν_max) / K_p remains (here the wrist pitch: d ≈ 210 rad/s²)."""
    limit = np.array([50.0, 50.0, 50.0, 150.0, 150.0, 150.0])
    err, predicted = hold_under_constant_push([12800.0] * 6, limit=limit.tolist())
    d = -predicted * 1600.0
    clamped = np.abs(d) > limit
    assert clamped[4] and not clamped[:3].any()
    expected = np.where(clamped, -(d - np.sign(d) * limit) / 1600.0, 0.0)
    np.testing.assert_allclose(err[clamped], expected[clamped], rtol=0.1)
    assert np.all(np.abs(err[~clamped]) < 1e-4)


def test_integral_attenuates_unknown_payload_on_the_circle() -> None:
    """wam_circle_robustness with 2 kg: PID tracks ≥ 4× better than PD (regression runs)."""
    path = ROOT / "scenarios/wam_circle_robustness.yaml"
    rms = {}
    for name, ki in (("pd", "0.0"), ("pid", "[12800, 12800, 12800, 2000, 2000, 2000]")):
        scenario = load_scenario(path, variant="payload_2kg", quick=True,
                                 settings=[f"overrides.tool.ki={ki}"])
        result = run(scenario)
        keep = result.series["t"] >= 1.0
        rms[name] = float(np.sqrt(np.mean(result.series["tool.position"][keep] ** 2)))
    assert rms["pid"] < 0.25 * rms["pd"]


def test_plant_joint_friction_per_joint(wam) -> None:
    damping = [1.27, 1.15, 0.41, 0.23, 0.016, 0.016, 0.0027]
    friction = [1.6, 2.2, 1.3, 0.6, 0.25, 0.25, 0.04]
    plant = Plant(ROOT / "robots/wam/scene.xml", wam, joint_damping=damping,
                  joint_friction=friction)
    np.testing.assert_allclose(plant.model.dof_damping[:7], damping)
    np.testing.assert_allclose(plant.model.dof_frictionloss[:7], friction)
    scalar = Plant(ROOT / "robots/wam/scene.xml", wam, joint_friction=0.5)
    np.testing.assert_allclose(scalar.model.dof_frictionloss[:7], 0.5)
    with pytest.raises(PlantError, match="one number per actuated joint"):
        Plant(ROOT / "robots/wam/scene.xml", wam, joint_friction=[1.0, 2.0])
    with pytest.raises(PlantError, match=">= 0"):
        Plant(ROOT / "robots/wam/scene.xml", wam, joint_damping=[-1.0] * 7)


def test_plant_friction_from_yaml() -> None:
    path = ROOT / "scenarios/wam_circle_robustness.yaml"
    scenario = load_scenario(path, variant="friction", duration=1.5)  # built, not run
    np.testing.assert_allclose(scenario.plant.model.dof_frictionloss[:7],
                               [1.6, 2.2, 1.3, 0.6, 0.25, 0.25, 0.04])
    with pytest.raises(ConfigError, match="joint_friction"):
        load_scenario(path, settings=["plant.joint_friction=[1.0, 2.0]"], duration=1.5)


def test_coulomb_friction_holds_below_breakaway(wam) -> None:
    """τ_c on a joint: a torque below it leaves the joint nearly at rest (MuJoCo's soft dry
    friction creeps at 1 - d = 1 % of it), one above it turns the joint."""
    moved = []
    for tau_extra in (0.8, 1.6):
        plant = Plant(ROOT / "robots/wam/scene.xml", wam,
                      joint_friction=[0, 0, 0, 0, 0, 0, 1.2])
        q0 = wam.keyframe("ready")
        plant.reset(q0)
        wam.update(q0, np.zeros(7))
        tau = wam.g.copy()
        tau[6] += tau_extra  # J7 (tool roll): gravity-free axis at ready
        for _ in range(200):
            plant.apply_torques(tau)
            plant.step()
        q, _ = plant.true_joint_state()
        moved.append(abs(q[6] - q0[6]))
    assert moved[0] < 0.05 < 1.0 < moved[1]


def test_lip_bound_uses_the_plant_mass() -> None:
    biped_model = load_robot_model(ROOT / "robots/planar_biped/planar_biped.xml")
    q = biped_model.keyframe("stand")
    nominal, omega, d = lip_bound(biped_model, q, 1.0)
    heavy, omega2, d2 = lip_bound(biped_model, q, 1.0, mass=1.2 * biped_model.mass)
    assert heavy == pytest.approx(1.2 * nominal) and (omega2, d2) == (omega, d)
