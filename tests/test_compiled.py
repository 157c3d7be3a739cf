"""The compiled backend (`wbc.compiled_step`) against the Python path it mirrors.

Every comparison runs both on the same states: the kernel's Pinocchio model against
`RobotModel`, each task's term against the Python task's, and the torques of whole runs,
including the singularity damping and the hand-over of the steps the kernel does not solve.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from wbc.compiled import NotCompilableError
from wbc.compiled_step import Build, CompiledStep
from wbc.config import ConfigError, load_scenario
from wbc.controller import Controller
from wbc.formulations import SingularityDamping, make_formulation
from wbc.mjcf import load_robot_model
from wbc.model import RobotModel
from wbc.references import Circle, FixedOrientation, MinJerk, SetPoint
from wbc.resources import data_root
from wbc.tasks.base import Contact, LinearTerm, Task, TaskContext
from wbc.tasks.force import ForceTask
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
WAM_CIRCLE = ROOT / "scenarios" / "wam_circle.yaml"


def exact_agreement(python: Controller, compiled: Controller, exact: Controller, plant,
                    t0: float, steps: int,
                    each_step: Callable[[], None] | None = None) -> tuple[float, float]:
    """Run the three on the plant driven by ``python`` (``each_step()`` after every step); the
    largest |Δτ| of python and of compiled to the exact (DAQP) solution of the same QPs.

    With contacts the kernel gives ProxSuite each foot's acceleration rows reduced to their
    rank (the same feasible set, full-rank equalities: kernel.cpp, ContactGroup), so the two
    paths solve equivalent but different QPs, each to ProxSuite's tolerance: what must hold is
    that the compiled torques are as close to the exact ones as the Python path's.
    """
    worst = np.zeros(2)
    substeps = max(1, round(python.dt / plant.timestep))
    names = python.sensor_names
    for k in range(steps):
        t = t0 + k * python.dt
        q, v = plant.joint_state()
        sensors = {n: plant.sensor(n) for n in names}
        a, b, e = (c.step(t, q, v, sensors) for c in (python, compiled, exact))
        assert a.ok and b.ok and e.ok and b.fallback is None
        worst = np.maximum(worst, [np.max(np.abs(a.tau - e.tau)),
                                   np.max(np.abs(b.tau - e.tau))])
        if each_step is not None:
            each_step()
        plant.apply_torques(a.tau)
        plant.step(substeps)
    return tuple(float(w) for w in worst)


def assert_as_accurate(python_err: float, compiled_err: float) -> None:
    """The compiled torques are as close to the exact ones as the Python path's (a wrong term
    in the kernel would be orders of magnitude further)."""
    assert compiled_err <= 1.5 * python_err + 1e-9, (python_err, compiled_err)


def wam_stack(model: RobotModel, q0: np.ndarray, frame_task=FramePoseTask, mask=None,
              task_frame: str = "world", kp: float | list[float] = 400.0,
              ki: float | list[float] = 0.0):
    model.update(q0, np.zeros(model.nv))
    p0, R0 = model.frame_position("ee").copy(), model.frame_rotation("ee").copy()
    tool = frame_task("tool", "ee", kp=kp, kd=40.0, level=1, mask=mask, task_frame=task_frame,
                      ki=ki)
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
    """The same stack under the Python and the compiled backend (each its own task objects).

    The Python side's ProxSuite solves to 1e-12 (at most 1000 iterations): the kernel solves
    most steps exactly (its active-set steps), and ProxSuite's default 1e-7 leaves ~1e-6 N·m.
    """
    out = []
    for backend in ("python", "compiled"):
        formulation = make_formulation("weighted", "proxsuite", metric, singularity=singularity)
        if backend == "python":
            formulation.solver.tolerance, formulation.solver.max_iter = 1e-12, 1000
        c = Controller(model.copy(), wam_stack(model, q0, **stack), formulation,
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

    model = load_robot_model(ROBOTS[robot])
    q0 = model.neutral()
    c = Controller(model, [PostureTask("posture", level=1)],
                   make_formulation("weighted"), backend="compiled")
    c.initialize(q0)
    kernel = c.compiled.kernel
    frame = model.frame_names()[-1]
    slot = Build(kernel, model, c.tasks, c.layout).frame_slot(frame)
    kernel.finalize()  # buffers for the frame added after the first finalize
    for q, v in random_states(model, q0, 20):
        M, h, Minv = kernel.model_terms(q, v)
        model.update(q, v)
        np.testing.assert_allclose(M, model.M, rtol=0, atol=1e-12)
        np.testing.assert_allclose(h, model.h, rtol=0, atol=1e-12)
        # two inversions whose rounding differs (the kernel is built with FMA): within
        # cond(M) ε of each other, relative to ‖M⁻¹‖
        bound = 10 * np.finfo(float).eps * np.linalg.cond(model.M) * np.abs(model.M_inv).max()
        assert np.abs(Minv - model.M_inv).max() <= bound
        p, R, J, vel, drift = kernel.frame_terms(slot, q, v)
        np.testing.assert_allclose(p, model.frame_position(frame), atol=1e-14)
        np.testing.assert_allclose(R, model.frame_rotation(frame), atol=1e-14)
        np.testing.assert_allclose(J, model.frame_jacobian(frame), atol=1e-13)
        np.testing.assert_allclose(vel, model.frame_velocity(frame), atol=1e-12)
        np.testing.assert_allclose(drift, model.frame_drift(frame), atol=1e-11)


# ---------------------------------------------------------------------------- the tasks
@pytest.mark.parametrize("task_frame", ["world", "local", "wam_link4"])
@pytest.mark.parametrize("frame_task", [FramePoseTask, FramePositionTask, FrameOrientationTask])
def test_kernel_task_terms_equal_python(wam, frame_task, task_frame):
    """In world axes, the frame's own or another frame's (mask, per-axis gains and the
    integral in those axes: wrong axes would give other rows and other right-hand sides)."""
    q0 = wam.keyframe("ready")
    size = 6 if frame_task is FramePoseTask else 3
    mask = None if frame_task is FramePoseTask else [True, False, True]
    kp = [400.0, 100.0, 25.0, 300.0, 200.0, 50.0][:size]
    ki = [5.0, 0.0, 2.0, 1.0, 3.0, 0.0][:size] if task_frame != "world" else 0.0
    _, compiled = pair(wam, q0, frame_task=frame_task, mask=mask, task_frame=task_frame,
                       kp=kp, ki=ki)
    assert compiled.path == "compiled", compiled.not_compiled
    model = compiled.model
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
        assert_terms_equal(compiled, ctx, t, q, v)


@pytest.mark.parametrize("variant", [
    {"frame_task": FramePositionTask, "coordinates": "cylindrical"},
    {"frame_task": FramePositionTask, "coordinates": "spherical"},
    {"frame_task": FrameOrientationTask, "representation": "euler_zxz"},
    {"frame_task": FrameOrientationTask, "representation": "quaternion"},
    {"frame_task": FrameOrientationTask, "representation": "direction_cosines"},
    {"frame_task": FramePoseTask, "coordinates": "cylindrical", "representation": "euler_zxz"},
], ids=lambda v: "-".join(str(x) for k, x in v.items() if k != "frame_task"))
def test_kernel_representation_terms_equal_python(wam, variant):
    """Coordinates and representations (wbc/compiled/src/representation.hpp) in the kernel's
    frame task: the terms the Python path assembles from the same maps, with per-coordinate
    gains, mask and integral, and waypoint references in the coordinates (evaluated in C++),
    also through the representation's singular band (ρ below its ε)."""
    from wbc.references import Waypoints

    variant = dict(variant)
    frame_task = variant.pop("frame_task")
    q0 = wam.keyframe("ready")
    wam.update(q0, np.zeros(wam.nv))
    p0 = wam.frame_position("ee").copy()
    size = 6 if frame_task is FramePoseTask else 3
    params = {"kp": [400.0, 100.0, 25.0, 300.0, 200.0, 50.0][:size], "kd": 30.0,
              "ki": [5.0, 0.0, 2.0, 1.0, 3.0, 0.0][:size],
              "mask": [True, True, False, True, True, True][:size]}
    if "coordinates" in variant:  # the axis 3 mm beside the tool: ρ inside ε = 1 cm
        variant.update(origin=(p0 + [0.003, 0.0, 0.0]).tolist(), axis=[0.0, 0.1, 1.0])
    tool = frame_task("tool", "ee", level=1, **params, **variant)
    tasks = [JointLimitsTask("limits", max_acceleration=20.0), tool,
             PostureTask("posture", kp=25.0, kd=10.0, level=2)]
    compiled = Controller(wam.copy(), tasks, make_formulation("weighted"), backend="compiled")
    compiled.initialize(q0)
    ref = {}
    if "linear" in tool.components:
        x0 = tool.position_coordinates(p0)
        ref["position"] = Waypoints([0.2, 0.9, 1.5], [x0, x0 + [0.05, 1.2, -0.04],
                                                      x0 + [-0.02, -0.6, 0.03]])
    if tool.representation == "euler_zxz":
        a0 = tool.reference.angles.value
        ref["angles"] = Waypoints([0.1, 1.0], [a0, a0 + [0.3, -0.2, 0.4]])
    if ref:
        tool.set_reference(PoseReference(**ref))
    assert compiled.path == "compiled", compiled.not_compiled
    model, layout = compiled.model, compiled.layout
    for k, (q, v) in enumerate(random_states(model, q0, 25, seed=3)):
        if k % 5 == 0:
            q, v = q0.copy(), 0.1 * v  # near the axis
        t = 0.07 * k
        model.update(q, v)
        ctx = TaskContext(model=model, layout=layout, t=t, dt=1e-3, bias=model.h.copy())
        assert_terms_equal(compiled, ctx, t, q, v)


def test_waypoint_references_evaluated_in_the_kernel(wam):
    """Pose waypoints (position and orientation) and CoM waypoints are evaluated in C++ (no
    per-step sample from Python): the terms equal the Python task's before the first time,
    inside and across segments (including a time on a waypoint), and after the last."""
    from tests.conftest import ROBOTS
    from wbc.references import OrientationWaypoints, Waypoints, rotation_from_rpy

    times = [0.2, 0.7, 1.1, 1.5]
    q0 = wam.keyframe("ready")
    wam.update(q0, np.zeros(wam.nv))
    p0, R0 = wam.frame_position("ee").copy(), wam.frame_rotation("ee").copy()
    positions = [p0, p0 + [0.1, 0.0, 0.05], p0 + [0.05, -0.1, 0.0], p0]
    rotations = [R0, R0 @ rotation_from_rpy([0.3, 0.0, 0.2]),
                 R0 @ rotation_from_rpy([0.0, -0.4, 0.1]), R0]
    tasks = wam_stack(wam, q0)
    tasks[2].set_reference(PoseReference(Waypoints(times, positions),
                                         OrientationWaypoints(times, rotations)))
    c = Controller(wam, tasks, make_formulation("weighted"), backend="compiled")
    c.initialize(q0)
    biped = load_robot_model(ROBOTS["planar_biped"])
    q0b = biped.keyframe("stand")
    biped_tasks = biped_stack(biped, q0b)
    com = next(t for t in biped_tasks if t.name == "com")
    com.set_reference(Waypoints(times, [biped.com + [0.02 * k, 0.0, -0.01 * k]
                                        for k in range(4)]))
    b = Controller(biped, biped_tasks, make_formulation("weighted"), backend="compiled")
    b.initialize(q0b)
    def not_in_python(self, t):
        raise AssertionError("sampled in Python")

    for controller, q_ref in ((c, q0), (b, q0b)):
        with pytest.MonkeyPatch.context() as patch:  # the kernel's steps sample nothing
            patch.setattr(Waypoints, "sample", not_in_python)
            patch.setattr(OrientationWaypoints, "sample", not_in_python)
            for t in (0.3, 0.9, 1.7):
                controller.compiled.follow_references(t)
        model = controller.model
        for k, t in enumerate([0.0, 0.2, 0.45, 0.7, 0.93, 1.1, 1.38, 1.5, 2.4]):
            q, v = next(iter(random_states(model, q_ref, 1, seed=k)))
            model.update(q, v)
            ctx = TaskContext(model=model, layout=controller.layout, t=t, dt=1e-3,
                              bias=model.h.copy())
            assert_terms_equal(controller, ctx, t, q, v)


def assert_terms_equal(controller: Controller, ctx: TaskContext, t: float, q: np.ndarray,
                       v: np.ndarray) -> None:
    """Every task's terms from the kernel equal the Python task's at (t, q, v)."""
    kernel = controller.compiled.kernel
    controller.compiled.follow_references(t)  # as a step does first
    for task in controller.tasks:
        task.begin_step(ctx)
    for i, task in enumerate(controller.tasks):
        assert_same_terms(task.name, task.compute_terms(ctx), kernel.task_terms(i, t, q, v, ctx.dt))


def assert_same_terms(name: str, terms: list, compiled: list) -> None:
    """A task's Python terms and the kernel's (A, lower, upper, equality) tuples agree."""
    assert len(compiled) == len(terms), name
    for term, (A, lower, upper, equality) in zip(terms, compiled, strict=True):
        assert equality == term.equality, name
        np.testing.assert_allclose(A, term.A, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(lower, term.lower, rtol=1e-12, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(upper, term.upper, rtol=1e-12, atol=1e-9, err_msg=name)


# ---------------------------------------------------------------------------- whole steps
def wam_circle_trio(metric: str, max_acceleration: float | None = None):
    """wam_circle's weighted stack three times: Python ProxSuite, compiled, Python DAQP (exact);
    ``max_acceleration`` replaces the joint bound's |q̈| limit [rad/s²]."""
    controllers = []
    for solver, backend in (("proxsuite", "python"), ("proxsuite", "compiled"),
                            ("daqp", "python")):
        sc = load_scenario(WAM_CIRCLE, variant="weighted")
        tasks = sc.controller.tasks
        if max_acceleration is not None:
            (i,) = [i for i, t in enumerate(tasks) if isinstance(t, JointLimitsTask)]
            tasks[i] = JointLimitsTask(tasks[i].name, max_acceleration, level=tasks[i].level)
        c = Controller(sc.model, tasks, make_formulation("weighted", solver, metric),
                       backend=backend)
        c.initialize(sc.q0)
        controllers.append(c)
    sc.plant.reset(sc.q0)
    return (*controllers, sc.plant, sc.q0)


@pytest.mark.parametrize("metric", ["dynamic", "kinematic"])
def test_closed_loop_torques_as_exact_as_python(metric):
    """wam_circle's weighted stack in the plant: where no bound is active the kernel solves
    the QP exactly (Cholesky, every inequality checked) and does not call ProxSuite, so its
    torques are at least as close to the exact (DAQP) ones as the Python path's (measured:
    3.8e-6 against 8.5e-4 N·m, dynamic metric)."""
    python, compiled, exact, plant, _ = wam_circle_trio(metric)
    assert_as_accurate(*exact_agreement(python, compiled, exact, plant, 0.0, 1500))
    assert compiled.fallbacks["safe"] == 0
    # ProxSuite only on the start's few steps with an active bound (16 or 17 of 1500)
    assert compiled.compiled.kernel.solver_calls < 50


@pytest.mark.parametrize("active_set_steps", [4, 0])
def test_active_bounds_as_exact_as_python(active_set_steps):
    """With |q̈| ≤ 2 rad/s² the joint bounds are active in most steps. The kernel's active-set
    steps solve them exactly; with none allowed (0), its ProxSuite solves every QP. Either
    way the torques are as close to the exact ones as the Python path's."""
    python, compiled, exact, plant, _ = wam_circle_trio("dynamic", max_acceleration=2.0)
    kernel = compiled.compiled.kernel
    kernel.set_active_set_steps(active_set_steps)
    held = 0
    worst = np.zeros(2)
    for k in range(1500):
        q, v = plant.joint_state()
        a, b, e = python.step(k * 1e-3, q, v), compiled.step(k * 1e-3, q, v), \
            exact.step(k * 1e-3, q, v)
        assert a.ok and b.ok and e.ok and b.fallback is None
        held += kernel.active_bounds > 0
        worst = np.maximum(worst, [np.abs(a.tau - e.tau).max(), np.abs(b.tau - e.tau).max()])
        plant.apply_torques(a.tau)
        plant.step(1)
    assert_as_accurate(*worst)
    assert compiled.fallbacks["safe"] == 0
    assert held > 1000
    if active_set_steps:
        assert kernel.solver_calls < 20
    else:
        assert kernel.solver_calls == 1500
    # the controller's model is at the state of the last step (its terms computed on use)
    q, v = plant.joint_state()
    compiled.step(1.5, q, v)
    np.testing.assert_array_equal(compiled.model.q, q)
    reference = compiled.model.copy()
    reference.update(q, v)
    np.testing.assert_allclose(compiled.model.M, reference.M, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["biped_sway", "biped_push"])
def test_biped_scenarios_torques_equal_python(name):
    """The biped stacks (waypoint CoM references sampled in Python, angular momentum, force
    share, pushes) in the plant, every step in the kernel: torques as close to the exact QP
    solution as the Python path's."""
    path = ROOT / "scenarios" / f"{name}.yaml"
    sc = load_scenario(path, variant="weighted")
    python = sc.controller
    python.initialize(sc.q0)
    others = []
    for solver, backend in (("proxsuite", "compiled"), ("daqp", "python")):
        other = load_scenario(path, variant="weighted")
        c = Controller(other.model, other.controller.tasks,
                       make_formulation("weighted", solver), backend=backend)
        c.initialize(sc.q0)
        others.append(c)
    compiled, exact = others
    sc.plant.reset(sc.q0)
    assert_as_accurate(*exact_agreement(python, compiled, exact, sc.plant, 0.0, 2500))
    assert compiled.fallbacks["safe"] == 0


@pytest.mark.parametrize("name, steps", [("wam_circle", 1500), ("biped_sway", 1500),
                                         ("wam_singularity", 2500), ("wam_joint_limits", 3000)])
def test_hierarchy_as_exact_as_python(name, steps):
    """The scenarios' hierarchical stacks (their default formulation) in the plant, every step
    in the kernel: torques as close to the exact (DAQP) ones as the Python path's. On
    wam_singularity the elbow stretches, and damped rows are handed down the levels; on
    wam_joint_limits several joint and torque bounds are active at once, level QPs that
    ProxSuite does not solve (the Python path hands them to DAQP) and the kernel's primal
    active-set method does."""
    path = ROOT / "scenarios" / f"{name}.yaml"
    controllers = []
    for solver, backend in (("proxsuite", "python"), ("proxsuite", "compiled"),
                            ("daqp", "python")):
        sc = load_scenario(path)
        formulation = make_formulation("hierarchical", solver, sc.controller.formulation.metric)
        c = Controller(sc.model, sc.controller.tasks, formulation, backend=backend)
        c.initialize(sc.q0)
        controllers.append(c)
    python, compiled, _ = controllers
    sc.plant.reset(sc.q0)
    damped = 0
    worst = np.zeros(2)
    substeps = max(1, round(python.dt / sc.plant.timestep))
    for k in range(steps):
        q, v = sc.plant.joint_state()
        a, b, e = (c.step(k * python.dt, q, v) for c in controllers)
        assert a.ok and b.ok and e.ok and b.fallback is None
        assert b.solution.damped == e.solution.damped
        damped += b.solution.damped
        worst = np.maximum(worst, [np.abs(a.tau - e.tau).max(), np.abs(b.tau - e.tau).max()])
        sc.plant.apply_torques(a.tau)
        sc.plant.step(substeps)
    assert_as_accurate(*worst)
    assert compiled.fallbacks["safe"] == 0
    if name == "wam_singularity":
        assert damped > 0


@pytest.mark.parametrize("variant", [None, "payload_1kg"])
def test_integral_action_as_exact_as_python(variant):
    """wam_circle_robustness' PID tool task (hierarchical) in the kernel: the integral ν
    equals the Python task's on the same states, through a step the kernel does not solve
    (a non-finite posture term after ν advanced: the safe torque, ν kept) and a
    `reset_integral`; the torques are as close to the exact (DAQP) ones as the Python
    path's."""
    path = ROOT / "scenarios" / "wam_circle_robustness.yaml"
    controllers = []
    for solver, backend in (("proxsuite", "python"), ("proxsuite", "compiled"),
                            ("daqp", "python")):
        sc = load_scenario(path, variant=variant)
        formulation = make_formulation("hierarchical", solver)
        c = Controller(sc.model, sc.controller.tasks, formulation, backend=backend)
        c.initialize(sc.q0)
        controllers.append(c)
    python, compiled, _ = controllers
    sc.plant.reset(sc.q0)
    kernel = compiled.compiled.kernel
    posture = [t.name for t in compiled.tasks].index("posture")
    target = compiled.task("posture").reference.sample(0.0).value
    worst = np.zeros(2)
    for k in range(1500):
        t = k * python.dt
        if k == 700:  # the kernel advances ν, then fails (a non-finite posture term)
            kernel.set_posture_sample(posture, np.full(7, np.nan), np.zeros(7), np.zeros(7))
        if k == 701:
            kernel.set_posture_sample(posture, target, np.zeros(7), np.zeros(7))
        if k == 900:
            for c in controllers:
                c.task("tool").reset_integral()
        q, v = sc.plant.joint_state()
        a, b, e = (c.step(t, q, v) for c in controllers)
        assert a.ok and e.ok and b.ok == (k != 700), k
        if k != 700:
            worst = np.maximum(worst, [np.abs(a.tau - e.tau).max(),
                                       np.abs(b.tau - e.tau).max()])
        if k in (599, 601, 699, 701, 899, 901, 1499):
            compiled.compiled.sync_tasks()
            expected = python.task("tool").integral_term
            assert np.abs(expected).max() > 0
            np.testing.assert_allclose(compiled.task("tool").integral_term, expected,
                                       rtol=1e-9, atol=1e-12, err_msg=f"step {k}")
        sc.plant.apply_torques(a.tau)
        sc.plant.step(1)
    assert_as_accurate(*worst)
    assert compiled.fallbacks["safe"] == 1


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


def test_failed_steps_send_the_python_paths_safe_torque(wam):
    """A NaN state, a NaN reference: the outputs of the Python path (its status, its safe
    torque), with nothing run a second time."""
    q0 = wam.keyframe("ready")
    python, compiled = pair(wam, q0)
    v = np.zeros(wam.nv)
    bad_q = q0.copy()
    bad_q[2] = np.nan
    a, b = python.step(0.0, bad_q, v), compiled.step(0.0, bad_q, v)
    assert not b.ok and b.fallback == "safe" and b.status == a.status
    np.testing.assert_array_equal(a.tau, b.tau)
    assert compiled.fallbacks["safe"] == 1
    for c in (python, compiled):  # a NaN gain target: the task is named
        c.task("posture").set_reference(SetPoint(np.full(wam.na, np.nan)))
    a, b = python.step(0.001, q0, v), compiled.step(0.001, q0, v)
    assert not b.ok and b.fallback == "safe" and "non-finite task term (task 'posture')" in b.status
    np.testing.assert_array_equal(a.tau, b.tau)
    for c in (python, compiled):
        c.task("posture").set_reference(SetPoint(q0[wam.actuated]))
    a, b = python.step(0.002, q0, v), compiled.step(0.002, q0, v)  # back in the kernel
    assert b.ok and b.fallback is None
    np.testing.assert_allclose(b.tau, a.tau, atol=1e-8)


def test_infeasible_qp_is_diagnosed_as_on_the_python_path(wam):
    """Torques too small to hold the arm, accelerations too small to let it fall: the kernel
    tries DAQP too, then sends the safe torque, naming the conflicting hard rows of its own
    step as the Python path does."""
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
    assert not a.ok and not b.ok and b.fallback == "safe"
    assert b.status.split("; ")[-1] == a.status.split("; ")[-1]  # the same conflicts
    assert "conflicting hard constraints: limits" in b.status
    np.testing.assert_array_equal(a.tau, b.tau)
    assert compiled.fallbacks["solver_fallback"] == 1 and compiled.fallbacks["safe"] == 1


def test_replaced_references_are_followed(wam):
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
    for c in (python, compiled):  # sampled in Python, step by step
        c.task("tool").set_reference(MinJerk(p_new, p_new + 0.05, 0.0, 1.0))
        c.task("posture").set_reference(MinJerk(q0[wam.actuated], q0[wam.actuated] + 0.2,
                                                0.0, 1.0))
    for t in (0.25, 0.5, 0.75):
        a, b = python.step(t, q0, v), compiled.step(t, q0, v)
        assert b.fallback is None
        np.testing.assert_allclose(b.tau, a.tau, atol=1e-8)
    for c in (python, compiled):  # a set point again: none of the sample's rates remain
        c.task("tool").set_reference(SetPoint(p_new))
    a, b = python.step(0.8, q0, v), compiled.step(0.8, q0, v)
    np.testing.assert_allclose(b.tau, a.tau, atol=1e-8)
    assert compiled.fallbacks["safe"] == 0


# ---------------------------------------------------------------------------- contacts
def biped_stack(model: RobotModel, q0: np.ndarray):
    """biped_balance's contacts, torques, CoM (a sinusoid), torso pitch and posture, with each
    foot's net wrench regularised (`contact_wrench`) instead of the force share."""
    from wbc.references import Sinusoid
    from wbc.tasks.com import CoMTask
    from wbc.tasks.contact_wrench import ContactWrenchTask
    from wbc.tasks.point_contact import PointContactTask

    model.update(q0, np.zeros(model.nv))
    sites = ["left_heel", "left_toe", "right_heel", "right_toe"]
    tasks = [PointContactTask(s, s, friction=0.8, fz_min=1.0, level=0) for s in sites]
    tasks.append(TorqueLimitsTask("torques"))
    com = CoMTask("com", kp=30.0, mask=[True, False, True], level=1, weight=1.0)
    com.set_reference(Sinusoid(model.com.copy(), [0.02, 0.0, 0.01], 0.5))
    tasks += [com, FrameOrientationTask("torso", "torso", kp=100.0, mask=[False, True, False],
                                        level=1, weight=1.0),
              PostureTask("posture", kp=25.0, level=2, weight=1e-3),
              ContactWrenchTask("left_wrench", "left_heel", sites[:2], level=2, weight=1e-5),
              ContactWrenchTask("right_wrench", "right_heel", sites[2:], level=2, weight=1e-5)]
    return tasks


def test_links_to_later_tasks_and_refused_tasks():
    """A contact wrench and a swing foot listed before the contacts they name compile (their
    links are made once every task is in), with the Python task's terms; a refused task (a
    Python-defined one that adds contact forces) earlier in the stack is reported as such, not
    as a lookup error of the tasks after it."""
    from tests.conftest import ROBOTS
    from wbc.tasks.swing_foot import SwingFootTask

    model = load_robot_model(ROBOTS["planar_biped"])
    q0 = model.keyframe("stand")
    tasks = biped_stack(model, q0)
    swing = SwingFootTask("swing", "right_foot", contacts=["right_heel", "right_toe"],
                          mask=[True, False, True, False, True, False], level=2, weight=1.0)
    wrenches = [t for t in tasks if t.type_name == "contact_wrench"]
    reordered = [swing, *wrenches, *(t for t in tasks if t not in wrenches)]
    c = Controller(model, reordered, make_formulation("weighted"), backend="compiled")
    c.initialize(q0)
    c.task("right_toe").release(0.0, 0.01)
    c.task("right_heel").release(0.0, 0.01)
    for k, (q, v) in enumerate(random_states(model, q0, 4, seed=11)):
        t = 0.02 * k  # the right foot's contacts are released from t = 0.01: the swing acts
        model.update(q, v)
        ctx = TaskContext(model=model, layout=c.layout, t=t, dt=1e-3, bias=model.h.copy())
        assert_terms_equal(c, ctx, t, q, v)
    assert c.step(0.05, q0, np.zeros(model.nv)).ok and c.fallbacks["safe"] == 0

    pushed = biped_stack(model, q0)  # a force task in the torso's own axes compiles too
    pushed[6] = ForceTask("torso", "torso", force_axes=[True] + [False] * 5,
                          task_frame="local", level=1)
    c = Controller(model, [swing, *pushed], make_formulation("weighted"), backend="compiled")
    c.initialize(q0)
    assert c.step(0.05, q0, np.zeros(model.nv)).ok and c.fallbacks["safe"] == 0

    class Grips(Task):  # a Python-defined type that adds contact forces to x: refused
        def __init__(self) -> None:
            super().__init__("torso", level=1)
            self.contact = Contact(name="torso", frame="torso")

        def compute(self, ctx):
            return LinearTerm.eq(np.zeros((0, ctx.layout.n)), np.zeros(0))

    refused = biped_stack(model, q0)
    refused[6] = Grips()
    c = Controller(model, [swing, *refused], make_formulation("weighted"), backend="compiled")
    with pytest.raises(NotCompilableError, match=r"'torso' .*adds contact forces"):
        c.initialize(q0)


def test_biped_contacts_equal_python():
    """Planar base rows, heel/toe groups (projected right-hand sides, the planar y rows pinned
    to f_y = 0), cones, CoM, contact wrench: the terms as in Python, and closed-loop torques as
    close to the exact QP solution as the Python path's."""
    from tests.conftest import ROBOTS
    from wbc.constraints import base_dynamics
    from wbc.sim import Plant

    model = load_robot_model(ROBOTS["planar_biped"])
    q0 = model.keyframe("stand")
    controllers = []
    for backend in ("python", "compiled"):
        c = Controller(model.copy(), biped_stack(model, q0), make_formulation("weighted"),
                       backend=backend)
        c.initialize(q0)
        controllers.append(c)
    python, compiled = controllers
    exact = Controller(model.copy(), biped_stack(model, q0), make_formulation("weighted", "daqp"))
    exact.initialize(q0)
    m = compiled.model
    for k, (q, v) in enumerate(random_states(m, q0, 10, seed=3)):
        m.update(q, v)
        ctx = TaskContext(model=m, layout=compiled.layout, t=0.1 * k, dt=1e-3, bias=m.h.copy())
        assert_terms_equal(compiled, ctx, 0.1 * k, q, v)
        A, b = compiled.compiled.kernel.base_term(q, v)
        base = base_dynamics(m, compiled.layout, m.h)
        np.testing.assert_allclose(A, base.A, atol=1e-12)
        np.testing.assert_allclose(b, base.b, atol=1e-10)
    plant = Plant(ROOT / "robots/planar_biped/scene.xml", model)
    plant.reset(q0)
    assert_as_accurate(*exact_agreement(python, compiled, exact, plant, 0.0, 1000))
    assert compiled.fallbacks["safe"] == 0


def test_switching_contact_terms_equal_python():
    """A contact released with a ramp, inactive, made again with its touchdown ramp: at every
    phase the kernel's terms (acceleration rows or f = 0, cone bounds, the foot's contact
    wrench) are the Python task's, and every step is solved in the kernel."""
    from tests.conftest import ROBOTS

    model = load_robot_model(ROBOTS["planar_biped"])
    q0 = model.keyframe("stand")
    c = Controller(model, biped_stack(model, q0), make_formulation("weighted"),
                   backend="compiled")
    c.initialize(q0)
    toe, heel = c.task("left_toe"), c.task("left_heel")
    toe.release(0.0, 0.2)
    states = list(random_states(model, q0, 7, seed=7))
    phases = []
    for k, t in enumerate([0.05, 0.15, 0.25, 0.3, 0.345, 0.35, 0.6]):
        if t == 0.3:
            heel.release(0.3, 0.04)  # the whole foot off: its group has no active member
        if t == 0.35:
            toe.make_contact(0.346)  # touchdown ramp of the toe alone
        q, v = states[k]
        model.update(q, v)
        ctx = TaskContext(model=model, layout=c.layout, t=t, dt=1e-3, bias=model.h.copy())
        assert_terms_equal(c, ctx, t, q, v)
        out = c.step(t, q0, np.zeros(model.nv))
        assert out.ok and out.fallback is None
        phases.append((toe.contact.active, toe.contact.fz_max, heel.contact.active))
    assert c.fallbacks["safe"] == 0
    nominal = toe.fz_max_nominal
    assert phases[0][0] and 0 < phases[0][1] < nominal       # the toe's release ramp
    assert not phases[2][0] and phases[3][2]                  # the toe released, the heel not
    assert not phases[4][0] and not phases[4][2]              # the whole foot released
    assert phases[5][0] and 0 < phases[5][1] < nominal and not phases[5][2]  # touchdown ramp
    assert phases[6][1] == nominal


@pytest.mark.parametrize("variant", [None, "hierarchical"])
def test_foot_lift_as_exact_as_python(variant):
    """biped_foot_lift (release ramps, a swing foot, touchdown ramps, the force share
    following the contacts) in the plant through the release, the swing and the touchdown,
    every step in the kernel: torques as close to the exact (DAQP) ones as the Python path's."""
    path = ROOT / "scenarios" / "biped_foot_lift.yaml"
    controllers = []
    for solver, backend in (("proxsuite", "python"), ("proxsuite", "compiled"),
                            ("daqp", "python")):
        sc = load_scenario(path, variant=variant)
        formulation = make_formulation(sc.controller.formulation.name, solver)
        c = Controller(sc.model, sc.controller.tasks, formulation, backend=backend)
        c.initialize(sc.q0)
        controllers.append(c)
    python, compiled, _ = controllers
    sc.plant.reset(sc.q0)
    switches: list[bool] = []
    worst = np.zeros(2)
    substeps = max(1, round(python.dt / sc.plant.timestep))
    for k in range(5200):  # release at 2.0 s, touchdown at 4.7 s, its ramp until 5.0 s
        t = k * python.dt
        q, v = sc.plant.joint_state()
        a, b, e = (c.step(t, q, v) for c in controllers)
        assert a.ok and b.ok and e.ok and b.fallback is None
        worst = np.maximum(worst, [np.abs(a.tau - e.tau).max(), np.abs(b.tau - e.tau).max()])
        states = [c.task("right_toe").contact.active for c in controllers]
        assert states[0] == states[1] == states[2]
        if not switches or states[0] != switches[-1]:
            switches.append(states[0])
        sc.plant.apply_torques(a.tau)
        sc.plant.step(substeps)
    assert switches == [True, False, True]  # released, then made again
    assert_as_accurate(*worst)
    assert compiled.fallbacks["safe"] == 0


def test_free_flyer_model_equals_pinocchio(tmp_path):
    """A free-flyer root (from a URDF) rebuilt in the kernel: M and h as Pinocchio's."""
    links = "".join(f'<link name="l{i}"><inertial><origin xyz="0 0 0.1"/><mass value="{1 + i}"/>'
                    f'<inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/>'
                    f'</inertial></link>' for i in range(3))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                     f'<child link="l{i}"/><origin xyz="0 0.1 0.2" rpy="0.1 0.2 0.3"/>'
                     f'<axis xyz="0.6 0 0.8"/><limit lower="-2" upper="2" effort="10" '
                     f'velocity="3"/></joint>' for i in (1, 2))
    path = tmp_path / "ff.urdf"
    path.write_text(f'<robot name="ff">{links}{joints}</robot>')
    model = RobotModel.from_urdf(path, root="free")
    q0 = model.neutral()
    c = Controller(model, [PostureTask("posture", level=1)], make_formulation("weighted"),
                   backend="compiled")
    c.initialize(q0)
    rng = np.random.default_rng(5)
    for _ in range(10):
        import pinocchio as pin

        q = pin.randomConfiguration(model.pin_model, -np.ones(model.nq), np.ones(model.nq))
        v = rng.standard_normal(model.nv)
        M, h, _ = c.compiled.kernel.model_terms(q, v)
        model.update(q, v)
        np.testing.assert_allclose(M, model.M, atol=1e-12)
        np.testing.assert_allclose(h, model.h, atol=1e-12)


# ---------------------------------------------------------------------------- force tasks
#: (solver, backend): Python ProxSuite, compiled, Python DAQP (the exact solution)
TRIO = (("proxsuite", "python"), ("proxsuite", "compiled"), ("daqp", "python"))


def scenario_controllers(name: str, *backends: tuple[str, str], formulation: str | None = None,
                         variant: str | None = None, friction: tuple[float, float] | None = None,
                         settings: tuple[str, ...] = ()):
    """A scenario's stack once per (solver, backend), each with its own task objects, in the
    scenario's formulation (or ``formulation``), on the controller's model (with ``friction``
    (b, τ_c) on every joint: a model that knows its joints' friction); and the scenario, its
    plant reset to q0. ``settings``: ``--set`` strings."""
    path = ROOT / "scenarios" / f"{name}.yaml"
    controllers = []
    for solver, backend in backends:
        sc = load_scenario(path, variant=variant, settings=list(settings))
        own = sc.controller.formulation
        model = sc.controller.model
        if friction is not None:
            model = model.with_parameters({}, {n: friction for n in model.joint_names})
        c = Controller(model, sc.controller.tasks,
                       make_formulation(formulation or own.name, solver, own.metric),
                       dt=sc.controller.dt, backend=backend)
        c.initialize(sc.q0)
        controllers.append(c)
    sc.plant.reset(sc.q0)
    return controllers, sc


def force_task(controller: Controller) -> ForceTask:
    (task,) = [t for t in controller.tasks if isinstance(t, ForceTask)]
    return task


def assert_force_state_equal(python: ForceTask, compiled: ForceTask, atol: float) -> None:
    """The state the Python task shows (the compiled one's: views of the kernel's) is Python's."""
    np.testing.assert_array_equal(compiled.in_force, python.in_force)
    np.testing.assert_array_equal(compiled.mask, python.mask)
    for name in ("integral", "switch_time", "switch_force", "desired", "commanded", "measured"):
        np.testing.assert_allclose(getattr(compiled, name), getattr(python, name), rtol=0,
                                   atol=atol, err_msg=name)
    assert compiled.switch_log == python.switch_log


def stack_terms_after_wrenches(controller: Controller, ctx: TaskContext) -> list:
    """Every task's terms, after the tasks' commanded wrenches joined the bias (the order of
    `Controller._evaluate`)."""
    for task in controller.tasks:
        task.begin_step(ctx)
    for task in controller.tasks:
        wrench_torque = task.generalized_force(ctx)
        if wrench_torque is not None:
            ctx.bias += wrench_torque
    return [task.compute_terms(ctx) for task in controller.tasks]


@pytest.mark.parametrize("name, settings", [
    ("wam_wall_push", ()), ("wam_wrench", ()), ("two_link_wall", ()),
    ("wam_wall_push", ("overrides.push.task_frame=local",)),
    ("wam_wrench", ("overrides.wrench.task_frame=wam_link4",)),
    ("wam_wall_push", ("overrides.push.task_frame=wam_link4",
                       "overrides.push.motion_compensation=0.5"))])
def test_force_task_terms_equal_python(name, settings):
    """The force task's rows (motion and zero-acceleration, their number set by the mode) and
    the torque rows, which see its Jᵀ blkdiag(R_t, R_t) F in the bias, as in Python at random
    states and F/T readings, t running over the wall push's approach, contact, ramp and
    release; in world axes, the frame's own and another frame's (``task_frame``). Each task's
    terms are compared after one evaluation of both stacks, in turn, so that the law (and its
    state: integral, modes, switch log, measured wrench in task axes) advances as often in
    each."""
    (python, compiled), sc = scenario_controllers(name, *TRIO[:2], settings=settings)
    py_task, c_task = force_task(python), force_task(compiled)
    model, kernel, dt = python.model, compiled.compiled.kernel, python.dt
    rng = np.random.default_rng(11)
    modes = set()
    for k, (q, v) in enumerate(random_states(model, sc.q0, 40, seed=2)):
        t = 0.13 * k
        sensors = {s: 4.0 * rng.standard_normal(3) for s in py_task.sensors}
        compiled.compiled.follow_references(t)  # as a step does first
        compiled.compiled.read_sensors(sensors)
        for i, task in enumerate(python.tasks):
            model.update(q, v)
            ctx = TaskContext(model=model, layout=python.layout, t=t, dt=dt,
                              bias=model.h.copy(), sensors=sensors)
            terms = stack_terms_after_wrenches(python, ctx)[i]
            compiled_terms = kernel.task_terms(i, t, q, v, dt)
            compiled.compiled.mode_switched()
            assert_same_terms(task.name, terms, compiled_terms)
            assert_force_state_equal(py_task, c_task, atol=1e-12)
            modes.add(tuple(py_task.in_force))
    if py_task.contact_threshold is not None:  # both modes, and both switches, were reached
        assert len(modes) == 2
        assert {m for _, _, m in py_task.switch_log} == {"force", "motion"}


@pytest.mark.parametrize("name, formulation, variant, friction", [
    ("wam_wall_push", "hierarchical", None, None), ("wam_wall_push", "weighted", None, None),
    ("wam_wall_push", "hierarchical", "observer_feedback", None),
    ("wam_wall_push", "hierarchical", "observer_feedback", (0.2, 0.3)),
    ("wam_wrench", "hierarchical", None, None), ("wam_wrench", "hierarchical", "baseline", None),
    ("wam_wrench", "hierarchical", "local_axes", None)])
def test_force_scenarios_as_exact_as_python(name, formulation, variant, friction):
    """The force scenarios in the plant, every step in the kernel (F/T feedback, the momentum
    observer's, with or without the model's joint friction, or open loop; the wall push's
    contact switch, ramp, sliding and release): torques as close to the exact (DAQP) ones as
    the Python path's, the same force state (measured wrench included) and the same mode
    switches at the same steps."""
    settings = ()
    if variant == "local_axes":  # the wrench in the flange's own axes (task_frame: local)
        variant, settings = None, ("overrides.wrench.task_frame=local",)
    (python, compiled, exact), sc = scenario_controllers(name, *TRIO, formulation=formulation,
                                                         variant=variant, friction=friction,
                                                         settings=settings)
    py_task, c_task = force_task(python), force_task(compiled)
    steps = round(sc.duration / python.dt)
    assert_as_accurate(*exact_agreement(python, compiled, exact, sc.plant, 0.0, steps,
                                        lambda: assert_force_state_equal(py_task, c_task, 1e-9)))
    assert compiled.fallbacks["safe"] == 0
    assert c_task.switch_log == py_task.switch_log == force_task(exact).switch_log
    # (with friction the model's b, τ_c are not the plant's, which has none: its estimate, and so
    # its switching, is off; what is checked then is that both paths compute the same)
    if py_task.contact_threshold is not None and friction is None:
        assert [m for _, _, m in py_task.switch_log] == ["force", "motion"]


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_force_rows_change_with_the_mode(wam, formulation):
    """Force axes x and z switching on contact and release, y the only motion axis: the task
    has 1 to 3 rows as the modes change, and the kernel's costs and cascade follow them:
    torques as close to the exact ones as the Python path's, the same switches."""
    q0 = wam.keyframe("ready")
    controllers = []
    for solver, backend in TRIO:
        push = ForceTask("push", "tool_tip", force_axes=[True, False, True, False, False, False],
                         motion_axes=[False, True, False, False, False, False],
                         force_sensor="ft_force", torque_sensor="ft_torque", force_kp=0.5,
                         force_ki=10.0, contact_threshold=2.0, ramp_time=0.05)
        push.set_reference(SetPoint([5.0, 0.0, 3.0, 0.0, 0.0, 0.0]))
        tasks = [TorqueLimitsTask("torques"), push,
                 PostureTask("posture", kp=25.0, kd=10.0, level=2)]
        c = Controller(wam.copy(), tasks, make_formulation(formulation, solver), backend=backend)
        c.initialize(q0)
        controllers.append(c)
    python, compiled, exact = controllers
    rows, worst = set(), np.zeros(2)
    for k in range(300):
        phase = 0.01 * k + np.arange(wam.nv)
        q, v = q0 + 0.01 * np.sin(phase), 0.1 * np.cos(phase)
        fx = 3.0 * np.sin(0.02 * k)  # into and out of contact
        sensors = {"ft_force": np.array([fx, 0.5, -fx]), "ft_torque": np.zeros(3)}
        a, b, e = (c.step(1e-3 * k, q, v, sensors) for c in controllers)
        assert a.ok and b.ok and e.ok and b.fallback is None
        worst = np.maximum(worst, [np.abs(a.tau - e.tau).max(), np.abs(b.tau - e.tau).max()])
        task = force_task(compiled)
        rows.add(int(np.sum(task.mask | task.in_force)))
    assert_as_accurate(*worst)
    assert rows == {1, 2, 3}
    assert compiled.fallbacks["safe"] == 0
    log = force_task(python).switch_log
    assert force_task(compiled).switch_log == log == force_task(exact).switch_log
    assert len(log) >= 2


@pytest.mark.parametrize("variant", [None, "observer_feedback"])
def test_a_failed_step_leaves_the_force_state_as_it_was(variant, monkeypatch):
    """Kernel steps that fail after the force law ran (a NaN in the kernel's posture target: a
    non-finite term) send the safe torque and leave the force task's state as it was before
    the step (modes, integral, switch times and forces, the wrench and, with ``feedback:
    observer``, the momentum observer's residual): over [0.55, 0.6) s, which holds the contact
    switch, and at 2 s, mid-push. Until then the state is a Python controller's on the same
    plant; `ForceTask.reset` resets the kernel's state too."""
    (python, compiled), sc = scenario_controllers("wam_wall_push", *TRIO[:2], variant=variant)
    kernel, kernel_step = compiled.compiled.kernel, compiled.compiled.step
    (posture,) = [i for i, t in enumerate(compiled.tasks) if isinstance(t, PostureTask)]
    target = compiled.tasks[posture].reference.value
    zero = np.zeros_like(target)
    failing = set(range(550, 600)) | {2000}

    def step(t, q, v, dt, sensors=None):
        if round(t / dt) not in failing:
            return kernel_step(t, q, v, dt, sensors)
        kernel.set_posture_sample(posture, np.full_like(target, np.nan), zero, zero)
        try:
            return kernel_step(t, q, v, dt, sensors)
        finally:
            kernel.set_posture_sample(posture, target, zero, zero)

    monkeypatch.setattr(compiled.compiled, "step", step)
    py_task, c_task = force_task(python), force_task(compiled)
    plant, names = sc.plant, python.sensor_names
    names_of_state = ("in_force", "integral", "switch_time", "switch_force", "desired",
                      "commanded", "measured")

    def state() -> list[np.ndarray]:
        out = [np.array(getattr(c_task, n)) for n in names_of_state]
        if c_task._observer is not None:
            out.append(np.array(c_task._observer.r))
        return out

    for k in range(2100):
        t = k * python.dt
        q, v = plant.joint_state()
        sensors = {n: plant.sensor(n) for n in names}
        a = python.step(t, q, v, sensors)
        before = state()
        b = compiled.step(t, q, v, sensors)
        assert a.ok and b.ok == (k not in failing), k
        if k in failing:
            assert b.fallback == "safe" and "posture" in b.status
            for was, now in zip(before, state(), strict=True):
                np.testing.assert_array_equal(now, was, err_msg=f"step {k}")
        elif k < min(failing):
            assert_force_state_equal(py_task, c_task, atol=1e-9)
            if py_task._observer is not None:
                np.testing.assert_allclose(c_task._observer.r, py_task._observer.r, atol=1e-9)
        plant.apply_torques(a.tau)
        plant.step()
    assert compiled.fallbacks["safe"] == len(failing)
    for task in (py_task, c_task):  # back to the approach: the next step switches again
        task.reset()
    q, v = plant.joint_state()
    sensors = {n: plant.sensor(n) for n in names}
    assert python.step(2.1, q, v, sensors).ok and compiled.step(2.1, q, v, sensors).ok
    assert c_task.switch_log == py_task.switch_log
    if variant is None:  # the F/T reading switches at once; the observer restarts from r = 0
        assert c_task.switch_log == [(2.1, 0, "force")]


def test_force_task_missing_reading_raises_as_python():
    (python, compiled), sc = scenario_controllers("wam_wall_push", *TRIO[:2])
    q, v = sc.plant.joint_state()
    for sensors in ({}, None, {"ft_force": np.zeros(3)}):
        with pytest.raises(KeyError) as expected:
            python.step(0.0, q, v, sensors)
        with pytest.raises(KeyError) as err:
            compiled.step(0.0, q, v, sensors)
        assert str(err.value) == str(expected.value)
        assert "ft_torque" in str(err.value)


# ---------------------------------------------------------------------------- refusals
def test_uncompilable_stacks_say_why(wam):
    q0 = wam.keyframe("ready")
    tasks = wam_stack(wam, q0)
    lowered = wam_stack(wam, q0)
    lowered[0] = JointLimitsTask("limits", max_acceleration=20.0, level=1)
    auto = Controller(wam, lowered, make_formulation("hierarchical"))  # the default: Python,
    auto.initialize(q0)                                                # saying why
    assert auto.path == "python" and "an inequality at level 1" in auto.not_compiled
    c = Controller(wam, lowered, make_formulation("hierarchical"), backend="compiled")
    with pytest.raises(NotCompilableError, match="'limits': an inequality at level 1"):
        c.initialize(q0)
    tasks[2].task_frame = "local"  # compiled: a frame task's axes may be any frame's
    c = Controller(wam, tasks, make_formulation("weighted"), backend="compiled")
    c.initialize(q0)
    assert c.path == "compiled"
    pushes = [ForceTask("local", "tool_tip", force_axes=[True] + [False] * 5,
                        task_frame="local", level=2)]  # and so may a force task's
    c = Controller(wam, wam_stack(wam, q0) + pushes, make_formulation("weighted"),
                   backend="compiled")
    c.initialize(q0)
    assert c.path == "compiled"
    with pytest.raises(ValueError, match="backend must be one of auto, compiled, python"):
        Controller(wam, tasks, make_formulation("weighted"), backend="cuda")


def test_yaml_backend_compiled_on_an_uncovered_stack_names_the_key(tmp_path):
    text = WAM_CIRCLE.read_text()
    path = tmp_path / "wam_circle.yaml"
    text = text.replace("robot: robots/", f"robot: {ROOT}/robots/").replace(
        "scene: robots/", f"scene: {ROOT}/robots/").replace("stack: tasks/",
                                                            f"stack: {ROOT}/tasks/")
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as err:
        load_scenario(path, settings=["controller.backend=compiled",
                                      "overrides.limits.level=1"])
    message = str(err.value)
    assert str(path) in message and "controller.backend" in message
    assert "'limits': an inequality at level 1" in message


def test_a_stale_kernel_is_refused(wam, monkeypatch):
    """A kernel built from another kernel.cpp (edited since the build) is not used silently."""
    from wbc.compiled import _kernel

    monkeypatch.setattr(_kernel, "source_sha256", "0" * 64)
    c = Controller(wam, wam_stack(wam, wam.keyframe("ready")), make_formulation("weighted"),
                   backend="compiled")
    with pytest.raises(NotCompilableError, match="built from another version"):
        c.initialize(wam.keyframe("ready"))


def test_compiled_step_built_only_for_the_controllers_objects(wam):
    """CompiledStep reads the initialised tasks (targets 'initial', limits, gains)."""
    q0 = wam.keyframe("ready")
    c = Controller(wam, wam_stack(wam, q0), make_formulation("weighted"))
    c.initialize(q0)
    step = CompiledStep(c)
    assert step.levels == 2 and len(step._syncs) == 2
