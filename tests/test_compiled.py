"""The compiled backend (`wbc.compiled`) against the Python path it mirrors.

Every comparison runs both on the same states: the kernel's Pinocchio model against
`RobotModel`, each task's term against the Python task's, and the torques of whole runs,
including the singularity damping and the hand-over of the steps the kernel does not solve.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from wbc.compiled import CompiledStep, NotCompilableError
from wbc.config import ConfigError, load_scenario
from wbc.controller import Controller
from wbc.formulations import SingularityDamping, make_formulation
from wbc.model import RobotModel
from wbc.references import Circle, FixedOrientation, MinJerk, SetPoint
from wbc.tasks.base import TaskContext
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

ROOT = Path(__file__).resolve().parent.parent
WAM_CIRCLE = ROOT / "scenarios" / "wam_circle.yaml"


def wam_stack(model: RobotModel, q0: np.ndarray, frame_task=FramePoseTask, mask=None):
    model.update(q0, np.zeros(model.nv))
    p0, R0 = model.frame_position("ee").copy(), model.frame_rotation("ee").copy()
    tool = frame_task("tool", "ee", kp=400.0, kd=40.0, level=1, mask=mask)
    if frame_task is FrameOrientationTask:
        tool.set_reference(FixedOrientation(R0))
    else:
        tool.set_reference(PoseReference(Circle(p0 - [0.1, 0, 0], 0.1, "xz", 0.5),
                                         FixedOrientation(R0) if frame_task is FramePoseTask
                                         else None))
    return [JointLimitsTask("limits", max_acceleration=20.0), TorqueLimitsTask("torques"),
            tool, PostureTask("posture", kp=25.0, kd=10.0, level=2)]


def pair(model: RobotModel, q0: np.ndarray, metric: str = "dynamic",
         singularity: SingularityDamping | None = None, **stack):
    """The same stack under the Python and the compiled backend (each its own task objects)."""
    out = []
    for backend in ("python", "compiled"):
        c = Controller(model.copy(), wam_stack(model, q0, **stack),
                       make_formulation("weighted", "proxsuite", metric, singularity=singularity),
                       backend=backend)
        c.initialize(q0)
        out.append(c)
    return out


def random_states(model: RobotModel, q0: np.ndarray, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield q0 + 0.4 * rng.standard_normal(model.nq), 1.5 * rng.standard_normal(model.nv)


# ---------------------------------------------------------------------------- the model
@pytest.mark.parametrize("robot", ["wam", "rp_arm", "two_link"])
def test_kernel_model_equals_pinocchio(robot: str):
    """M, h, M⁻¹ and a frame's pose, Jacobian, velocity and drift: the same numbers."""
    from tests.conftest import ROBOTS

    model = RobotModel.from_mjcf(ROBOTS[robot])
    q0 = model.neutral()
    c = Controller(model, [PostureTask("posture", level=1)],
                   make_formulation("weighted"), backend="compiled")
    c.initialize(q0)
    kernel = c.compiled.kernel
    frame = model.frame_names()[-1]
    from wbc.compiled import _frame_slot

    slot = _frame_slot(kernel, model, {}, frame)
    kernel.finalize()  # buffers for the frame added after the first finalize
    for q, v in random_states(model, q0, 20):
        M, h, Minv = kernel.model_terms(q, v)
        model.update(q, v)
        np.testing.assert_allclose(M, model.M, rtol=0, atol=1e-12)
        np.testing.assert_allclose(h, model.h, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Minv, model.M_inv, rtol=1e-12, atol=1e-12)
        p, R, J, vel, drift = kernel.frame_terms(slot, q, v)
        np.testing.assert_allclose(p, model.frame_position(frame), atol=1e-14)
        np.testing.assert_allclose(R, model.frame_rotation(frame), atol=1e-14)
        np.testing.assert_allclose(J, model.frame_jacobian(frame), atol=1e-13)
        np.testing.assert_allclose(vel, model.frame_velocity(frame), atol=1e-12)
        np.testing.assert_allclose(drift, model.frame_drift(frame), atol=1e-11)


# ---------------------------------------------------------------------------- the tasks
@pytest.mark.parametrize("frame_task", [FramePoseTask, FramePositionTask, FrameOrientationTask])
def test_kernel_task_terms_equal_python(wam, frame_task):
    q0 = wam.keyframe("ready")
    mask = None if frame_task is FramePoseTask else [True, False, True]
    _, compiled = pair(wam, q0, frame_task=frame_task, mask=mask)
    kernel, model = compiled.compiled.kernel, compiled.model
    layout = compiled.layout
    # random states, and states at and beyond the joint limits (the viability branches)
    states = list(random_states(model, q0, 30, seed=1))
    for j in range(model.nv):
        for edge, speed in ((model.q_max[j] - 1e-4, 2.0), (model.q_min[j] + 1e-3, -3.0),
                            (model.q_max[j] + 0.01, 0.5)):
            q, v = q0.copy(), np.zeros(model.nv)
            q[j], v[j] = edge, speed
            states.append((q, v))
    for k, (q, v) in enumerate(states):
        t = 0.37 * k
        model.update(q, v)
        ctx = TaskContext(model=model, layout=layout, t=t, dt=1e-3, bias=model.h.copy())
        for i, task in enumerate(compiled.tasks):
            (term,) = task.compute_terms(ctx)
            A, lower, upper, equality = kernel.task_term(i, t, q, v, 1e-3)
            assert equality == term.equality, task.name
            np.testing.assert_allclose(A, term.A, rtol=0, atol=1e-12, err_msg=task.name)
            np.testing.assert_allclose(lower, term.lower, rtol=1e-12, atol=1e-9,
                                       err_msg=task.name)
            np.testing.assert_allclose(upper, term.upper, rtol=1e-12, atol=1e-9,
                                       err_msg=task.name)


# ---------------------------------------------------------------------------- whole steps
@pytest.mark.parametrize("metric", ["dynamic", "kinematic"])
def test_closed_loop_torques_equal_python(metric):
    """wam_circle's weighted stack in the plant: the compiled torques are the Python ones."""
    sc = load_scenario(WAM_CIRCLE, variant="weighted")
    python = sc.controller
    python.formulation = make_formulation("weighted", "proxsuite", metric)
    python.initialize(sc.q0)
    compiled = Controller(sc.model.copy(), load_scenario(WAM_CIRCLE, variant="weighted")
                          .controller.tasks, make_formulation("weighted", "proxsuite", metric),
                          backend="compiled")
    compiled.initialize(sc.q0)
    plant = sc.plant
    plant.reset(sc.q0)
    worst = 0.0
    for k in range(1500):
        t = k * python.dt
        q, v = plant.joint_state()
        a, b = python.step(t, q, v), compiled.step(t, q, v)
        assert a.ok and b.ok and b.fallback is None
        worst = max(worst, float(np.max(np.abs(a.tau - b.tau))))
        plant.apply_torques(a.tau)
        plant.step(1)
    assert compiled.compiled.handed_over == {}
    assert worst < 1e-8, worst
    # the compiled backend leaves the Python model behind; updated_model catches it up
    q, v = plant.joint_state()
    compiled.step(1.5, q, v)
    assert compiled.updated_model().q is not None
    np.testing.assert_array_equal(compiled.model.q, q)


def test_singularity_damping_equals_python(wam):
    """Through the stretched elbow (q4 → 0): damped directions and torques as in Python."""
    q0 = wam.keyframe("ready")
    python, compiled = pair(wam, q0)
    damped = 0
    for k, q4 in enumerate(np.linspace(0.6, -0.1, 60)):
        q = q0.copy()
        q[3] = q4
        v = 0.1 * np.ones(wam.nv)
        a, b = python.step(0.01 * k, q, v), compiled.step(0.01 * k, q, v)
        assert a.ok and b.ok
        assert a.solution.damped == b.solution.damped
        damped += b.solution.damped
        np.testing.assert_allclose(b.tau, a.tau, rtol=1e-7, atol=1e-7)
    assert damped > 0  # the sweep did reach the damped region


def test_failed_steps_are_handed_to_python(wam, caplog):
    """A NaN state, a NaN reference, an infeasible QP: the outputs of the Python path."""
    q0 = wam.keyframe("ready")
    python, compiled = pair(wam, q0)
    v = np.zeros(wam.nv)
    bad_q = q0.copy()
    bad_q[2] = np.nan
    a, b = python.step(0.0, bad_q, v), compiled.step(0.0, bad_q, v)
    assert not b.ok and b.fallback == "safe" and b.status == a.status
    np.testing.assert_array_equal(a.tau, b.tau)
    assert compiled.compiled.handed_over == {"non-finite state (q or v)": 1}
    for c in (python, compiled):  # a NaN gain target: the task is named
        c.task("posture").set_reference(SetPoint(np.full(wam.na, np.nan)))
    a, b = python.step(0.001, q0, v), compiled.step(0.001, q0, v)
    assert not b.ok and b.status == a.status and "posture" in b.status
    assert "non-finite task term (task 'posture')" in compiled.compiled.handed_over
    for c in (python, compiled):
        c.task("posture").set_reference(SetPoint(q0[wam.actuated]))
    a, b = python.step(0.002, q0, v), compiled.step(0.002, q0, v)  # back in the kernel
    assert b.ok and b.fallback is None
    np.testing.assert_allclose(b.tau, a.tau, atol=1e-8)


def test_infeasible_qp_is_handed_to_python(wam):
    """Torques too small to hold the arm, accelerations too small to let it fall."""
    q0 = wam.keyframe("ready")
    out = []
    for backend in ("python", "compiled"):
        tasks = wam_stack(wam, q0)
        tasks[0] = JointLimitsTask("limits", max_acceleration=1e-3)
        tasks[1] = TorqueLimitsTask("torques", scale=1e-6)
        c = Controller(wam.copy(), tasks, make_formulation("weighted"), backend=backend)
        c.initialize(q0)
        out.append((c, c.step(0.0, q0, np.zeros(wam.nv))))
    (_, a), (compiled, b) = out
    assert not a.ok and not b.ok and b.status == a.status and b.fallback == "safe"
    np.testing.assert_array_equal(a.tau, b.tau)
    assert list(compiled.compiled.handed_over) == ["QP not solved by the compiled ProxSuite"]


def test_replaced_references_are_followed(wam, caplog):
    q0 = wam.keyframe("ready")
    python, compiled = pair(wam, q0)
    v = np.zeros(wam.nv)
    p_new = np.array([0.45, 0.05, 0.55])
    for c in (python, compiled):
        c.task("tool").set_reference(SetPoint(p_new))
        c.task("posture").set_reference(SetPoint(q0[wam.actuated] + 0.1))
    a, b = python.step(0.0, q0, v), compiled.step(0.0, q0, v)
    assert compiled.compiled is not None
    np.testing.assert_allclose(b.tau, a.tau, atol=1e-8)
    for c in (python, compiled):  # not compiled: the controller goes on in Python
        c.task("tool").set_reference(MinJerk(p_new, p_new + 0.05, 0.0, 1.0))
    with caplog.at_level(logging.WARNING):
        a, b = python.step(0.5, q0, v), compiled.step(0.5, q0, v)
    assert compiled.compiled is None and "runs in Python from now on" in caplog.text
    # the same QP; its Python solver starts cold there (ProxSuite's tolerance is 1e-7)
    np.testing.assert_allclose(b.tau, a.tau, atol=1e-6)


# ---------------------------------------------------------------------------- refusals
def test_uncompilable_stacks_say_why(wam):
    q0 = wam.keyframe("ready")
    tasks = wam_stack(wam, q0)
    for formulation, expected in ((make_formulation("hierarchical"), "'hierarchical'"),
                                  (make_formulation("weighted", "daqp"), "solver 'daqp'")):
        c = Controller(wam, tasks, formulation, backend="compiled")
        with pytest.raises(NotCompilableError, match=expected):
            c.initialize(q0)
    tasks[2].ki = np.full(6, 1.0)
    c = Controller(wam, tasks, make_formulation("weighted"), backend="compiled")
    with pytest.raises(NotCompilableError, match="integral action"):
        c.initialize(q0)
    with pytest.raises(ValueError, match="backend must be one of python, compiled"):
        Controller(wam, tasks, make_formulation("weighted"), backend="cuda")


def test_yaml_backend_compiled_on_a_biped_names_the_key(tmp_path):
    text = (ROOT / "scenarios" / "biped_sway.yaml").read_text()
    path = tmp_path / "biped_sway.yaml"
    text = text.replace("robot: robots/", f"robot: {ROOT}/robots/").replace(
        "scene: robots/", f"scene: {ROOT}/robots/").replace("stack: tasks/",
                                                            f"stack: {ROOT}/tasks/")
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as err:
        load_scenario(path, settings=["controller.backend=compiled",
                                      "controller.formulation=weighted"])
    message = str(err.value)
    assert str(path) in message and "controller.backend" in message
    assert "planar base" in message and "contact" in message


def test_compiled_step_built_only_for_the_controllers_objects(wam):
    """CompiledStep reads the initialised tasks (targets 'initial', limits, gains)."""
    q0 = wam.keyframe("ready")
    c = Controller(wam, wam_stack(wam, q0), make_formulation("weighted"))
    c.initialize(q0)
    step = CompiledStep(c)
    assert step.levels == 2 and len(step._syncs) == 2
