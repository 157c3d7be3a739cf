"""The three formulations on the WAM: strict priorities, equivalence with OSC, solver agreement."""

import numpy as np
import pytest

from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.qp import available_solvers
from wbc.references import FixedOrientation, SetPoint
from wbc.tasks.base import LinearTerm, Task
from wbc.tasks.com import CoMTask
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask


def wam_stack(limits: bool = True, posture_target: str | list = "ready", posture_kp=25.0,
              extra=()):
    tasks = []
    if limits:
        tasks += [JointLimitsTask("limits", max_acceleration=20.0), TorqueLimitsTask("torques")]
    tasks += [FramePoseTask("tool", "ee", kp=400.0, kd=40.0, level=1),
              PostureTask("posture", kp=posture_kp, target=posture_target, level=2), *extra]
    return tasks


def controller(wam, tasks, formulation: str, solver: str = "proxsuite", metric="dynamic",
               q0=None, backend: str = "auto"):
    c = Controller(wam, tasks, make_formulation(formulation, solver, metric), dt=1e-3,
                   backend=backend)
    c.initialize(wam.keyframe("ready") if q0 is None else q0)
    return c


def far_target(task: FramePoseTask, wam, shift, q=None) -> None:
    """Hold the tool's orientation at q (default: ready) and shift its position."""
    wam.update(wam.keyframe("ready") if q is None else q, np.zeros(7))
    task.set_reference(PoseReference(SetPoint(wam.frame_position("ee") + np.asarray(shift)),
                                     FixedOrientation(wam.frame_rotation("ee").copy())))


def states(wam, count: int, seed: int = 1, speed: float = 0.5):
    rng = np.random.default_rng(seed)
    ready = wam.keyframe("ready")
    for _ in range(count):
        yield ready + rng.uniform(-0.3, 0.3, 7), rng.uniform(-speed, speed, 7)


def level1_image(c: Controller, out) -> np.ndarray:
    """A₁ x for the level-1 task at the solution (what a lower level must not change)."""
    from wbc.tasks.base import TaskContext

    ctx = TaskContext(c.model, c.layout, 0.0, c.dt, c.model.h.copy())
    term = c.task("tool").compute(ctx)
    return term.A @ out.solution.x, term.b


@pytest.mark.parametrize("solver", ["proxsuite", "daqp"])
def test_lower_levels_cannot_change_higher_ones(wam, solver) -> None:
    """With level 1 in conflict with the hard limits, changing level 2 or adding level 3 leaves
    level 1's achieved task acceleration A₁ x unchanged (to 1e-8)."""
    for q, v in states(wam, 5):
        images = []
        variants = [dict(), dict(posture_target=[0.5, 0.2, -0.4, 1.5, 0.3, 0.1, -0.2]),
                    dict(posture_kp=400.0),
                    dict(extra=[CoMTask("com", kp=50.0, level=3)])]
        for kwargs in variants:
            tasks = wam_stack(**kwargs)
            c = controller(wam, tasks, "hierarchical", solver)
            far_target(c.task("tool"), wam, [0.6, 0.0, -0.4])  # demands more than the limits
            out = c.step(0.0, q, v)
            assert out.ok, out.status
            Ax, b = level1_image(c, out)
            images.append(Ax)
        assert np.linalg.norm(images[0] - b) > 1e-3  # level 1 really is in conflict
        for other in images[1:]:
            np.testing.assert_allclose(other, images[0], atol=1e-8, rtol=0)


def test_hierarchical_with_mass_metric_equals_osc(wam) -> None:
    """No inequality: HQP with the M metric gives OSC's torques (1e-6 relative)."""
    for q, v in states(wam, 10, seed=4, speed=0.1):
        taus = []
        for form in ("hierarchical", "osc"):
            c = controller(wam, wam_stack(limits=False, posture_target=list(q)), form)
            far_target(c.task("tool"), wam, [0.01, -0.01, 0.01], q)
            out = c.step(0.3, q, v)
            assert out.ok and out.solution.clipped == 0
            taus.append(out.tau)
        np.testing.assert_allclose(taus[0], taus[1], rtol=0, atol=1e-6 * np.abs(taus[1]).max())


def test_kinematic_metric_differs_from_osc(wam) -> None:
    """The kinematic metric resolves the null space differently (the test above can fail)."""
    q, v = next(states(wam, 1, seed=4, speed=0.1))
    taus = []
    for form, metric in (("hierarchical", "kinematic"), ("osc", "dynamic")):
        c = controller(wam, wam_stack(limits=False, posture_target=list(q)), form,
                       metric=metric)
        far_target(c.task("tool"), wam, [0.01, -0.01, 0.01], q)
        taus.append(c.step(0.3, q, v).tau)
    assert np.abs(taus[0] - taus[1]).max() > 1e-3


def test_weighted_qp_approaches_osc_as_the_weight_ratio_grows(wam) -> None:
    q, v = next(states(wam, 1, seed=8, speed=0.1))
    c = controller(wam, wam_stack(limits=False, posture_target=list(q)), "osc")
    far_target(c.task("tool"), wam, [0.01, -0.01, 0.01], q)
    tau_osc = c.step(0.3, q, v).tau
    errors = []
    for ratio in (1e1, 1e3, 1e5):
        tasks = wam_stack(limits=False, posture_target=list(q))
        tasks[-1].weight = 1.0 / ratio
        c = controller(wam, tasks, "weighted")
        far_target(c.task("tool"), wam, [0.01, -0.01, 0.01], q)
        errors.append(np.linalg.norm(c.step(0.3, q, v).tau - tau_osc))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3 * np.linalg.norm(tau_osc)


@pytest.mark.parametrize("backend", ["auto", "python"])
@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_every_solver_gives_the_same_torques(wam, formulation, backend) -> None:
    """The wam_circle stack, at states where a joint-acceleration bound is active. On the
    default path the named solvers solve the QPs the kernel poses (a level of the hierarchy in
    the null-space coordinates of the levels above, scaled to max |H_ii| = 1), where their
    absolute tolerance of 1e-7 reaches the torques as about 1e-6 of their size; the kernel's
    own path ("proxsuite") is exact."""
    atol = 1e-5 if backend == "python" else 1e-4
    solvers = available_solvers()
    assert {"proxsuite", "daqp", "osqp", "quadprog"} <= set(solvers)
    for q, v in states(wam, 3, seed=9):
        taus = {}
        for solver in ("proxsuite", "daqp", "osqp", "quadprog"):
            c = controller(wam, wam_stack(), formulation, solver, backend=backend)
            far_target(c.task("tool"), wam, [0.3, 0.0, -0.2])
            out = c.step(0.0, q, v)
            assert out.ok, f"{solver}: {out.status}"
            taus[solver] = out.tau
        for solver, tau in taus.items():
            np.testing.assert_allclose(tau, taus["proxsuite"], atol=atol, rtol=0,
                                       err_msg=solver)


class _Rows(Task):
    """Given rows as an equality A x = b (the active bounds of a solution, fixed)."""

    def __init__(self, name: str, A: np.ndarray, b: np.ndarray, level: int = 0) -> None:
        super().__init__(name, level)
        self.A, self.b = A, b

    def compute(self, ctx):
        return LinearTerm.eq(self.A, self.b)


@pytest.mark.parametrize("backend", ["auto", "python"])
def test_hierarchical_with_mass_metric_equals_osc_with_an_active_inequality(wam, backend):
    """The posture asks more joint acceleration than the bounds allow, so bounds are active at
    the hierarchy's solution (level 2, below the tool's position). The analytic OSC with those
    bounds' rows as equalities above the tool (an OSC knows no inequality) must give the same
    torques: the hierarchy's posture is then the M-closest acceleration to the posture's on
    the affine set the active bounds and the tool leave, which is what OSC's dynamically
    consistent null-space projection gives (1e-6 relative)."""
    from wbc.tasks.base import TaskContext
    from wbc.tasks.frame_position import FramePositionTask

    checked = 0
    for q, v in states(wam, 6, seed=11, speed=0.2):
        target = q + 0.3 * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
        tasks = [JointLimitsTask("limits", max_acceleration=20.0),
                 FramePositionTask("tool", "ee", kp=100.0, kd=20.0, level=1),
                 PostureTask("posture", kp=25.0, target=list(target), level=2)]
        hqp = controller(wam, tasks, "hierarchical", q0=q, backend=backend)
        out = hqp.step(0.0, q, v)
        assert out.ok, out.status
        x = out.solution.x
        ctx = TaskContext(hqp.model, hqp.layout, 0.0, hqp.dt)
        rows = [(term.A, term.lower, term.upper) for term in hqp.task("limits").compute_terms(ctx)]
        A = np.vstack([r[0] for r in rows])
        lower, upper = np.concatenate([r[1] for r in rows]), np.concatenate([r[2] for r in rows])
        Ax = A @ x
        at_lower, at_upper = np.abs(Ax - lower) < 1e-7, np.abs(Ax - upper) < 1e-7
        active = at_lower | at_upper
        assert 1 <= active.sum() <= 3  # some bound binds; the tool stays achievable
        bound = np.where(at_lower, lower, upper)[active]
        osc_tasks = [_Rows("active", A[active], bound),
                     FramePositionTask("tool", "ee", kp=100.0, kd=20.0, level=1),
                     PostureTask("posture", kp=25.0, target=list(target), level=2)]
        osc = controller(wam, osc_tasks, "osc", q0=q, backend=backend)
        ref = osc.step(0.0, q, v)
        assert ref.ok and ref.solution.clipped == 0
        np.testing.assert_allclose(out.tau, ref.tau, rtol=0,
                                   atol=1e-6 * np.abs(ref.tau).max())
        checked += 1
    assert checked == 6
