"""The compiled step, the default path: the whole control step in one C++ call
(``controller.backend: auto``, the default, or ``compiled``).

Why. On the 7-DOF arms the Python step costs 200–500 µs, of which Pinocchio takes about 5 and
the QP solver 10–40: the rest is several hundred NumPy and binding calls of 0.2–3 µs each
(benchmarks/PROFILE.md). No rearrangement of Python calls gets near TSID's or placo's
10–30 µs; one compiled call per step does. `wbc/compiled/src/kernel.cpp` is that call: Pinocchio's
C++ algorithms, the tasks' terms, the weighted or hierarchical QP's costs with their
singularity damping, and the QP, on buffers allocated once. The hard equalities are eliminated
(x = x₀ + Z y) and each QP is solved exactly by warm-started active-set steps, then, where
they do not end and y = 0 is feasible (every level of the hierarchy after the first), by a
primal active-set method, ProxSuite's C++ solver taking the rest: the kernel's torques are at
least as close to the exact solution as the Python path's (which stops at ProxSuite's
tolerance).

The Python classes are still a second implementation of the built-in tasks and formulations
(the reference path, ``backend: python``; issue 15 left open). `CompiledStep` reads every
parameter from the controller's own objects after `Controller.initialize` (the Pinocchio model
joint by joint, each task's gains, mask, limits and reference), each C++ piece is the twin of
one Python function (kernel.cpp names it), and tests/test_compiled.py checks that both give the
same model terms, task terms and torques; tests/test_task_fd.py and tests/test_kernel_qp.py
check both against independent references. A step's fallbacks are taken inside the kernel:
ProxSuite's cold retry, then DAQP on the QP the kernel posed (`Kernel.set_fallback_solver`,
``solver_fallback``), a hierarchy kept above a level no solver solved (``partial``, status 5);
a step it does not solve (a non-finite state, term or solution, a first level or weighted QP
no solver solved) leaves no torque, and the controller sends its safe torque, the cause naming
the task or the conflicting hard rows of that step (`failure`, on the kernel's own terms):
no step is run a second time by the Python path.

What it covers (anything else is refused with the reason, `NotCompilableError`):

- a fixed, planar or free-flyer base, the weighted or the hierarchical QP (the kernel's own
  exact path, or the QPs it poses solved by the solver named), either metric, with the
  singularity damping (in the hierarchy every inequality at level 0);
- the analytic OSC (`AnalyticOSC`, src/osc.cpp) on a fixed base without contacts: its task
  levels, the posture at the lowest level as Nᵀ (M v̇* + h), the constant ``damping`` and the
  singularity damping (the QPs' spectrum code), the force tasks' τ_F; inequality tasks ignored
  (reported once, at the build), torques clipped and the clipped joints counted (``info``);
- tasks ``frame_pose``, ``frame_position``, ``frame_orientation`` and ``swing_foot`` (in any
  ``task_frame``: world, local or another frame's axes; with their integral action),
  ``posture``, ``com``, ``angular_momentum``,
  ``joint_limits``, ``torque_limits``, ``contact_wrench``, ``contact_force_share``,
  ``regularization``, and ``point_contact`` at level 0 with the world z normal, switching
  included (``release_at`` / ``contact_at``, `PointContactTask.release` / ``make_contact``);
- task ``force`` in any ``task_frame`` with the wrist F/T sensor's feedback, the momentum
  observer's (``feedback: observer``, `wbc.estimation.MomentumObserver` on the joint torque
  readings; its arrays are views of the kernel's as well) or none (open loop): its whole step
  in C++ (measured wrench, contact and release switching with the minimum-jerk ramp, PI with
  conditional integration, damping, force limit, motion compensation, τ_F into the bias that
  the torque rows and the torques
  see, and the motion / zero-acceleration rows, whose number changes with the mode). The
  readings of its sensors are copied into the kernel before each step (`Controller.step`'s
  ``sensors``). Its state lives in the kernel: the task's ``in_force``, ``integral``,
  ``switch_time``, ``switch_force``, ``desired``, ``commanded`` and ``measured`` are NumPy
  views of it (current after every step, at no cost); after a step in which an axis switched
  mode its ``switch_log`` and ``mask`` are brought up to date. A step the kernel does not solve
  leaves that state as it was before the step, for the Python path to run the step from; when
  the Python path has rebound an attribute (a step it ran, `ForceTask.reset`) the next kernel
  step starts from the Python value.

State that lives in Python objects stays there: a contact's state machine
(`PointContactTask.update_state`, a few comparisons) runs in Python before each step and
writes the kernel only when the state changes (the constant terms that depend on it are then
written again). State that the kernel advances, a frame task's integral ν, is copied into the
Python task by `sync_tasks`, on demand (`FrameTask.integral_term` is otherwise left behind,
as `Controller.model` is), and back into the kernel when Python changes it
(`reset_integral`).

References: set points, circles, sinusoids, waypoints (positions, CoM) and fixed or
waypoint orientations are evaluated in C++; any other trajectory (minimum jerk, …, a posture's
or momentum's trajectory, a force task's wrench reference) is sampled by its Python object
before each step and the sample written into the kernel (a few µs).

A task's reference may be replaced during a run (`Task.set_reference`): the kernel picks the
new one up at the next step. Gains and weights are live (`live_gains`): assigning ``task.kp``,
``task.kd``, ``task.weight`` (or a force task's force law, a torque limit's ``scale``) writes
the kernel's copy at once, so the next step uses it; their arrays are read-only, so that a
change in place fails instead of being lost. Masks, levels, limits and a representation's
coordinate frame are copied when the kernel is built, at `Controller.initialize`: call it again
after changing one.

Task types without a kernel counterpart (a Python-defined `Task`) run inside the same step:
`PythonTerms` writes their terms, and the τ_F of a wrench one commands, into the kernel before
each step (not for a task that adds contact forces). A solver named in Python (``solver:
daqp``, any of qpsolvers') solves the QPs the kernel poses (`Kernel.set_external_solver`);
`Kernel.set_record` keeps them, for the tests' KKT checks.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from wbc.compiled import NotCompilableError, kernel_module
from wbc.model import RobotModel
from wbc.references import Circle, FixedOrientation, OrientationWaypoints, SetPoint, Waypoints
from wbc.tasks.base import LinearTerm, Task, TaskContext, VariableLayout

if TYPE_CHECKING:
    from wbc.controller import Controller

#: the kernel's step statuses (common.hpp, ``enum Status``)
STATUS = {0: "solved", 1: "non-finite state (q or v)", 2: "non-finite task term",
          3: "QP not solved (ProxSuite, its retry and the fallback solver)",
          4: "non-finite solution", 5: "hierarchy kept above a level not solved"}
SOLVED, PARTIAL = 0, 5


def _se3_matrix(placement) -> np.ndarray:
    return np.asarray(placement.homogeneous, dtype=float)


def build_model(kernel: Any, pin_model) -> None:
    """Rebuild ``pin_model`` in the kernel: joints (type, parent, placement), the inertia each
    joint carries, armature and gravity. Raises NotCompilableError for a joint type it lacks."""
    for j in range(1, pin_model.njoints):
        joint = pin_model.joints[j]
        kind = joint.shortname()
        axis = np.zeros(3)
        if kind in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
            axis = np.asarray(joint.extract().axis, dtype=float)
        inertia = pin_model.inertias[j]
        try:
            kernel.add_joint(kind, int(pin_model.parents[j]),
                             _se3_matrix(pin_model.jointPlacements[j]), axis, pin_model.names[j],
                             float(inertia.mass), np.asarray(inertia.lever, dtype=float),
                             np.asarray(inertia.inertia, dtype=float))
        except ValueError as exc:
            raise NotCompilableError(str(exc)) from None
    kernel.set_dynamics(np.asarray(pin_model.armature, dtype=float),
                        np.asarray(pin_model.gravity.linear, dtype=float))


# --------------------------------------------------------------------------- tasks
@dataclass
class Build:
    """What a task's compiler sees: the kernel being built, the controller's model and tasks.

    A compiler adds exactly one kernel task (after its checks: a refused task adds none), so a
    task's kernel index is the number of tasks added before it; `indices` maps the names of
    those added to their kernel index. Links to other tasks (a swing foot's or a contact
    wrench's contacts, which may come later in the stack) go into `deferred`, run once every
    task is in."""

    kernel: Any
    model: RobotModel
    tasks: list[Task]
    layout: VariableLayout
    frames: dict[str, int] = field(default_factory=dict)
    indices: dict[str, int] = field(default_factory=dict)
    deferred: list[Callable[[], None]] = field(default_factory=list)

    def frame_slot(self, name: str) -> int:
        """The kernel's slot of a frame (added on first use)."""
        if name not in self.frames:
            frame = self.model.pin_model.frames[self.model.frame_id(name)]
            self.frames[name] = self.kernel.add_frame(name, int(frame.parentJoint),
                                                      _se3_matrix(frame.placement))
        return self.frames[name]


class StepCheck(NamedTuple):
    """What a compiled task asks to run around the kernel's steps (any may be None)."""

    #: ``sync(t)`` writes the task's reference at time t (and any state Python changed) into
    #: the kernel, before every step
    sync: Callable[[float], None] | None = None
    #: ``contact(t)`` advances a contact's state to time t and writes it into the kernel when it
    #: changed (then True), before every step and before the references
    contact: Callable[[float], bool] | None = None
    #: ``contacts_changed()`` writes the task's term again after a contact's state changed
    contacts_changed: Callable[[], None] | None = None
    #: ``pull()`` copies the state the kernel advances into the Python task (on
    #: `CompiledStep.sync_tasks`)
    pull: Callable[[], None] | None = None
    #: ``sense(sensors)`` writes the task's sensor readings (by name) into the kernel
    sense: Callable[[Mapping[str, np.ndarray]], None] | None = None
    #: ``switched()`` runs after a solved step in which a force task switched an axis' mode
    switched: Callable[[], None] | None = None


#: task class → function(build, index, task) that adds the task to the kernel as exactly one
#: kernel task, whose kernel index is ``index``, and returns a `StepCheck` (or None); it raises
#: NotCompilableError for what the kernel cannot do, before adding anything
Compiler = Callable[[Build, int, Any], StepCheck | None]
_COMPILERS: dict[type, Compiler] = {}


def compiles(*classes: type) -> Callable[[Compiler], Compiler]:
    """Register the kernel counterpart of task classes (exact classes: a subclass that changes
    `compute` is not the same task)."""

    def decorate(fn: Compiler) -> Compiler:
        for cls in classes:
            _COMPILERS[cls] = fn
        return fn

    return decorate


def _register_frame_tasks() -> None:
    from wbc.tasks.frame_orientation import FrameOrientationTask
    from wbc.tasks.frame_pose import FramePoseTask
    from wbc.tasks.frame_position import FramePositionTask
    from wbc.tasks.swing_foot import SwingFootTask

    @compiles(FramePoseTask, FramePositionTask, FrameOrientationTask, SwingFootTask)
    def frame_task(build, index, task):
        kernel = build.kernel
        if isinstance(task, SwingFootTask):
            contacts = _contact_tasks(build, task, task.contacts)
            build.deferred.append(lambda: kernel.set_frame_gate(
                index, [build.indices[c] for c in contacts]))
        slot = build.frame_slot(task.frame)
        linear, angular = "linear" in task.components, "angular" in task.components
        kernel.add_frame_task(task.name, task.level, task.weight, slot, linear, angular,
                              np.flatnonzero(task.mask).tolist(), task.kp, task.kd)
        _set_task_axes(build, index, task)
        _set_representation(kernel, index, task)
        make_live(task, live_gains(kernel, index, task))
        integral = _IntegralExchange(kernel, index, task) if np.any(task.ki) else None
        if integral is not None:
            kernel.set_frame_integral(index, task.ki, task.ki_limit)
        pose = _pose_sync(kernel, index, task)
        if integral is None:
            return StepCheck(sync=pose)

        def sync(t: float) -> None:
            pose(t)
            integral.push_if_changed()

        return StepCheck(sync=sync, pull=integral.pull)


def _set_task_axes(build: Build, index: int, task) -> None:
    """A frame or force task's ``task_frame`` (`FrameTask.task_rotation`) in the kernel."""
    if task.task_frame in ("world", "local"):
        build.kernel.set_frame_task_axes(index, task.task_frame, -1)
    else:
        build.kernel.set_frame_task_axes(index, "frame", build.frame_slot(task.task_frame))


def _set_representation(kernel: Any, index: int, task) -> None:
    """A frame task's coordinates and orientation representation (`wbc.tasks.frame`)."""
    from wbc.tasks.frame import COORDINATES, REPRESENTATIONS

    if task.coordinates != "cartesian":
        kernel.set_frame_coordinates(index, COORDINATES.index(task.coordinates),
                                     task.coordinate_origin, task.coordinate_axes,
                                     task.singular_distance)
    if task.representation != "log_map":
        kernel.set_frame_representation(index, REPRESENTATIONS.index(task.representation),
                                        task.singular_sine)


class _IntegralExchange:
    """A frame task's integral ν between the kernel, which advances it, and the Python task.
    `pull` copies the kernel's ν into the task; `push_if_changed` writes the task's ν into
    the kernel when Python changed it (a step run by the Python path, `reset_integral`)."""

    def __init__(self, kernel: Any, index: int, task) -> None:
        self.kernel, self.index, self.task = kernel, index, task
        self.seen: Any = None  # the ν array last exchanged
        self.resets = -1       # and the task's reset count then

    def _saw(self) -> None:
        self.seen, self.resets = self.task.integral_term, self.task.integral_resets

    def push_if_changed(self) -> None:
        task = self.task
        if task.integral_term is not self.seen or task.integral_resets != self.resets:
            t_last = task._integral_t
            self.kernel.set_frame_integral_state(self.index, task.integral_term,
                                                 np.nan if t_last is None else t_last)
            self._saw()

    def pull(self) -> None:
        integral, t_last = self.kernel.frame_integral_state(self.index)
        self.task.integral_term = integral
        self.task._integral_t = None if np.isnan(t_last) else float(t_last)
        self._saw()


def _pose_sync(kernel: Any, index: int, task) -> Callable[[float], None]:
    """The per-step check of a frame task's `PoseReference`: set points, circles, waypoints
    and fixed orientations are written when they are set (the kernel evaluates them), any
    other trajectory is sampled every step."""
    state: dict[str, Any] = {"p": None, "R": None, "p_sampled": False, "R_sampled": False,
                             "angles": None, "angles_sampled": False}

    def sync(t: float) -> None:
        ref = task.reference
        position, orientation, angles = ref.position, ref.orientation, ref.angles
        if angles is not None and (angles is not state["angles"] or state["angles_sampled"]):
            state["angles"] = angles
            state["angles_sampled"] = _vector_reference(
                angles, t, index, kernel.set_angles_setpoint, kernel.set_angles_waypoints,
                kernel.set_angles_sample)
        if position is not state["p"] or state["p_sampled"]:
            state["p"], state["p_sampled"] = position, False
            if position is not None:
                state["p_sampled"] = _vector_reference(
                    position, t, index, kernel.set_position_setpoint,
                    kernel.set_position_waypoints, kernel.set_position_sample,
                    lambda i, c: kernel.set_position_circle(
                        i, c.center, c.radius, int(np.flatnonzero(c.e1)[0]),
                        int(np.flatnonzero(c.e2)[0]), c.frequency, c.phase))
        if orientation is not state["R"] or state["R_sampled"]:
            state["R"], state["R_sampled"] = orientation, False
            if type(orientation) is FixedOrientation:
                kernel.set_orientation_fixed(index, orientation.rotation)
            elif type(orientation) is OrientationWaypoints:
                kernel.set_orientation_waypoints(index, orientation.times.tolist(),
                                                 orientation.rotations, orientation.logs)
            elif orientation is not None:
                sample = orientation.sample(t)
                kernel.set_orientation_sample(index, sample.rotation, sample.omega,
                                              sample.alpha)
                state["R_sampled"] = True

    return sync


def _vector_reference(ref: Any, t: float, index: int, setpoint: Callable,
                      waypoints: Callable, sample: Callable,
                      circle: Callable | None = None) -> bool:
    """A 3-vector reference into the kernel: a set point, waypoints (or, with ``circle``, a
    circle) once, evaluated there; any other trajectory's sample at t. True when it was
    sampled (to be written again at the next step)."""
    if type(ref) is SetPoint:
        setpoint(index, ref.value)
    elif circle is not None and type(ref) is Circle:
        circle(index, ref)
    elif type(ref) is Waypoints and ref.dim == 3:
        waypoints(index, ref.times.tolist(), np.column_stack(ref.points))
    else:
        s = ref.sample(t)
        sample(index, s.value, s.velocity, s.acceleration)
        return True
    return False


def _contact_tasks(build: Build, task, names: list[str]) -> list[str]:
    """``names``, checked to be point contact tasks of the stack (NotCompilableError)."""
    from wbc.tasks.point_contact import PointContactTask

    contacts = {t.name for t in build.tasks if isinstance(t, PointContactTask)}
    missing = [c for c in names if c not in contacts]
    if missing:
        raise NotCompilableError(f"task {task.name!r}: no contact task {', '.join(missing)}")
    return list(names)


def _trajectory_sync(task, push_sample, native=None, set_point=None,
                     attribute: str = "reference"):
    """The per-step check of a task with a vector reference (its ``attribute``): a `SetPoint`
    is written once (``set_point``, default a sample), a reference ``native`` compiles is set
    once, any other `Trajectory` is sampled here every step and its sample pushed."""
    state: dict[str, Any] = {"ref": None, "sampled": False}

    def sync(t: float) -> None:
        ref = getattr(task, attribute)
        if ref is state["ref"] and not state["sampled"]:
            return
        state["ref"], state["sampled"] = ref, False
        if type(ref) is SetPoint and set_point is not None:
            set_point(ref)
        elif native is not None and native(ref):
            pass
        else:
            sample = ref.sample(t)
            push_sample(sample.value, sample.velocity, sample.acceleration)
            state["sampled"] = type(ref) is not SetPoint

    return StepCheck(sync=sync)


def _register_joint_tasks() -> None:
    from wbc.tasks.joint_limits import JointLimitsTask
    from wbc.tasks.limit_margin import LimitMarginTask
    from wbc.tasks.posture import PostureTask
    from wbc.tasks.torque_limits import TorqueLimitsTask

    @compiles(PostureTask)
    def posture(build, index, task):
        kernel, model = build.kernel, build.model
        kernel.add_posture(task.name, task.level, task.weight, task._q_idx.tolist(),
                           model.actuated.tolist(), task.kp, task.kd,
                           np.zeros(len(task._q_idx)))
        make_live(task, live_gains(kernel, index, task))
        return _trajectory_sync(task, lambda value, velocity, acceleration:
                                kernel.set_posture_sample(index, value, velocity, acceleration))

    @compiles(LimitMarginTask)
    def limit_margin(build, index, task):
        kernel, model = build.kernel, build.model
        kernel.add_limit_margin(task.name, task.level, task.weight, task._q_idx.tolist(),
                                model.actuated.tolist(), task._v_max, task._low, task._high,
                                task._margin, task.velocity_start, task.velocity_gain,
                                task.position_kp, task.position_kd)
        make_live(task, live_gains(kernel, index, task, ()))

    @compiles(JointLimitsTask)
    def joint_limits(build, index, task):
        kernel = build.kernel
        kernel.add_joint_limits(task.name, task.level, task._q_idx.tolist(),
                                task._v_idx.tolist(), task.q_min, task.q_max, task.dq_max,
                                task.ddq_max)

    @compiles(TorqueLimitsTask)
    def torque_limits(build, index, task):
        kernel = build.kernel
        kernel.add_torque_limits(task.name, task.level, task.scale)

        def scale(value: float) -> None:  # checked and kept by the task, then the kernel's
            TorqueLimitsTask.scale.fset(task, value)
            kernel.set_torque_scale(index, task.scale)

        make_live(task, {"scale": scale})


def _register_contact_tasks() -> None:
    from wbc.references import Sinusoid
    from wbc.tasks.com import CoMTask
    from wbc.tasks.contact_wrench import ContactWrenchTask
    from wbc.tasks.point_contact import PointContactTask

    @compiles(PointContactTask)
    def point_contact(build, index, task):
        kernel, model = build.kernel, build.model
        problems = []
        if task.level != 0:
            problems.append(f"level {task.level} (only hard contacts, level 0, are compiled)")
        if not np.array_equal(task.contact.normal, [0.0, 0.0, 1.0]):
            problems.append("a normal other than world z")
        if problems:
            raise NotCompilableError(f"task {task.name!r}: " + ", ".join(problems))
        slot = build.frame_slot(task.frame)
        mu = task.contact.friction / np.sqrt(2.0) if task.inscribed else task.contact.friction
        kernel.add_point_contact(task.name, slot, model.frame_parent_joint(task.frame), task.kc,
                                 mu, task.fz_min_nominal, task.fz_max_nominal)
        contact = task.contact
        written: list[tuple[bool, float, float] | None] = [None]

        def advance(t: float) -> bool:  # PointContactTask.begin_step, then the kernel's copy
            task.update_state(t)
            now = (contact.active, contact.fz_min, contact.fz_max)
            if now == written[0]:
                return False
            kernel.set_contact_state(index, *now)
            written[0] = now
            return True

        return StepCheck(contact=advance)

    @compiles(CoMTask)
    def com(build, index, task):
        kernel = build.kernel
        kernel.add_com(task.name, task.level, task.weight, np.flatnonzero(task.mask).tolist(),
                       task.kp, task.kd)
        make_live(task, live_gains(kernel, index, task))
        zero = np.zeros(3)

        def native(ref) -> bool:
            if type(ref) is Sinusoid:
                kernel.set_com_reference(index, 1, ref.offset, ref.amplitude,
                                         ref.w / (2.0 * np.pi), ref.phase)
                return True
            if type(ref) is Waypoints and ref.dim == 3:
                kernel.set_com_waypoints(index, ref.times.tolist(), np.column_stack(ref.points))
                return True
            return False

        return _trajectory_sync(task, lambda value, velocity, acceleration:
                                kernel.set_com_sample(index, value, velocity, acceleration),
                                native, lambda ref: kernel.set_com_reference(
                                    index, 0, ref.value, zero, zero, zero))

    @compiles(ContactWrenchTask)
    def contact_wrench(build, index, task):
        kernel = build.kernel
        contacts = _contact_tasks(build, task, task.contacts)
        kernel.add_contact_wrench(task.name, task.level, task.weight,
                                  build.frame_slot(task.frame))
        build.deferred.append(lambda: kernel.set_contact_wrench_contacts(
            index, [build.indices[c] for c in contacts]))


def _register_other_tasks() -> None:
    from wbc.tasks.angular_momentum import AngularMomentumTask
    from wbc.tasks.base import TaskContext
    from wbc.tasks.contact_force_share import ContactForceShareTask
    from wbc.tasks.regularization import RegularizationTask

    @compiles(AngularMomentumTask)
    def angular_momentum(build, index, task):
        kernel = build.kernel
        kernel.add_angular_momentum(task.name, task.level, task.weight,
                                    np.flatnonzero(task.mask).tolist(), task.kp)
        make_live(task, live_gains(kernel, index, task, ("kp",)))
        return _trajectory_sync(task, lambda value, velocity, acceleration:
                                kernel.set_momentum_sample(index, value, velocity))

    @compiles(ContactForceShareTask, RegularizationTask)
    def constant(build, index, task):
        # their terms depend on the layout and the contacts' state only: computed here, and
        # again whenever a contact's state changes
        model = build.model
        ctx = TaskContext(model=model, layout=build.layout, t=0.0, dt=1e-3, bias=model.h)
        (term,) = task.compute_terms(ctx)
        build.kernel.add_constant(task.name, task.level, task.weight, term.A, term.lower,
                                  term.upper, term.equality)
        make_live(task, live_gains(build.kernel, index, task, ()))

        def contacts_changed() -> None:
            (term,) = task.compute_terms(ctx)
            build.kernel.set_constant(index, term.A, term.lower, term.upper, term.equality)

        return StepCheck(contacts_changed=contacts_changed)


#: the attributes of `wbc.tasks.force.ForceTask` (set by its ``reset``) that are views of the
#: kernel's state of the task
FORCE_STATE = ("in_force", "integral", "switch_time", "switch_force", "desired", "commanded",
               "measured")


def _register_force_task() -> None:
    from wbc.tasks.force import ForceTask

    @compiles(ForceTask)
    def force(build, index, task):
        kernel = build.kernel
        kernel.add_force_task(task.name, task.level, task.weight, build.frame_slot(task.frame),
                              task.kp, task.kd, task.force_axes.tolist(),
                              task.motion_axes.tolist())
        _set_task_axes(build, index, task)
        law = ("force_kp", "force_ki", "force_damping", "integral_limit", "force_limit")

        def write_law() -> None:
            kernel.set_force_law(index, task.force_kp, task.force_ki, task.force_damping,
                                 task.integral_limit, task.force_limit,
                                 task.motion_compensation)

        def motion_compensation(value: Any) -> None:
            value = float(value)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{task.name}.motion_compensation: must be in [0, 1], got "
                                 f"{value!r}")
            object.__setattr__(task, "motion_compensation", value)
            write_law()

        write_law()
        make_live(task, {**live_gains(kernel, index, task),
                         **{k: w for k, w in live_gains(kernel, index, task, law,
                                                        write_law).items() if k != "weight"},
                         "motion_compensation": motion_compensation})
        if task.force_sensor is not None:
            kernel.set_force_sensor(index, build.frame_slot(task._sensor_site),
                                    task.torque_sensor is not None, task.tool_mass,
                                    task.tool_com)
        if task.contact_threshold is not None:
            kernel.set_force_switching(index, task.contact_threshold, task.release_threshold,
                                       task.ramp_time)
        observer = task._observer
        if observer is not None:
            kernel.set_force_observer(index, observer.gain, observer.model.viscous_friction,
                                      observer.model.coulomb_friction)
        views = kernel.force_views(index)
        state = [(name, views[name]) for name in FORCE_STATE]
        reference, reading = views["reference"], views["reading"]
        pose = _pose_sync(kernel, index, task)

        def push_wrench(value: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> None:
            reference[:] = value

        wrench = _trajectory_sync(task, push_wrench, attribute="wrench_reference").sync
        # the momentum observer's arrays are views of the kernel's too; its `started` flag is
        # copied into the Python task by `pull` (`sync_tasks`)
        observed = [] if observer is None else [
            (name, views[key]) for name, key in (("integral", "obs_integral"), ("r", "obs_r"),
                                                 ("p0", "obs_p0"),
                                                 ("_state_term", "obs_state_term"))]
        started = views.get("obs_started")

        def sync(t: float) -> None:
            # an attribute that is not the kernel's view was set from Python (`reset`): the
            # kernel continues from its value
            for name, view in state:
                value = getattr(task, name)
                if value is not view:
                    view[:] = value
                    setattr(task, name, view)
            if observed and any(getattr(observer, name) is not view for name, view in observed):
                for name, view in observed:
                    view[:] = getattr(observer, name)
                    setattr(observer, name, view)
                started[0] = float(observer.started)
            pose(t)
            wrench(t)

        def pull() -> None:
            observer.started = bool(started[0])

        force_sensor, torque_sensor = task.force_sensor, task.torque_sensor
        joint_torques = views.get("joint_torques")
        actuated, torque_sensors = build.model.actuated, task.joint_torque_sensors

        def sense(sensors: Mapping[str, np.ndarray]) -> None:
            try:
                if observer is not None:  # ForceTask._observer_wrench's τ
                    joint_torques[actuated] = [float(np.asarray(sensors[n]).ravel()[0])
                                               for n in torque_sensors]
                    return
                reading[:3] = sensors[force_sensor]
                if torque_sensor is not None:
                    reading[3:] = sensors[torque_sensor]
            except KeyError:
                task.require_readings(sensors)  # the Python path's message
                raise

        def switched() -> None:
            task.switch_log.extend(kernel.force_switches(index))
            task._update_mask()

        feedback = force_sensor is not None or observer is not None
        return StepCheck(sync=sync, sense=sense if feedback else None, switched=switched,
                         pull=None if observer is None else pull)


_register_frame_tasks()
_register_joint_tasks()
_register_contact_tasks()
_register_other_tasks()
_register_force_task()


def make_live(task: Task, writers: dict[str, Callable[[Any], None]]) -> None:
    """Make assigning ``task.<name>`` write the value into the kernel (`Task._live`)."""
    object.__setattr__(task, "_live", dict(writers))


def _frozen(value: np.ndarray) -> np.ndarray:
    value = np.array(value, dtype=float)
    value.flags.writeable = False  # in place it would not reach the kernel: assign instead
    return value


def live_gains(kernel: Any, index: int, task: Task, names: tuple[str, ...] = ("kp", "kd"),
               writer: Callable[[], None] | None = None) -> dict[str, Callable[[Any], None]]:
    """Writers of a task's gain vectors ``names`` (each a number or one value per row, the
    size it has) and of its ``weight``; ``writer()`` sends the task's current gains to the
    kernel (default: ``set_gains(kp, kd)``, an empty k_d for a task with k_p only)."""
    from wbc.tasks.base import as_gain

    sizes = {name: int(np.size(getattr(task, name))) for name in names}
    for name in names:
        object.__setattr__(task, name, _frozen(getattr(task, name)))
    if writer is None:
        def writer() -> None:
            kernel.set_gains(index, task.kp, task.kd if "kd" in names else np.zeros(0))

    def gain(name: str) -> Callable[[Any], None]:
        def write(value: Any) -> None:
            object.__setattr__(task, name, _frozen(as_gain(value, sizes[name],
                                                            f"{task.name}.{name}")))
            writer()
        return write

    def weight(value: Any) -> None:
        value = float(value)
        if not (np.isfinite(value) and value >= 0.0):
            raise ValueError(f"{task.name}.weight: must be finite and >= 0, got {value!r}")
        object.__setattr__(task, "weight", value)
        kernel.set_weight(index, value)

    return {**{name: gain(name) for name in names}, "weight": weight}


def _set_task_metric(kernel: Any, index: int, task: Task) -> None:
    """The task's own residual metric and characteristic length (`wbc.formulations.base`)."""
    euclidean = task.residual_metric == "kinematic"
    angular = task.angular_rows() if task.characteristic_length > 0.0 else None
    if euclidean or angular is not None:
        kernel.set_task_metric(index, euclidean,
                               [] if angular is None else np.flatnonzero(angular).tolist(),
                               task.characteristic_length if angular is not None else 0.0)


class PythonTerms:
    """The tasks whose term is computed in Python inside the compiled step: task types defined
    in Python only (a `Task` subclass without a kernel counterpart, e.g. a user's own file).

    Each is one kernel `ConstantTask` at the task's level and weight, its term written before
    every kernel step: ``begin_step`` of every such task, the τ_F = Jᵀ F of those that command
    a wrench (`Task.generalized_force`: into the bias the kernel's torque rows and torques see,
    as a force task's), then ``compute_terms`` (its terms,
    all equalities or all inequalities, stacked), on a `TaskContext` whose model is the
    controller's, at the step's (q, v) (its dynamic terms computed on first use: a task that
    reads only q and v pays for no Pinocchio pass), ``bias`` = h(q, v) (the commanded wrenches
    of force tasks are not in it) and the step's sensor readings. The number of rows may change
    from one step to the next; a non-finite term is the kernel's status 2 naming the task.
    """

    def __init__(self, model: RobotModel, layout: VariableLayout, hierarchical: bool) -> None:
        self.model, self.layout, self.hierarchical = model, layout, hierarchical
        self.tasks: list[tuple[int, Task]] = []
        #: those that command a wrench (`Task.generalized_force`), by kernel index
        self.wrenches: list[tuple[int, Task]] = []
        self._zero = np.zeros((0, layout.n))

    def add(self, build: Build, index: int, task: Task) -> None:
        if getattr(task, "contact", None) is not None:
            raise NotCompilableError(f"task {task.name!r} ({type(task).__qualname__}): it adds "
                                     "contact forces to x")
        if type(task).generalized_force is not Task.generalized_force:
            self.wrenches.append((index, task))
        empty = np.zeros(0)
        build.kernel.add_constant(task.name, task.level, task.weight, self._zero, empty, empty,
                                  True)
        make_live(task, live_gains(build.kernel, index, task, ()))
        self.tasks.append((index, task))

    def write(self, kernel: Any, t: float, dt: float,
              sensors: Mapping[str, np.ndarray] | None) -> None:
        """Every Python task's term at time t into the kernel (the model at this step's state)."""
        ctx = TaskContext(self.model, self.layout, t, dt, None,
                          dict(sensors) if sensors else {})
        for _, task in self.tasks:
            task.begin_step(ctx)
        for index, task in self.wrenches:  # τ_F into the kernel's bias, before any term
            tau = task.generalized_force(ctx)
            kernel.set_constant_force(index, np.zeros(0) if tau is None else tau)
        set_term = kernel.set_constant
        for index, task in self.tasks:
            terms = task.compute_terms(ctx)
            term = terms[0] if len(terms) == 1 else _stacked(task, terms, self.layout.n)
            if self.hierarchical and task.level > 0 and not term.equality:
                raise NotCompilableError(
                    f"task {task.name!r} returned an inequality at level {task.level} (the "
                    "compiled hierarchy keeps inequalities at level 0)")
            set_term(index, term.A, term.lower, term.upper, term.equality)


def _stacked(task: Task, terms: list[LinearTerm], n: int) -> LinearTerm:
    from wbc.formulations.base import stack_rows

    if not terms:
        raise NotCompilableError(f"task {task.name!r}: compute_terms returned no term")
    if len({term.equality for term in terms}) > 1:
        raise NotCompilableError(f"task {task.name!r}: its terms mix equalities and "
                                 "inequalities (return one kind, or split the task in two)")
    return LinearTerm(*stack_rows(terms, n), terms[0].equality)


def _solver_call(solver_of: Callable[[int], Any]) -> Callable[..., np.ndarray | None]:
    """The `wbc.qp.QPSolver` of each level (``solver_of(level)``) as the kernel calls it:
    (level, H, g, A, b, C, l, u) -> y, None on failure."""

    def solve(level: int, H, g, A, b, C, l, u) -> np.ndarray | None:
        result = solver_of(level).solve(H, g, A, b, C, l, u)
        return result.x if result.ok else None

    return solve


def _named_solver(formulation: Any, hierarchical: bool) -> Callable[..., np.ndarray | None]:
    """The kernel's external solver: each QP it poses, (level, H, g, A, b, C, l, u) with
    l ≤ C y ≤ u and A y = b, solved by the formulation's `wbc.qp.QPSolver` (one per level of
    the hierarchy, as on the Python path); None when that solver reports a failure."""
    return _solver_call(lambda level: formulation._solver(level) if hierarchical
                        else formulation.solver)


# --------------------------------------------------------------------------- the step
class CompiledStep:
    """The kernel built from an initialised `Controller`. `step` runs one kernel step; the
    results are read from the kernel's own arrays (``tau``, ``x``, ``info``, ``last_state``),
    which the next step overwrites."""

    def __init__(self, controller: Controller) -> None:
        from wbc.formulations.hierarchical import HierarchicalQP
        from wbc.formulations.osc import AnalyticOSC
        from wbc.formulations.weighted import WeightedQP
        from wbc.qp import ProxSuiteSolver

        model, formulation = controller.model, controller.formulation
        problems = []
        hierarchical = isinstance(formulation, HierarchicalQP)
        osc = isinstance(formulation, AnalyticOSC)
        solver = None
        if isinstance(formulation, WeightedQP):
            solver = formulation.solver
        elif hierarchical:
            solver = formulation._solver(0)  # the level's solver settings (one per level)
            problems += [f"task {t.name!r}: an inequality at level {t.level} (the compiled "
                         "hierarchy keeps inequalities at level 0)"
                         for t in controller.tasks if t.level > 0 and t.is_constraint]
        elif osc:
            if model.base_kind != "fixed" or controller.layout.nf:
                problems.append("formulation 'osc' on a floating base or with contacts (the "
                                "analytic OSC is compiled for a fixed base without contacts)")
        else:
            problems.append(f"formulation {formulation.name!r} (only 'weighted', "
                            "'hierarchical' and 'osc' are compiled)")
        #: the solver named in Python that solves the QPs the kernel poses (None: the kernel's
        #: own exact path, ProxSuite's C++ solver taking what its active-set steps leave)
        self.external_solver = (None if solver is None or isinstance(solver, ProxSuiteSolver)
                                else solver.name)
        kernel = kernel_module().Kernel()
        build_model(kernel, model.pin_model)
        kernel.set_actuators(model.actuated.tolist(), model.tau_min, model.tau_max)
        if model.base_kind != "fixed":
            kernel.set_base(model.unactuated.tolist())
        build = Build(kernel, model, controller.tasks, controller.layout)
        #: the Python-defined tasks, their terms written before every step
        self.python_terms = PythonTerms(model, controller.layout, hierarchical)
        self._syncs: list[Callable[[float], None]] = []
        self._contacts: list[Callable[[float], bool]] = []
        self._on_contacts: list[Callable[[], None]] = []
        self._pulls: list[Callable[[], None]] = []
        self._senses: list[Callable[[Mapping[str, np.ndarray]], None]] = []
        self._switched: list[Callable[[], None]] = []
        for task in controller.tasks:  # every problem, not the first one
            compiler = _COMPILERS.get(type(task))
            index = len(build.indices)
            try:
                if osc and task.limit_avoidance:  # a slot the analytic OSC ignores
                    empty = np.zeros(0)
                    kernel.add_constant(task.name, task.level, task.weight,
                                        np.zeros((0, controller.layout.n)), empty, empty, False)
                    check = None
                elif compiler is None:
                    self.python_terms.add(build, index, task)
                    check = None
                else:
                    check = compiler(build, index, task)
            except NotCompilableError as exc:
                problems.append(str(exc))
                continue
            _set_task_metric(kernel, index, task)
            build.indices[task.name] = index
            if check is not None:
                for hooks, hook in ((self._syncs, check.sync), (self._contacts, check.contact),
                                    (self._on_contacts, check.contacts_changed),
                                    (self._pulls, check.pull), (self._senses, check.sense),
                                    (self._switched, check.switched)):
                    if hook is not None:
                        hooks.append(hook)
        if problems:
            for task in controller.tasks:  # no kernel: assignments are the Python path's again
                object.__setattr__(task, "_live", {})
            raise NotCompilableError("the compiled backend does not implement: "
                                     + "; ".join(problems))
        for link in build.deferred:
            link()
        damping = formulation.singularity
        kernel.set_hierarchical(hierarchical)
        kernel.set_osc(osc, formulation.damping if osc else 0.0)
        own = solver if isinstance(solver, ProxSuiteSolver) else ProxSuiteSolver()
        kernel.set_formulation(formulation.metric == "dynamic", damping.threshold,
                               damping.threshold if damping.max_damping is None
                               else damping.max_damping,
                               own.tolerance, own.max_iter, own.max_iter_inner)
        kernel.finalize()
        if self.external_solver is not None:
            kernel.set_external_solver(_named_solver(formulation, hierarchical))
        #: what a QP the kernel's own path does not solve goes to (DAQP, one per level of the
        #: hierarchy: its warm start is the level's), or None
        self.fallback_solver = None
        if self.external_solver is None and own.exact_fallback is not None:
            exact: dict[int, Any] = {}
            make = type(own.exact_fallback)
            self.fallback_solver = _solver_call(
                lambda level: exact.setdefault(level, make(own.tolerance)))
        if self.fallback_solver is not None:
            kernel.set_fallback_solver(self.fallback_solver)
        if osc:  # AnalyticOSC._note_ignored, once, for the tasks the kernel ignores
            from wbc.formulations.osc import ignored_note

            for task in controller.tasks:
                if (task.is_constraint or task.limit_avoidance) and \
                        task.name not in formulation.ignored:
                    formulation.ignored.add(task.name)
                    logging.getLogger("wbc.controller").warning(ignored_note(task))
        offsets = np.array(kernel.joint_offsets()).reshape(-1, 2)
        expected = [(j.idx_q, j.idx_v) for j in list(model.pin_model.joints)[1:]]
        if kernel.nq != model.nq or kernel.nv != model.nv or \
                [tuple(o) for o in offsets.tolist()] != expected:
            raise NotCompilableError("the kernel's model does not match Pinocchio's joint layout")
        self.kernel = kernel
        self.n = controller.layout.n  # entries of x
        self._pin_model = model.pin_model
        self._kernel_step = kernel.step
        self._q, self._v = kernel.inputs()  # the next step's state, written by `step`
        #: views of the kernel's buffers, overwritten by each step: τ, x = (v̇, f) and info =
        #: (model, tasks, solve µs, damped directions, force mode switches, clipped torques,
        #: ProxSuite's cold retries)
        #: of the last step; (q, v) of the last solved step
        self.tau, self.x, self.info = kernel.outputs()
        if osc:
            self.x = None  # the analytic OSC has no decision variables (as AnalyticOSC's)
        self.last_state: tuple[np.ndarray, np.ndarray] = kernel.last_state()
        #: whether there is per-step work in Python (references, contacts, pushed state)
        self.syncs = bool(self._syncs or self._contacts)
        self.follow_references(0.0)
        self.levels = len({t.level for t in controller.tasks if t.level > 0})

    def inertia_changed(self, joint: int) -> None:
        """Copy the inertia the controller's model now gives ``joint`` into the kernel (a
        payload set on the model, `wbc.model.RobotModel.set_payload`); it acts from the next
        step."""
        inertia = self._pin_model.inertias[joint]
        self.kernel.set_inertia(joint, float(inertia.mass), np.asarray(inertia.lever, float),
                                np.asarray(inertia.inertia, float))

    def follow_references(self, t: float) -> None:
        """Bring time t into the kernel: the contacts' state (`PointContactTask.update_state`)
        and the terms that depend on it, then the references (replaced ones, and the samples of
        those sampled in Python) and any task state Python changed."""
        changed = False
        for advance in self._contacts:
            changed |= advance(t)
        if changed:
            for rewrite in self._on_contacts:
                rewrite()
        for sync in self._syncs:
            sync(t)

    def sync_tasks(self) -> None:
        """Copy the state the kernel advances (frame tasks' integrals) into the Python tasks.
        Call it to read that state."""
        for pull in self._pulls:
            pull()

    def read_sensors(self, sensors: Mapping[str, np.ndarray]) -> None:
        """Write the readings the tasks need into the kernel (KeyError for a missing one, with
        the Python path's message)."""
        for sense in self._senses:
            sense(sensors)

    def mode_switched(self) -> None:
        """After a solved step in which a force task switched an axis between motion and force
        control: the Python task's ``switch_log`` and ``mask`` follow."""
        for switched in self._switched:
            switched()

    def describe(self, status: int) -> str:
        """The cause of a step's status (with the task, for a non-finite term)."""
        kernel = self.kernel
        if status == 3 and kernel.hard_inconsistent > 0.0:
            return f"hard equalities inconsistent (residual {kernel.hard_inconsistent:.3g})"
        cause = STATUS.get(status, f"status {status}")
        if status in (3, PARTIAL) and kernel.failed_level:
            cause += f" (level {kernel.failed_level})"
        culprit = kernel.culprit
        return f"{cause} (task {culprit!r})" if culprit else cause

    def failure(self, status: int) -> tuple[str, list]:
        """(`describe`, the conflicts): for a QP not solved, the conflicts among the step's hard
        rows (`wbc.formulations.diagnosis`, on the kernel's own terms of that step) join the
        cause; else there are none."""
        cause = self.describe(status)
        if status != 3:
            return cause, []
        from wbc.formulations.diagnosis import describe, diagnose

        groups = [(name, LinearTerm(A, lower, lower if equality else upper, equality))
                  for name, A, lower, upper, equality in self.kernel.hard_terms()]
        conflicts = diagnose(groups, self.n)
        return f"{cause}; {describe(conflicts)}", conflicts

    def step(self, t: float, q: np.ndarray, v: np.ndarray, dt: float,
             sensors: Mapping[str, np.ndarray] | None = None) -> int:
        """One kernel step at time t [s] from the state (q, v), period dt [s] and the sensor
        readings (by name; KeyError for one a task needs): its status (0 solved, else a key
        of `STATUS`). The controller's model must be at (q, v) (`RobotModel.update`): the
        Python-defined tasks read it."""
        if len(q) != len(self._q) or len(v) != len(self._v):
            raise ValueError(f"q must have {len(self._q)} and v {len(self._v)} entries, got "
                             f"{len(q)} and {len(v)}")
        if self._senses:
            self.read_sensors(sensors if sensors is not None else {})
        self._q[:] = q
        self._v[:] = v
        if self.python_terms.tasks:
            self.python_terms.write(self.kernel, t, dt, sensors)
        return self._kernel_step(t, dt)
