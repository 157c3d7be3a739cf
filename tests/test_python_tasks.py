"""Task types defined in Python only run inside the compiled step, beside the built-in tasks.

The two task types below exist only in this file: a `Task` subclass whose `compute` returns a
`LinearTerm`, registered for YAML. They are checked against independent references: the
closed form of the term they ask for (a joint that converges to its centre as the second-order
system it defines; a tool height held while the built-in tasks run), the built-in posture task
that a Python posture with the same closed form must reproduce exactly, and the Python path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wbc.config import load_scenario
from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.resources import data_root
from wbc.scenario import run
from wbc.tasks.base import TASK_TYPES, LinearTerm, Task, TaskContext, register_task
from wbc.tasks.posture import PostureTask

ROOT = data_root()


class JointCentringTask(Task):
    """One joint driven to a centre: v̇_j = k_p (q_c − q_j) − k_d v_j [rad/s²] (one row)."""

    def __init__(self, name: str, joint: str, centre: float = 0.0, kp: float = 25.0,
                 kd: float = 10.0, level: int = 2, weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        self.joint, self.centre, self.kp, self.kd = joint, float(centre), kp, kd

    def initialize(self, model, q0) -> None:
        self.iq, self.iv = model.joint_index(self.joint)

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model = ctx.model
        A = np.zeros((1, ctx.layout.n))
        A[0, self.iv] = 1.0
        b = np.array([self.kp * (self.centre - model.q[self.iq]) - self.kd * model.v[self.iv]])
        return LinearTerm.eq(A, b)


class ToolHeightTask(Task):
    """A frame's height z held at ``height`` [m]: J_z v̇ = k_p (z* − z) − k_d ż − J̇_z v."""

    def __init__(self, name: str, frame: str, height: float, kp: float = 400.0,
                 kd: float = 40.0, level: int = 1, weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        self.frame, self.height, self.kp, self.kd = frame, float(height), kp, kd

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model = ctx.model
        J = model.frame_jacobian(self.frame)[2]
        z, dz = model.frame_position(self.frame)[2], model.frame_velocity(self.frame)[2]
        A = np.zeros((1, ctx.layout.n))
        A[0, ctx.layout.dv] = J
        b = np.array([self.kp * (self.height - z) - self.kd * dz
                      - model.frame_drift(self.frame)[2]])
        return LinearTerm.eq(A, b)


class PythonPosture(Task):
    """The built-in posture's closed form, written here: S v̇ = k_p (q* − q) − k_d v (actuated
    joints of a fixed base)."""

    def __init__(self, name: str, target: np.ndarray, kp: float, kd: float,
                 level: int = 2, weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        self.target, self.kp, self.kd = np.asarray(target, float), kp, kd

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model = ctx.model
        A = np.zeros((model.na, ctx.layout.n))
        A[:, ctx.layout.dv] = model.S
        i = model.actuated
        return LinearTerm.eq(A, self.kp * (self.target[i] - model.q[i]) - self.kd * model.v[i])


for _name, _cls in (("test_joint_centring", JointCentringTask),
                    ("test_tool_height", ToolHeightTask)):
    if _name not in TASK_TYPES:
        register_task(_name)(_cls)


def _scenario(tmp_path: Path, stack_lines: list[str], scenario_lines: list[str],
              name: str = "s") -> Path:
    stack = tmp_path / f"{name}_stack.yaml"
    stack.write_text("description: a stack with a Python-defined task\ntasks:\n"
                     + "".join(f"  - {line}\n" for line in stack_lines))
    path = tmp_path / f"{name}.yaml"
    path.write_text("\n".join(scenario_lines + [f"stack: {stack}"]) + "\n")
    return path


WAM = ["{name: limits, type: joint_limits, level: 0, max_acceleration: 20.0}",
       "{name: torques, type: torque_limits, level: 0}",
       "{name: tool, type: frame_pose, frame: ee, level: 1, kp: 400, kd: 40}",
       "{name: posture, type: posture, level: 3, kp: 25, kd: 10, target: ready}"]
WAM_SCENARIO = ["description: WAM holding its tool pose, a Python task below it",
                "robot: robots/wam/wam.xml", "scene: robots/wam/scene.xml",
                "initial: {q: ready}", "duration: 1.5"]


@pytest.mark.parametrize("formulation", ["hierarchical", "weighted"])
def test_joint_centring_in_the_null_space_of_the_tool_on_the_wam(tmp_path, formulation):
    """J1 goes to its centre (the redundant arm can: J1 about the base axis moves the tool
    unless the others compensate, which the tool task makes them do) while the tool holds its
    pose; everything in the kernel, the Python term inside the compiled step."""
    centre = 0.3
    path = _scenario(tmp_path, WAM + [f"{{name: centring, type: test_joint_centring, "
                                      f"joint: wam_j3, centre: {centre}, kp: 25, kd: 10, "
                                      "level: 2, weight: 1.0e-2}"],
                     WAM_SCENARIO + [f"controller: {{formulation: {formulation}}}"])
    scenario = load_scenario(path)
    controller = scenario.controller
    assert controller.path == "compiled", controller.not_compiled
    assert [t for _, t in controller.compiled.python_terms.tasks] == [controller.task("centring")]
    result = run(scenario)
    iq, _ = scenario.model.joint_index("wam_j3")
    q = result.series["q"][:, iq]
    assert abs(q[0] - centre) > 0.25  # it starts away from the centre ...
    assert abs(q[-1] - centre) < 0.02  # ... and reaches it
    assert result.metrics["tool.position_rms_mm"] < 0.5
    assert result.metrics["tool.orientation_rms_deg"] < 0.5
    assert controller.fallbacks["safe"] == 0
    assert result.passed, [c.describe() for c in result.checks if not c.passed]


def test_tool_height_on_the_wam_matches_the_python_path(tmp_path):
    """A Python task reading the model's frames (its terms computed on first use) at level 1
    with the built-in tasks: at every state of a closed-loop run, the compiled step's torque
    equals the Python path's (which stops at ProxSuite's tolerance: 1e-5 of the torques). The
    target (2 cm above the tool in `ready`) keeps every bound inactive: where the acceleration
    bounds clip the top level, its optimum is a set, which the two paths leave by different
    tolerances (a choice between optima, not a difference in the terms)."""
    stack = [WAM[0], WAM[1],
             "{name: height, type: test_tool_height, frame: ee, height: 0.52, level: 1}",
             "{name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}"]
    path = _scenario(tmp_path, stack, WAM_SCENARIO[:-1] + ["duration: 0.6"])
    scenario, python = load_scenario(path), load_scenario(path, settings=[
        "controller.backend=python"])
    python.controller.initialize(python.q0)
    worst = [0.0, 0.0]

    def compare(t, plant, controller, out):
        q, v = plant.joint_state(t)
        reference = python.controller.step(t, q, v).tau
        worst[0] = max(worst[0], float(np.abs(out.tau - reference).max()))
        worst[1] = max(worst[1], float(np.abs(reference).max()))

    run(scenario, on_step=compare)
    assert scenario.controller.path == "compiled"
    assert worst[0] < 1e-5 * worst[1]


def test_tool_height_is_reached_in_closed_loop(tmp_path):
    path = _scenario(tmp_path, [WAM[0], WAM[1],
                                "{name: height, type: test_tool_height, frame: ee, "
                                "height: 0.55, level: 1}",
                                "{name: posture, type: posture, level: 2, kp: 25, kd: 10, "
                                "target: ready}"], WAM_SCENARIO[:-1] + ["duration: 2.0"])
    scenario = load_scenario(path)
    z0 = scenario.model.copy()
    z0.update(scenario.q0, np.zeros(scenario.model.nv))
    assert abs(z0.frame_position("ee")[2] - 0.55) > 0.04
    seen = []
    run(scenario, on_step=lambda t, plant, controller, out: seen.append(
        controller.model.frame_position("ee")[2]))
    assert abs(seen[-1] - 0.55) < 1e-3
    assert scenario.controller.path == "compiled"


def test_python_posture_equals_the_builtin_posture(wam):
    """The same closed form as a Python task and as the built-in posture: the same torques at
    every state (the Python term enters the kernel's QP as the built-in's does)."""
    from wbc.tasks.frame_pose import FramePoseTask
    from wbc.tasks.joint_limits import JointLimitsTask

    rng = np.random.default_rng(3)
    q_ready = wam.keyframe("ready")
    taus = []
    for posture in (PostureTask("posture", level=2, kp=25.0, kd=10.0, target=q_ready),
                    PythonPosture("posture", q_ready, 25.0, 10.0, level=2)):
        tasks = [JointLimitsTask("limits", level=0, max_acceleration=20.0),
                 FramePoseTask("tool", frame="ee", level=1, kp=400.0, kd=40.0), posture]
        controller = Controller(wam.copy(), tasks, make_formulation("hierarchical"),
                                backend="compiled")
        controller.initialize(q_ready)
        out = []
        for k in range(5):
            q = q_ready + 0.1 * rng.standard_normal(7) * (k > 0)
            v = 0.3 * rng.standard_normal(7) * (k > 0)
            out.append(controller.step(0.01 * k, q, v).tau)
        taus.append(np.array(out))
        rng = np.random.default_rng(3)
    np.testing.assert_allclose(taus[1], taus[0], rtol=1e-9, atol=1e-9)


def test_inequality_rows_that_change_in_number(wam):
    """A Python inequality at level 0 whose number of rows changes between steps (0, 1, 2)."""
    from wbc.tasks.frame_pose import FramePoseTask

    class Cap(Task):
        is_constraint = True

        def compute(self, ctx):
            rows = int(ctx.t * 100) % 3
            A = np.zeros((rows, ctx.layout.n))
            A[np.arange(rows), np.arange(rows)] = 1.0
            return LinearTerm.ineq(A, np.full(rows, -1.0), np.full(rows, 1.0))

    tasks = [Cap("cap", level=0), FramePoseTask("tool", frame="ee", level=1, kp=400.0, kd=40.0)]
    controller = Controller(wam.copy(), tasks, make_formulation("weighted"), backend="compiled")
    q = wam.keyframe("ready")
    controller.initialize(q)
    for k in range(6):
        out = controller.step(0.01 * k, q, np.zeros(7))
        assert out.ok
        rows = k % 3
        assert np.all(np.abs(out.solution.x[:rows]) <= 1.0 + 1e-6)
    assert controller.fallbacks["safe"] == 0


def test_a_non_finite_python_term_is_named_and_never_reaches_the_plant(wam):
    from wbc.tasks.frame_pose import FramePoseTask

    class Broken(Task):
        def compute(self, ctx):
            return LinearTerm.eq(np.zeros((1, ctx.layout.n)), np.array([np.nan]))

    tasks = [FramePoseTask("tool", frame="ee", level=1, kp=400.0, kd=40.0),
             Broken("broken", level=2)]
    controller = Controller(wam.copy(), tasks, make_formulation("hierarchical"), backend="compiled")
    q = wam.keyframe("ready")
    controller.initialize(q)
    out = controller.step(0.0, q, np.zeros(7))
    assert not out.ok and out.fallback == "safe"
    assert np.all(np.isfinite(out.tau))
    assert "broken" in out.status
    assert "non-finite task term" in out.status and controller.fallbacks["safe"] == 1


class Pushes(Task):
    """A Python-only task that commands a wrench: F [N] at the tool, world axes (τ_F = Jᵀ F),
    and no rows of its own."""

    def __init__(self, name: str, force: list[float], level: int = 1) -> None:
        super().__init__(name, level)
        self.force = np.asarray(force, dtype=float)

    def compute(self, ctx):
        return LinearTerm.eq(np.zeros((0, ctx.layout.n)), np.zeros(0))

    def generalized_force(self, ctx):
        return ctx.model.frame_jacobian("ee")[:3].T @ self.force


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_a_python_task_commanding_a_wrench_runs_in_the_compiled_step(wam, formulation):
    """Its τ_F joins the bias the kernel's torque rows and torques see: with the posture's
    accelerations unchanged the torque grows by exactly Jᵀ F (Pinocchio's Jacobian, here), on
    the compiled path as on the Python one; its force changed from Python acts at the next
    step."""
    q0 = wam.keyframe("ready")
    wam.update(q0, np.zeros(wam.nv))
    J = wam.frame_jacobian("ee")[:3].copy()
    taus = {}
    for backend in ("compiled", "python"):
        for force in ([0.0, 0.0, 0.0], [3.0, -2.0, -5.0]):
            tasks = [PostureTask("posture", level=1), Pushes("pushes", force, level=1)]
            c = Controller(wam.copy(), tasks, make_formulation(formulation), backend=backend)
            c.initialize(q0)
            assert c.path == backend, c.not_compiled
            out = c.step(0.0, q0, np.zeros(wam.nv))
            assert out.ok and out.fallbacks == ()
            taus[backend, force[2]] = out.tau
        c.tasks[1].force = np.array([0.0, 0.0, 10.0])
        later = c.step(0.001, q0, np.zeros(wam.nv)).tau
        np.testing.assert_allclose(later - taus[backend, 0.0], J.T @ [0.0, 0.0, 10.0],
                                   atol=1e-8)
    for backend in ("compiled", "python"):
        np.testing.assert_allclose(taus[backend, -5.0] - taus[backend, 0.0],
                                   J.T @ [3.0, -2.0, -5.0], atol=1e-8)
    np.testing.assert_allclose(taus["compiled", -5.0], taus["python", -5.0], atol=1e-7)


BIPED = ROOT / "scenarios" / "biped_stand.yaml"


class BasePitchTask(JointCentringTask):
    """The planar biped's base pitch (q[2], v[2]: slide x, slide z, hinge y) driven to
    ``centre``, as `JointCentringTask` drives a joint."""

    def initialize(self, model, q0) -> None:
        self.iq = self.iv = 2


def test_a_python_torso_task_balances_the_biped():
    """On the biped standing on its four contacts (a planar floating base), the built-in torso
    pitch task replaced by a Python one at level 1: the torso, pitched 0.03 rad at the start,
    comes upright and the scenario's own thresholds (CoM, slip, falls) hold, in the kernel."""
    scenario = load_scenario(BIPED, quick=True)
    base = scenario.controller
    tasks = [t for t in base.tasks if t.name != "torso"]
    torso = BasePitchTask("torso_pitch", joint="", centre=0.0, kp=100.0, kd=20.0, level=1,
                          weight=1.0)
    controller = Controller(scenario.model, tasks + [torso], base.formulation, dt=base.dt)
    scenario.controller = controller
    result = run(scenario)
    assert controller.path == "compiled", controller.not_compiled
    assert controller.fallbacks["safe"] == 0
    pitch = result.series["q"][:, 2]
    assert abs(pitch[0] - 0.03) < 1e-6 and abs(pitch[-1]) < 1e-3
    assert result.passed, [c.describe() for c in result.checks if not c.passed]


TASK_FILE = '''
import numpy as np
from wbc.tasks.base import LinearTerm, Task, register_task


@register_task("file_joint_damping")
class JointDamping(Task):
    """v̇ = −k_d v on every joint (one file, loaded by the stack's task_types)."""

    def __init__(self, name: str, kd: float = 5.0, level: int = 3,
                 weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        self.kd = kd

    def compute(self, ctx):
        A = np.zeros((ctx.model.nv, ctx.layout.n))
        A[:, ctx.layout.dv] = np.eye(ctx.model.nv)
        return LinearTerm.eq(A, -self.kd * ctx.model.v)
'''


def test_a_stack_loads_its_task_types_from_a_python_file(tmp_path):
    (tmp_path / "my_tasks.py").write_text(TASK_FILE)
    stack = tmp_path / "stack.yaml"
    stack.write_text("task_types: [my_tasks.py]\ntasks:\n" + "".join(
        f"  - {line}\n" for line in WAM[:3] + [
            "{name: damping, type: file_joint_damping, kd: 5.0, level: 2}"]))
    path = tmp_path / "s.yaml"
    path.write_text("\n".join(WAM_SCENARIO[:-1] + ["duration: 0.3", f"stack: {stack}"]) + "\n")
    scenario = load_scenario(path)
    assert scenario.controller.path == "compiled"
    assert type(scenario.controller.task("damping")).__name__ == "JointDamping"
    assert run(scenario).passed


@pytest.mark.parametrize("content, message", [
    (None, "file not found: missing.py"),
    ("raise RuntimeError('boom')", "importing .*bad.py failed: RuntimeError: boom"),
])
def test_task_type_files_that_fail_are_named(tmp_path, content, message):
    from wbc.config import ConfigError

    name = "missing.py" if content is None else "bad.py"
    if content is not None:
        (tmp_path / name).write_text(content)
    stack = tmp_path / "stack.yaml"
    stack.write_text(f"task_types: [{name}]\ntasks:\n  - {WAM[2]}\n")
    path = tmp_path / "s.yaml"
    path.write_text("\n".join(WAM_SCENARIO + [f"stack: {stack}"]) + "\n")
    with pytest.raises(ConfigError, match=message) as info:
        load_scenario(path)
    assert "stack.yaml:1" in str(info.value)
