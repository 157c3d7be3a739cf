"""One control step: state in, joint torques out. No simulator here: this runs on a robot too.

    (q, v) → model.update → every task's linear term → formulation (→ QP) → τ → guards → τ

Guards, in order, with the cause recorded in the step's `ControlOutput`:

1. a non-finite state (q or v) or a non-finite task term (a NaN reference or gain): the step
   is not solved;
2. a failed formulation (infeasible or failed QP): a hierarchical QP keeps the levels that did
   solve; otherwise there is no solution;
3. a non-finite torque.

Without a usable solution the **safe torque** is sent: gravity compensation with joint damping,
τ = S (g(q) − D v) with D = ``safe_damping`` [N·m·s/rad], clipped to the actuator limits, at
the last finite state. A NaN or infinite torque never leaves `step`. A failed step is followed
by a normal attempt at the next one; after ``safe_mode_after`` consecutive failures (default
200, i.e. 0.2 s at 1 kHz) the controller latches **safe mode**: every later step sends the safe
torque until `Controller.reset_safe_mode` is called.

**Sensor monitor** (``monitor``, `wbc.monitor.SensorMonitor`; the scenario loop turns it on):
before either backend runs, the step's readings are tested (frozen or jumping encoders, NaN or
stale sensors, a joint that does not deliver its commanded torque, a missed deadline); each
finding is a named event in `ControlOutput.events`, counted in `Controller.events`, and the step
runs on the repaired readings (a rejected sample is held). A hold that lasts too long makes the
readings unusable: the step is not solved (guard 1 above, the safe torque); missed deadlines on
``safe_mode_after`` consecutive steps latch safe mode.

**Fallbacks**, counted per run in `Controller.fallbacks` (reset by `initialize`) and listed per
step in `ControlOutput.fallbacks`, by kind (`FALLBACKS`): ``pinned_retry`` (a hierarchy level
solved again without its pinned rows, Python path), ``solver_retry`` (ProxSuite again, cold,
with tightened infeasibility tests, the kernel's own retries included), ``solver_fallback``
(a QP handed to DAQP, by the kernel too), ``partial`` (a
hierarchy's failed level: the levels above it kept), ``safe`` (the safe torque of a failed
step), ``safe_mode_steps`` (the safe torque of latched safe mode). A fault-free run has none: a
scenario checks ``fallbacks.total`` ≤ 0 unless it bounds it itself (`wbc.scenario`).

Backends (``backend``): by default (``"auto"``) the step runs in one C++ call (`wbc.compiled_step`:
the same terms and torques in 15–30 µs instead of 250–500 µs on a 7-DOF arm), task types
defined in Python computing their terms inside it, for every stack the kernel covers; a stack
it does not cover (`wbc.compiled_step`'s list) runs in Python, the reason kept in `not_compiled`
and `path` saying which ran. ``"compiled"`` refuses such a stack at `initialize`;
``"python"`` always runs the Python step. The compiled step takes its fallbacks inside the
kernel (ProxSuite's cold retry, then DAQP on the QP it posed, a hierarchy kept above a failed
level) and counts them as the Python path does; a step it does not solve (a non-finite term
or solution, a first level or weighted QP no solver solved) sends the safe torque, its cause
naming the task or, for a QP, the conflicting hard rows of that step (`wbc.formulations.
diagnosis`): nothing is run a second time by another implementation.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from wbc.compiled_step import PARTIAL, SOLVED
from wbc.constraints import base_dynamics
from wbc.formulations.base import Formulation, Solution, StackTerms
from wbc.model import RobotModel
from wbc.monitor import MonitorSettings, SensorMonitor
from wbc.payload import ESTIMATED, PayloadEstimator
from wbc.tasks.base import Contact, LinearTerm, Task, TaskContext, VariableLayout, all_finite

log = logging.getLogger("wbc.controller")

#: how a step is computed: ``auto`` (the default) in one C++ call (`wbc.compiled_step`) where the
#: kernel covers the stack, else in Python (the reason logged and kept in
#: `Controller.not_compiled`); ``compiled`` refuses a stack the kernel does not cover;
#: ``python`` always runs the Python path (the reference the kernel is tested against)
BACKENDS = ("auto", "compiled", "python")
#: the kinds of fallback a step can take (module docstring), the keys of `Controller.fallbacks`
FALLBACKS = ("pinned_retry", "solver_retry", "solver_fallback", "partial", "safe",
             "safe_mode_steps")


@dataclass
class ControlOutput:
    tau: np.ndarray
    ok: bool
    status: str
    #: None when the formulation's torque was sent; else "partial" or "safe"
    fallback: str | None
    levels_solved: int
    solution: Solution | None
    timing_us: dict[str, float] = field(default_factory=dict)
    #: the sensor monitor's events at this step (`wbc.monitor.EVENTS`)
    events: tuple[str, ...] = ()
    #: the fallbacks taken at this step, in order (`FALLBACKS`; empty on a normal step)
    fallbacks: tuple[str, ...] = ()


class Controller:
    """Runs a task stack with a formulation at a fixed control period ``dt`` [s]."""

    def __init__(self, model: RobotModel, tasks: list[Task], formulation: Formulation,
                 dt: float = 1e-3, safe_damping: float | np.ndarray = 1.0,
                 safe_mode_after: int | None = 200, backend: str = "auto",
                 monitor: bool | MonitorSettings = False,
                 payload_estimator: PayloadEstimator | None = None) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
        names = [t.name for t in tasks]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"duplicate task names: {', '.join(duplicates)}")
        if not dt > 0:
            raise ValueError(f"control period must be > 0, got {dt}")
        self.model = model
        self.tasks = list(tasks)
        self.formulation = formulation
        self.dt = float(dt)
        self.safe_damping = np.broadcast_to(np.asarray(safe_damping, float), model.na).copy()
        contacts: list[Contact] = [t.contact for t in tasks if getattr(t, "contact", None)]
        self.layout = VariableLayout(model.nv, contacts)
        self.step_count = 0
        self.failures = 0
        self.consecutive_failures = 0
        if safe_mode_after is not None and safe_mode_after < 1:
            raise ValueError(f"safe_mode_after must be >= 1 (or None), got {safe_mode_after}")
        self.safe_mode_after = safe_mode_after
        self.safe_mode = False
        self._last_finite = (model.q.copy(), np.zeros(model.nv))
        # a fixed base has no unactuated rows: base_dynamics would return None
        self._base_rows = model.base_kind != "fixed"
        self.backend = backend
        #: the compiled step (`wbc.compiled_step.CompiledStep`), built by `initialize`
        self.compiled = None
        #: why `initialize` ran the stack on the Python path under ``backend="auto"`` (what the
        #: kernel does not cover), else None
        self.not_compiled: str | None = None
        #: steps at which each sensor-monitor event was raised, by name
        self.events: dict[str, int] = {}
        #: fallbacks taken since `initialize`, by kind (`fallbacks`)
        self._fallback_counts: dict[str, int] = dict.fromkeys(FALLBACKS, 0)
        self._step_fallbacks: list[str] = []  # those of the step in progress
        self.monitor: SensorMonitor | None = None
        self._late_streak = 0
        #: the online payload estimate fed to the model at every step (`wbc.payload`), or None
        self.payload_estimator = payload_estimator
        if payload_estimator is not None and payload_estimator.dt != self.dt:
            raise ValueError(f"payload estimator: its period {payload_estimator.dt:g} s is not "
                             f"the controller's {self.dt:g} s")
        if monitor:
            self.enable_monitor(monitor if isinstance(monitor, MonitorSettings) else None)

    def enable_monitor(self, settings: MonitorSettings | None = None) -> None:
        """Run the sensor monitor (`wbc.monitor`) in front of every step."""
        self.monitor = SensorMonitor(self.model, self.dt, settings)
        self.monitor.reset(self._last_finite[0])

    def task(self, name: str) -> Task:
        for t in self.tasks:
            if t.name == name:
                return t
        raise KeyError(f"no task {name!r}; the stack has: {', '.join(t.name for t in self.tasks)}")

    def tracking_errors(self, t: float) -> dict[str, dict[str, float]]:
        """The tracking errors of every task that has them, by task name, at the state of the
        last step against the references at time t [s] (e.g. a frame task's ``position`` [m]
        and ``orientation`` [rad], a posture's ``joint`` [rad]: their ``tracking_errors``).

        They judge the state the controller was given (the measured one), not the truth."""
        model = self.model
        return {task.name: task.tracking_errors(model, t) for task in self.tasks
                if hasattr(task, "tracking_errors")}

    def initialize(self, q0: np.ndarray) -> None:
        """Give every task the initial configuration (targets 'initial', held poses), then
        build the compiled step (see `backend`)."""
        by_name = {task.name: task for task in self.tasks}
        for task in self.tasks:
            task.bind(by_name)
        for task in self.tasks:
            object.__setattr__(task, "_live", {})  # unbound from an earlier kernel
            task.initialize(self.model, q0)
        self._last_finite = (np.asarray(q0, float).copy(), np.zeros(self.model.nv))
        self.events = {}
        self._fallback_counts = dict.fromkeys(FALLBACKS, 0)
        self._late_streak = 0
        if self.monitor is not None:
            self.monitor.reset(q0)
        if self.payload_estimator is not None:
            self.payload_estimator.reset()
            self.model.set_payload(self.payload_estimator.frame, None, ESTIMATED)
        self.model.update(q0, np.zeros(self.model.nv))
        self.compiled, self.not_compiled = None, None
        if self.backend != "python":
            from wbc.compiled import NotCompilableError
            from wbc.compiled_step import CompiledStep

            try:
                self.compiled = CompiledStep(self)
            except NotCompilableError as exc:
                if self.backend == "compiled":
                    raise
                self.not_compiled = str(exc)
                log.info("the stack runs on the Python path: %s", exc)

    @property
    def path(self) -> str:
        """Which implementation runs the steps: ``"compiled"`` or ``"python"`` (after
        `initialize`)."""
        return "compiled" if self.compiled is not None else "python"

    # ------------------------------------------------------------------ one step
    @property
    def sensor_names(self) -> list[str]:
        """The sensors the tasks read (their ``sensors`` attributes), each once, in task order,
        then those the sensor monitor reads."""
        names: list[str] = []
        for task in self.tasks:
            names += [s for s in getattr(task, "sensors", ()) if s not in names]
        if self.monitor is not None:
            names += [s for s in self.monitor.sensors if s not in names]
        if self.payload_estimator is not None:
            names += [s for s in self.payload_estimator.sensors if s not in names]
        return names

    def step(self, t: float, q: np.ndarray, v: np.ndarray,
             sensors: dict[str, np.ndarray] | None = None,
             clock: float | None = None) -> ControlOutput:
        """One control step at time t (the sample's timestamp [s]) from the measured state and
        sensor readings (by name); ``clock``: when the step started (default t), for the
        deadline test of the sensor monitor."""
        if self._step_fallbacks:
            self._step_fallbacks = []
        monitor = self.monitor
        if monitor is None:
            return self._with_fallbacks(self._step(t, q, v, sensors))
        seen = monitor.inspect(t, q, v, sensors or {}, clock)
        for name in seen.events:
            self.events[name] = self.events.get(name, 0) + 1
        self._late_streak = self._late_streak + 1 if "deadline_missed" in seen.events else 0
        if self.safe_mode_after is not None and self._late_streak >= self.safe_mode_after \
                and not self.safe_mode:
            self.safe_mode = True
            log.error("step %d: %d consecutive missed deadlines: safe mode latched",
                      self.step_count + 1, self._late_streak)
        if seen.unusable is not None:
            self.step_count += 1
            out = self._safe(time.perf_counter(), f"sensor monitor: {seen.unusable}")
        else:
            out = self._step(t, seen.q, seen.v, seen.readings)
        x = out.solution.x if out.solution is not None else None
        monitor.sent(out.tau, x[self.layout.dv] if x is not None else None)
        out.events = seen.events
        return self._with_fallbacks(out)

    @property
    def fallbacks(self) -> dict[str, int]:
        """The fallbacks taken since `initialize`, by kind (every key of `FALLBACKS`, in its
        order)."""
        return dict(self._fallback_counts)

    def _fallback(self, kind: str) -> None:
        """Count a fallback of the step in progress (a key of `FALLBACKS`)."""
        self._fallback_counts[kind] += 1
        self._step_fallbacks.append(kind)

    def _with_fallbacks(self, out: ControlOutput) -> ControlOutput:
        if self._step_fallbacks:
            out.fallbacks = tuple(self._step_fallbacks)
        return out

    def _step(self, t: float, q: np.ndarray, v: np.ndarray,
              sensors: dict[str, np.ndarray] | None) -> ControlOutput:
        """The step of the module docstring, on readings the monitor (if any) passed."""
        self.step_count += 1
        t_start = time.perf_counter()
        if self.safe_mode:
            if all_finite(q) and all_finite(v):
                self._last_finite = (np.asarray(q, float).copy(), np.asarray(v, float).copy())
            return self._safe(t_start, f"safe mode (latched after {self.safe_mode_after} "
                                       "consecutive failures; call reset_safe_mode())")
        if self.payload_estimator is not None and all_finite(q) and all_finite(v):
            self._estimate_payload(q, v, sensors or {})
        if not (all_finite(q) and all_finite(v)):
            return self._safe(t_start, "non-finite state (q or v)")
        if self.compiled is not None:
            return self._step_compiled(t_start, t, q, v, sensors)
        model = self.model
        model.update(q, v)
        self._last_finite = (model.q.copy(), model.v.copy())
        t_model = time.perf_counter()

        bias = model.h.copy()
        ctx = TaskContext(model=model, layout=self.layout, t=t, dt=self.dt, bias=bias,
                          sensors=dict(sensors) if sensors else {})
        try:
            terms = self._evaluate(ctx)
        except FloatingPointError as exc:
            return self._safe(t_start, str(exc), t_model)
        t_tasks = time.perf_counter()

        solution = self.formulation.solve(model, self.layout, terms)
        t_solve = time.perf_counter()
        for kind in solution.fallbacks:
            self._fallback(kind)
        for note in solution.notes:
            log.warning("step %d: %s", self.step_count, note)

        if solution.tau is None or not all_finite(solution.tau):
            cause = solution.status if solution.tau is None else "non-finite torque"
            return self._safe(t_start, cause, t_model, t_tasks, t_solve, solution=solution)
        fallback = None
        if not solution.ok:
            fallback = "partial"
            self._fallback(fallback)
            self._count_failure(f"{solution.status} (kept {solution.levels_solved} levels)")
        else:
            self.consecutive_failures = 0
        t_end = time.perf_counter()
        return ControlOutput(
            tau=solution.tau, ok=solution.ok, status=solution.status, fallback=fallback,
            levels_solved=solution.levels_solved, solution=solution,
            timing_us=_timing(t_start, t_model, t_tasks, t_solve, t_end),
        )

    def _step_compiled(self, t_start: float, t: float, q: np.ndarray, v: np.ndarray,
                       sensors: dict[str, np.ndarray] | None) -> ControlOutput:
        """The step in C++, its fallbacks inside it (ProxSuite's retry, the fallback solver, a
        hierarchy kept above a failed level); a step it does not solve sends the safe torque,
        with the cause (and the diagnosis of the hard rows): nothing is run a second time."""
        compiled = self.compiled
        if compiled.syncs:
            compiled.follow_references(t)
        self.model.update(q, v)  # its terms are computed only if a Python-defined task reads them
        status = compiled.step(t, q, v, self.dt, sensors)
        (t_model, t_tasks, t_solve, damped, switched, clipped, retried, fell_back,
         levels) = compiled.info.tolist()
        for _ in range(int(retried)):  # ProxSuite's cold retries inside the kernel
            self._fallback("solver_retry")
        for _ in range(int(fell_back)):  # QPs the kernel handed to its fallback solver
            self._fallback("solver_fallback")
        if status not in (SOLVED, PARTIAL):
            # the safe torque at this step's state (finite: checked before the kernel ran)
            self._last_finite = (np.array(q, dtype=float), np.array(v, dtype=float))
            cause, conflicts = compiled.failure(status)
            return self._safe(t_start, cause, solution=Solution(
                None, None, False, cause, 0, 0, [], conflicts, 0))
        # the kernel's copy of the solved state (read-only views, copied when used)
        self._last_finite = compiled.last_state
        fallback, text = None, "solved"
        if status == PARTIAL:
            fallback, text = "partial", compiled.describe(status)
            self._fallback(fallback)
            self._count_failure(f"{text} (kept {int(levels)} levels)")
        else:
            self.consecutive_failures = 0
        if switched:  # a force task switched an axis between motion and force control
            compiled.mode_switched()
        tau = compiled.tau.copy()
        ok = status == SOLVED
        # positional (twice as fast as by keyword): Solution(tau, x, ok, status,
        # levels_solved, clipped, notes, conflicts, damped); ControlOutput(tau, ok, status,
        # fallback, levels_solved, solution, timing_us)
        x = None if compiled.x is None else compiled.x.copy()  # None: the analytic OSC's
        solution = Solution(tau, x, ok, text, int(levels), int(clipped), [], [], int(damped))
        return ControlOutput(tau, ok, text, fallback, int(levels), solution,
                             {"model": t_model, "tasks": t_tasks, "solve": t_solve,
                              "total": (time.perf_counter() - t_start) * 1e6})

    def _estimate_payload(self, q: np.ndarray, v: np.ndarray,
                          sensors: dict[str, np.ndarray]) -> None:
        """Advance the payload estimate by this sample and carry it in the model (and the
        kernel's) from this step on."""
        estimator = self.payload_estimator
        joint = self.model.set_payload(estimator.frame, estimator.step(q, v, sensors), ESTIMATED)
        if self.compiled is not None:
            self.compiled.inertia_changed(joint)

    def _evaluate(self, ctx: TaskContext) -> StackTerms:
        hard: list[tuple[Task, LinearTerm]] = []
        levels: dict[int, list[tuple[Task, LinearTerm]]] = {}
        for task in self.tasks:
            task.begin_step(ctx)
        for task in self.tasks:
            wrench_torque = task.generalized_force(ctx)
            if wrench_torque is not None:
                ctx.bias += wrench_torque
        for task in self.tasks:
            for term in task.compute_terms(ctx):
                if not term.is_finite():
                    raise FloatingPointError(f"task {task.name!r} produced a non-finite term "
                                             "(check its reference and gains)")
                if task.level == 0:
                    hard.append((task, term))
                else:
                    levels.setdefault(task.level, []).append((task, term))
        # after the tasks: a contact task may switch its contact on or off at this step
        base = base_dynamics(ctx.model, ctx.layout, ctx.bias) if self._base_rows else None
        if base is not None:
            hard.insert(0, (_BASE_DYNAMICS, base))
        return StackTerms(hard=hard, levels=[levels[k] for k in sorted(levels)], bias=ctx.bias)

    # ------------------------------------------------------------------ fallback
    def safe_torque(self) -> np.ndarray:
        """τ = S (g(q) − D v), clipped to the limits, at the last finite state."""
        model = self.model
        q, v = (np.array(a, dtype=float) for a in self._last_finite)  # may be kernel views
        model.update(q, v)
        tau = model.g[model.actuated] - self.safe_damping * v[model.actuated]
        return np.clip(tau, model.tau_min, model.tau_max)

    def _safe(self, t_start: float, cause: str, *marks: float,
              solution: Solution | None = None) -> ControlOutput:
        self._fallback("safe_mode_steps" if self.safe_mode else "safe")
        self._count_failure(cause)
        tau = self.safe_torque()
        if not np.all(np.isfinite(tau)):  # cannot happen with a finite last state; be sure
            tau = np.zeros(self.model.na)
        t_end = time.perf_counter()
        stamps = [*marks] + [t_end] * (4 - len(marks))
        return ControlOutput(tau=tau, ok=False, status=cause, fallback="safe", levels_solved=0,
                             solution=solution, timing_us=_timing(t_start, *stamps))

    def reset_safe_mode(self) -> None:
        """Leave the latched safe mode (an operator's decision, never automatic)."""
        self.safe_mode = False
        self.consecutive_failures = 0

    def _count_failure(self, cause: str) -> None:
        if self.safe_mode:
            return
        self.failures += 1
        self.consecutive_failures += 1
        if self.safe_mode_after is not None and \
                self.consecutive_failures >= self.safe_mode_after:
            self.safe_mode = True
            log.error("step %d: %d consecutive controller failures (last: %s): safe mode "
                      "latched, sending gravity compensation with joint damping until "
                      "reset_safe_mode()", self.step_count, self.consecutive_failures, cause)
            return
        if self.failures <= 5 or self.failures % 1000 == 0:
            log.warning("step %d: controller failure #%d: %s",
                        self.step_count, self.failures, cause)


class _BaseDynamicsMarker:
    name = "base_dynamics"
    level = 0
    weight = 1.0


_BASE_DYNAMICS = _BaseDynamicsMarker()


def _timing(t0: float, t_model: float, t_tasks: float, t_solve: float,
            t_end: float) -> dict[str, float]:
    return {
        "model": (t_model - t0) * 1e6,
        "tasks": (t_tasks - t_model) * 1e6,
        "solve": (t_solve - t_tasks) * 1e6,
        "total": (t_end - t0) * 1e6,
    }
