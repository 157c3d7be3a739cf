"""The analytic OSC in the compiled kernel (``formulation: osc, backend: compiled``).

Against the Python `AnalyticOSC` (the oracle) on WAM states and stacks, and against closed
forms: for one task level, undamped, the joint acceleration the torque gives is
v̇ = J̄ b + (I − J̄ J) v̇*, J̄ = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹, so the task's acceleration is achieved
(J v̇ = b) whatever the posture does in the null space.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

from tests.conftest import ROBOTS
from tests.test_compiled import biped_stack, force_task, random_states, scenario_controllers
from wbc.compiled import NotCompilableError
from wbc.controller import Controller
from wbc.formulations import AnalyticOSC, SingularityDamping
from wbc.mjcf import load_robot_model
from wbc.model import RobotModel
from wbc.references import Circle, FixedOrientation, SetPoint
from wbc.tasks.base import TaskContext
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

#: the tool pose where the elbow offsets line up (rank 5: wam_singularity.yaml) and the wrist
#: with J6 = 0, J5 and J7 aligned (its ``wrist`` variant)
STRETCHED = np.array([0.0, 1.2, 0.0, 0.2305, 0.0, 0.6, 0.0])
WRIST = np.array([0.0, 0.6, 0.0, 1.9, -1.5708, 0.0, 0.0])


def osc_stack(model: RobotModel, q0: np.ndarray, kind: str) -> list:
    """A WAM stack. ``one_level``: the tool pose over the posture; ``two_levels``: the tool
    position, then its orientation, over the posture; ``shared``: tool and posture on one level.
    Every stack but ``bare`` has the joint and torque limits (ignored)."""
    model.update(q0, np.zeros(model.nv))
    p0, R0 = model.frame_position("ee").copy(), model.frame_rotation("ee").copy()
    circle = Circle(p0 - [0.1, 0, 0], 0.1, "xz", 0.5)
    limits = [JointLimitsTask("limits", max_acceleration=20.0), TorqueLimitsTask("torques")]
    posture = PostureTask("posture", kp=25.0, kd=10.0, level=2)
    if kind == "two_levels":
        position = FramePositionTask("position", "ee", kp=400.0, kd=40.0, level=1)
        position.set_reference(PoseReference(circle, None))
        orientation = FrameOrientationTask("orientation", "ee", kp=300.0, kd=30.0, level=2)
        orientation.set_reference(FixedOrientation(R0))
        posture.level = 3
        return [*limits, position, orientation, posture]
    tool = FramePoseTask("tool", "ee", kp=400.0, kd=40.0, level=1)
    tool.set_reference(PoseReference(circle, FixedOrientation(R0)))
    if kind == "shared":
        posture.level = 1
    return [tool, posture] if kind == "bare" else [*limits, tool, posture]


def osc_controllers(model: RobotModel, q0: np.ndarray, kind: str, wide_limits: bool = True,
                    singularity: SingularityDamping | None = None, damping: float = 1e-4,
                    backends=("python", "compiled")) -> list[Controller]:
    """The stack under the Python AnalyticOSC and under the kernel (each its own objects).
    ``wide_limits``: torque limits 1e4 times the WAM's, so that the law itself is compared
    (clipping aside)."""
    out = []
    for backend in backends:
        m = model.copy()
        if wide_limits:
            m.tau_min, m.tau_max = 1e4 * m.tau_min, 1e4 * m.tau_max
        c = Controller(m, osc_stack(m, q0, kind), AnalyticOSC(damping, singularity),
                       backend=backend)
        c.initialize(q0)
        out.append(c)
    return out


def assert_torques_equal(python_tau: np.ndarray, compiled_tau: np.ndarray,
                         relative: float = 1e-9) -> None:
    """Within ``relative`` of the torque's size: rounding, not a different law."""
    scale = max(float(np.max(np.abs(python_tau))), 1.0)
    np.testing.assert_allclose(compiled_tau, python_tau, rtol=0, atol=relative * scale)


# ---------------------------------------------------------------------------- the oracle
@pytest.mark.parametrize("kind", ["one_level", "two_levels", "shared"])
def test_compiled_osc_torques_equal_python(wam, kind):
    """At random WAM states (t over the circle): the kernel's torques are the Python law's."""
    q0 = wam.keyframe("ready")
    python, compiled = osc_controllers(wam, q0, kind)
    assert compiled.compiled is not None and compiled.compiled.x is None
    for k, (q, v) in enumerate(random_states(wam, q0, 25, seed=3)):
        t = 0.037 * k
        a, b = python.step(t, q, v), compiled.step(t, q, v)
        assert a.ok and b.ok
        assert b.solution.x is None and a.solution.x is None
        assert b.solution.damped == a.solution.damped
        assert_torques_equal(a.tau, b.tau)
    assert compiled.fallbacks["safe"] == 0


@pytest.mark.parametrize("singular", ["stretched", "wrist"])
def test_compiled_osc_singularity_damping_equals_python(wam, singular):
    """Near the stretched elbow and the aligned wrist the singularity damping acts (damped
    directions at most states) and the constant d is there too: the same torques, the same
    count of damped directions, in one and in two task levels. (Within 1e-8 of the torque:
    there Λ's eigenvalues span 1/d² = 1e8, and so does the rounding of each path.)"""
    q_s = STRETCHED if singular == "stretched" else WRIST
    rng = np.random.default_rng(5)
    damped = 0
    for kind in ("one_level", "two_levels"):
        python, compiled = osc_controllers(wam, q_s, kind)
        for k in range(15):
            q = q_s + 0.02 * rng.standard_normal(wam.nq)
            v = 0.3 * rng.standard_normal(wam.nv)
            a, b = python.step(0.01 * k, q, v), compiled.step(0.01 * k, q, v)
            assert a.ok and b.ok
            assert b.solution.damped == a.solution.damped
            damped += a.solution.damped
            assert_torques_equal(a.tau, b.tau, 1e-8)
    assert damped >= 15  # the damping acted


def test_compiled_osc_clips_and_counts_as_python(wam):
    """With the WAM's own torque limits the random states saturate joints: the same clipped
    torques and the same count of clipped joints (`osc.clipped_steps`)."""
    q0 = wam.keyframe("ready")
    python, compiled = osc_controllers(wam, q0, "one_level", wide_limits=False)
    clipped = 0
    for k, (q, v) in enumerate(random_states(wam, q0, 20, seed=7)):
        a, b = python.step(0.05 * k, q, v), compiled.step(0.05 * k, q, v)
        assert b.solution.clipped == a.solution.clipped
        clipped += a.solution.clipped
        assert_torques_equal(a.tau, b.tau)
        assert np.all(b.tau <= compiled.model.tau_max) and np.all(b.tau >= compiled.model.tau_min)
    assert clipped > 0


def test_compiled_osc_ignores_inequalities_and_reports_them(wam, caplog):
    """The joint and torque limits change nothing (the same torques as without them), and each
    ignored task is reported once, as the Python AnalyticOSC does."""
    q0 = wam.keyframe("ready")
    with caplog.at_level(logging.WARNING, logger="wbc.controller"):
        (limited,) = osc_controllers(wam, q0, "one_level", backends=("compiled",))
    (bare,) = osc_controllers(wam, q0, "bare", backends=("compiled",))
    ignored = [r.getMessage() for r in caplog.records if "ignores" in r.getMessage()]
    assert ignored == ["analytic OSC ignores inequality task 'limits'",
                       "analytic OSC ignores inequality task 'torques'"]
    assert limited.formulation.ignored == {"limits", "torques"}
    for k, (q, v) in enumerate(random_states(wam, q0, 10, seed=4)):
        np.testing.assert_array_equal(limited.step(0.1 * k, q, v).tau,
                                      bare.step(0.1 * k, q, v).tau)


# ---------------------------------------------------------------------------- closed forms
def test_compiled_osc_achieves_the_task_acceleration(wam):
    """One task level, undamped (d = 0, no singularity damping), away from singularities: the
    kernel's τ gives v̇ = M⁻¹ (τ − h) = J̄ b + (I − J̄ J) v̇* (Khatib's decomposition; J, b the
    tool's rows, v̇* the posture's), so J v̇ = b; and changing the posture's target changes τ
    by Nᵀ Δτ₀ only, which leaves J v̇ as it was."""
    q0 = wam.keyframe("ready")
    off = SingularityDamping(0.0)
    (compiled,) = osc_controllers(wam, q0, "one_level", singularity=off, damping=0.0,
                                  backends=("compiled",))
    (moved,) = osc_controllers(wam, q0, "one_level", singularity=off, damping=0.0,
                               backends=("compiled",))
    moved.task("posture").set_reference(SetPoint(q0 + 0.5))
    model = wam.copy()
    tool, posture = compiled.task("tool"), compiled.task("posture")
    rng = np.random.default_rng(9)
    for k in range(10):
        q, v = q0 + 0.15 * rng.standard_normal(wam.nq), rng.standard_normal(wam.nv)
        t = 0.05 * k
        tau = compiled.step(t, q, v).tau
        tau_moved = moved.step(t, q, v).tau
        model.update(q, v)
        ctx = TaskContext(model=model, layout=compiled.layout, t=t, dt=compiled.dt,
                          bias=model.h.copy())
        (term,) = tool.compute_terms(ctx)
        (posture_term,) = posture.compute_terms(ctx)
        J, b = term.A, term.b
        dv_star = posture_term.A.T @ posture_term.b
        M, h = model.M, model.h
        M_inv = np.linalg.inv(M)
        assert np.linalg.svd(J, compute_uv=False).min() > 0.05  # away from singularities
        J_bar = M_inv @ J.T @ np.linalg.inv(J @ M_inv @ J.T)
        expected = J_bar @ b + (np.eye(wam.nv) - J_bar @ J) @ dv_star
        dv = np.linalg.solve(M, tau - h)
        scale = max(float(np.max(np.abs(expected))), 1.0)
        np.testing.assert_allclose(dv, expected, rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(J @ dv, b, rtol=0, atol=1e-8 * scale)
        dv_moved = np.linalg.solve(M, tau_moved - h)
        assert np.max(np.abs(dv_moved - dv)) > 1e-2 * scale  # the posture did act
        np.testing.assert_allclose(J @ dv_moved, b, rtol=0, atol=1e-8 * scale)


# ---------------------------------------------------------------------------- closed loop
@pytest.mark.parametrize("name, seconds", [("wam_circle", 0.5), ("wam_wall_push", 1.5)])
def test_compiled_osc_closed_loop_equals_python(name, seconds):
    """Their ``osc`` variants in the plant driven by the Python law, both controllers on the
    same measured states: the circle, and the wall push (the force task's τ_F in the bias,
    its contact switch and ramp): the same torques at every step, every step in the kernel."""
    (python, compiled), sc = scenario_controllers(name, ("proxsuite", "python"),
                                                  ("proxsuite", "compiled"), variant="osc")
    assert compiled.compiled is not None
    substeps = max(1, round(python.dt / sc.plant.timestep))
    names = python.sensor_names
    for k in range(round(seconds / python.dt)):
        t = k * python.dt
        q, v = sc.plant.joint_state()
        sensors = {n: sc.plant.sensor(n) for n in names}
        a, b = python.step(t, q, v, sensors), compiled.step(t, q, v, sensors)
        assert a.ok and b.ok and b.solution.clipped == a.solution.clipped
        assert_torques_equal(a.tau, b.tau)
        sc.plant.apply_torques(a.tau)
        sc.plant.step(substeps)
    assert compiled.fallbacks["safe"] == 0
    if name == "wam_wall_push":  # the contact was made: the force law and its τ_F acted
        assert [m for _, _, m in force_task(compiled).switch_log] == ["force"]
        assert force_task(compiled).switch_log == force_task(python).switch_log


def test_compiled_osc_refuses_contacts():
    """The analytic OSC has no contact forces: a stack with contacts is refused, with why."""
    model = load_robot_model(ROBOTS["planar_biped"])
    q0 = model.keyframe("stand")
    c = Controller(model, biped_stack(model, q0), AnalyticOSC(), backend="compiled")
    with pytest.raises(NotCompilableError, match="formulation 'osc' on a floating base or "
                                                 "with contacts"):
        c.initialize(q0)
