"""What every task is: a map from the model's current state to a linear term in the QP variables.

The decision variables of one control step are x = [v̇; f] (joint accelerations, then the stacked
contact forces; see `VariableLayout`). A task turns the model's state into either

- an **equality** term  A x = b  (motion tasks: A = J, b = ẍ* − J̇ v), or
- an **inequality** term  l ≤ A x ≤ u  (limits, friction cones),

and knows nothing about how it is used: the formulation decides whether a term is a hard
constraint or a cost, its weight and its priority level (as in TSID). Tasks are registered by
their YAML ``type:`` with `register_task`, so adding a task type is one file.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from wbc.model import RobotModel


@dataclass
class LinearTerm:
    """l ≤ A x ≤ u, or A x = b when ``equality`` (then ``lower`` is ``upper`` is b)."""

    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    equality: bool

    @classmethod
    def eq(cls, A: np.ndarray, b: np.ndarray) -> LinearTerm:
        return cls(A=A, lower=b, upper=b, equality=True)

    @classmethod
    def ineq(cls, A: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> LinearTerm:
        return cls(A=A, lower=lower, upper=upper, equality=False)

    @property
    def b(self) -> np.ndarray:
        return self.lower

    @property
    def rows(self) -> int:
        return self.A.shape[0]

    def is_finite(self) -> bool:
        """A and b finite; inequality bounds may be ±inf but never NaN."""
        if not all_finite(self.A):
            return False
        if self.equality:
            return all_finite(self.lower)
        return not (has_nan(self.lower) or has_nan(self.upper))


def all_finite(x: np.ndarray) -> bool:
    """``np.all(np.isfinite(x))``, exactly, with a fast path for the common all-finite case.

    A finite sum proves every entry finite (a NaN or an infinity makes the sum NaN or
    infinite); only a non-finite sum (which may also come from overflow) pays the full check.
    """
    if math.isfinite(_sum(x, None)):
        return True
    return bool(np.all(np.isfinite(x)))


def has_nan(x: np.ndarray) -> bool:
    """``np.any(np.isnan(x))``, exactly; ±inf entries are allowed (one-sided bounds).

    Without a NaN the sum is a number or ±inf, so it equals itself; a NaN sum (a NaN entry, or
    +inf and −inf together) pays the full check.
    """
    s = _sum(x, None)
    if s == s:
        return False
    return bool(np.any(np.isnan(x)))


_sum = np.add.reduce


@dataclass
class Contact:
    """A point contact whose force f (3, world frame) is a decision variable."""

    name: str
    frame: str
    friction: float = 1.0
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    fz_min: float = 0.0
    fz_max: float = np.inf
    active: bool = True
    #: K_c [1/s] of the contact's acceleration rows, a_c = −J̇_c v − K_c J_c v
    kc: float = 10.0


class VariableLayout:
    """Where each block of x = [v̇; f_1; …; f_k] sits: v̇ first, then 3 forces per contact."""

    def __init__(self, nv: int, contacts: list[Contact] | None = None) -> None:
        self.nv = nv
        self.contacts = list(contacts or [])
        self.dv = slice(0, nv)
        self._force = {c.name: slice(nv + 3 * i, nv + 3 * i + 3)
                       for i, c in enumerate(self.contacts)}
        self.nf = 3 * len(self.contacts)
        self.n = nv + self.nf
        self.forces = slice(nv, self.n)

    def force(self, contact: str) -> slice:
        return self._force[contact]

    def zeros(self, rows: int) -> np.ndarray:
        return np.zeros((rows, self.n))


class TaskContext:
    """Everything a task may read in one control step (the model is already updated).

    ``bias`` is the generalised force the torques must cover besides M v̇ and the contact
    forces: h(q, v) plus Jᵀ F for every wrench F the robot is commanded to apply on its
    environment (force tasks), so that τ = S (M v̇ + bias − J_cᵀ f). Given as None it is
    h(q, v), computed when a task first reads it.

    ``sensors`` holds the readings of the MJCF sensors that tasks declare in their ``sensors``
    attribute (name → array, in the sensor's own frame and units), e.g. a wrist F/T sensor.
    ``cache`` holds results shared by tasks within this step (e.g. a foot's projected contact
    rows).
    """

    __slots__ = ("_bias", "cache", "dt", "layout", "model", "sensors", "t")

    def __init__(self, model: RobotModel, layout: VariableLayout, t: float, dt: float,
                 bias: np.ndarray | None = None, sensors: dict[str, np.ndarray] | None = None,
                 cache: dict | None = None) -> None:
        self.model = model
        self.layout = layout
        self.t = t
        self.dt = dt
        self._bias = bias
        self.sensors = {} if sensors is None else sensors
        self.cache = {} if cache is None else cache

    @property
    def bias(self) -> np.ndarray:
        if self._bias is None:
            self._bias = self.model.h.copy()
        return self._bias

    @bias.setter
    def bias(self, value: np.ndarray) -> None:
        self._bias = value


class Task(ABC):
    """Base class. Subclasses implement `compute`; motion tasks also `error` for the metrics.

    Attributes set from YAML: ``name`` (unique), ``level`` (priority: 0 = hard constraints,
    1 = most important task, …), ``weight`` (cost weight in the weighted formulation).
    """

    type_name: ClassVar[str] = ""
    #: True for tasks whose term is an inequality (limits); False for tasks tracking a target.
    is_constraint: ClassVar[bool] = False
    #: names of the MJCF sensors whose readings this task reads from ``TaskContext.sensors``
    sensors: tuple[str, ...] = ()
    #: the residual metric of this task's equality term whatever the formulation's
    #: (`wbc.formulations.base`): ``"kinematic"`` for a term whose rows carry their own weights
    #: (`limit_margin`, whose rows fade in and out); None: the formulation's ``metric``
    residual_metric: ClassVar[str | None] = None
    #: a preference that keeps the robot away from its limits (`limit_margin`): the analytic
    #: OSC, which does not model limits, ignores it as it ignores the limits themselves
    limit_avoidance: ClassVar[bool] = False
    #: L [m] of `angular_rows`: an orientation error θ weighs, on average over the axes, at
    #: least as much as a position error L θ of the same task
    #: (`wbc.formulations.base.length_scale`); 0: not applied
    characteristic_length: float = 0.0
    #: while a compiled step runs the task: the writers of its live parameters (name →
    #: function of the assigned value, which checks it, stores it and writes it into the
    #: kernel), so that ``task.kp = 100.0`` takes effect at the next step (`wbc.compiled_step`)
    _live: ClassVar[dict[str, Callable[[Any], None]]] = {}

    def __setattr__(self, name: str, value: Any) -> None:
        writer = self._live.get(name) if self._live else None
        if writer is None:
            object.__setattr__(self, name, value)
        else:
            writer(value)

    def __init__(self, name: str, level: int = 1, weight: float | None = None) -> None:
        self.name = name
        self.level = int(level)
        self.weight = float(weight) if weight is not None else 10.0 ** (-3 * max(level - 1, 0))

    @abstractmethod
    def compute(self, ctx: TaskContext) -> LinearTerm:
        """The task's linear term at the current state."""

    def compute_terms(self, ctx: TaskContext) -> list[LinearTerm]:
        """Every linear term of the task at the current state; the controller calls this.

        By default the one term of `compute`. A task with both equalities and inequalities
        (a contact: acceleration constraint and friction cone) returns several, all at the
        task's level.
        """
        return [self.compute(ctx)]

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:  # noqa: B027
        """Called once before the first step, with the initial configuration (optional)."""

    def bind(self, tasks: Mapping[str, Task]) -> None:  # noqa: B027
        """Given every task of the stack by name, before `initialize` (optional).

        A task that acts on other tasks (`wbc.tasks.capture_step` releases and makes its foot's
        contacts and moves the balance task's reference) keeps the handles it needs here, and
        raises ValueError naming the key of a task that is missing or of the wrong type
        (`wbc.config.build_stack` turns it into the YAML's message; `Controller.initialize`
        calls it again).
        """

    def begin_step(self, ctx: TaskContext) -> None:  # noqa: B027
        """Update time-driven state (e.g. a contact's release ramp) before any task computes.

        The controller calls it on every task first, so that in `compute` a task sees the
        state every other task has at this step.
        """

    def generalized_force(self, ctx: TaskContext) -> np.ndarray | None:
        """Jᵀ F of a wrench F this task commands the robot to apply (force tasks), else None.

        Called before `compute`; the controller adds it to ``ctx.bias``.
        """
        return None

    def angular_rows(self) -> np.ndarray | None:
        """Which rows of the task's equality term are angular accelerations [rad/s²] (a boolean
        per row; the others are linear [m/s²]), for `characteristic_length`; None: no such
        distinction (the default)."""
        return None

    def set_reference(self, reference: Any) -> None:
        raise TypeError(f"task {self.name!r} ({self.type_name}) takes no reference")

    def describe(self) -> str:
        return f"{self.name} ({self.type_name}, level {self.level})"


TASK_TYPES: dict[str, type[Task]] = {}


def register_task(type_name: str) -> Callable[[type[Task]], type[Task]]:
    """Class decorator: make a task type available in YAML as ``type: <type_name>``."""

    def decorate(cls: type[Task]) -> type[Task]:
        if type_name in TASK_TYPES:
            raise ValueError(f"task type {type_name!r} is registered twice")
        cls.type_name = type_name
        TASK_TYPES[type_name] = cls
        return cls

    return decorate


def as_gain(value: float | list[float] | np.ndarray, size: int, name: str) -> np.ndarray:
    """A scalar or per-axis gain as a vector of ``size`` non-negative finite values."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.shape != (size,):
        raise ValueError(f"{name}: expected a number or a list of {size} numbers, got {value!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name}: gains must be finite and >= 0, got {value!r}")
    return arr


def critical_damping(kp: np.ndarray) -> np.ndarray:
    """kd = 2 √kp: the damping that makes ë + kd ė + kp e = 0 critically damped."""
    return 2.0 * np.sqrt(kp)
