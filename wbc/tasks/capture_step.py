"""Capture step: one recovery step placed from the capture point at lift-off (issue 17).

When a push takes the capture point ξ = c + ċ/ω (`wbc.tasks.capture_point.capture_point`,
horizontal x of the world, ω = √(g / z), z the CoM height over the support points) beyond the
CoP range that the feet can realise ([p_min, p_max], `cop_range`, with every support point at
its contact's f_min), no CoP in place stops it: ξ̇ = ω (ξ − p) keeps its sign for every
realisable p. This task then takes one step with the foot ``frame``:

1. **trigger** (ξ_x > p_max + m or ξ_x < p_min − m, m = ``trigger_margin`` [m]): the foot's
   point contacts (``contacts``) are released with their force ramp
   (`PointContactTask.release` over each contact's ``release_duration``); the balance task
   (``balance``, a `capture_point` task) sees them leave its support as their bounds fall, so
   its CoP range becomes the stance foot's;
2. **lift-off** (the first step at which every contact of the foot is inactive): with the
   stance foot's CoP range [p_min, p_max] (the same `cop_range`, total m g) the CoP during
   the swing is taken as p = clip(ξ₀, p_min, p_max) (the balance law saturates it on the side
   ξ left by), and the LIP with the CoP fixed at p predicts the capture point at touchdown,
   T = ``swing_time`` [s] later,

       ξ(T) = p + (ξ₀ − p) e^{ω T}                                        (`touchdown_xi`),

   and the foot frame's touchdown point is

       x_td = ξ(T) − m_f + σ b,     σ = sign(ξ(T) − x_lift),

   m_f the middle of the foot's contact points ahead of the frame (from q0), b =
   ``landing_offset`` [m]: ξ lands b behind the middle of the new foot, "behind" against the
   step's direction σ (b > 0 leaves more of the foot ahead of ξ, where the CoP brakes it; 0:
   the middle), limited to ``max_step`` [m] from the foot's lift-off position x_lift. It is
   computed at lift-off from the measured state; the swing reference (`SwingTrajectory`) goes
   there in T: a quintic to rest in x (and y) that ends at 1 − `DESCENT` of the swing, a lift
   of ``swing_height`` [m] in z, the foot's initial orientation held. With ``replan_until``
   = r > 0 the same formula is evaluated again at every step of the first r T of the swing
   from the current ξ, p and the remaining time T − (t − t_lift), and the reference's
   horizontal goal moved there (`SwingTrajectory.retarget`: position, velocity and
   acceleration kept): the LIP's prediction at lift-off misses what it does not model (the
   end of the push, the CoM's lowering, the swing leg's reaction on the saturated CoP).
   While swinging, the task is the `swing_foot` frame task on that reference (its rows are
   zeros while any of the foot's contacts is active);
3. **touchdown** (t ≥ t_lift + T): the contacts are made again with their ramp
   (`PointContactTask.make_contact`: acceleration rows at once, normal-force bounds from 0);
   the balance task's reference becomes a minimum-jerk move over ``settle_time`` [s] from the
   capture point at touchdown (c_d = ξ, at rest) to the middle of the new support, the points
   between the rearmost and the foremost support frame: (x_min + x_max) / 2 (y, z of the
   reference kept; z becomes ``com_height`` when given). Its integral term is reset there
   (the error it integrated belonged to the old support), and again when the move ends: the
   move starts at ξ, up to 15 cm from the CoM, and what the integral wound up over that
   planned transient left a 5 mm offset after it that took seconds to unwind (2026-12-22:
   4.9 mm at 3.6 s, 3.9 mm at 6 s, on the exact plant). Held through the move instead, the
   integral changed the braking and the forward slip grew from 4.99 to 5.04 mm.

``com_height`` [m] (optional): from the trigger the balance reference's z moves by minimum jerk
to this CoM height over the release ramp and the swing (a longer step needs a lower hip: the
hip-ankle distance of the stance leg at touchdown grows with the step length), and stays there.

One step only: after touchdown the task never triggers again. The controller side reads only
the model's state (encoders, the base estimate) and the contact tasks' own state; no contact
sensing: touchdown is by time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from wbc.model import RobotModel
from wbc.references import FixedOrientation, MinJerk, Sample, SetPoint, Trajectory
from wbc.tasks.base import Task, TaskContext, register_task
from wbc.tasks.capture_point import GRAVITY, CapturePointTask, capture_point, cop_range
from wbc.tasks.point_contact import PointContactTask
from wbc.tasks.swing_foot import SwingFootTask

#: the phases of `CaptureStepTask.phase`, in order
PHASES = ("stand", "release", "swing", "done")


def touchdown_xi(xi0: float, p: float, omega: float, duration: float) -> float:
    """ξ(T) = p + (ξ₀ − p) e^{ω T} [m]: the LIP's capture point after T [s] with the CoP held
    at p [m] from ξ(0) = ξ₀ (ξ̇ = ω (ξ − p), ω [1/s])."""
    return p + (xi0 - p) * math.exp(omega * duration)


def quintic_to_rest(x0: np.ndarray, v0: np.ndarray, a0: np.ndarray, x1: np.ndarray,
                    duration: float) -> np.ndarray:
    """Coefficients c_0 … c_5 (rows) of x(τ) = Σ c_k τ^k, τ ∈ [0, T], from (x0, ẋ0, ẍ0) to
    x1 at rest (ẋ = ẍ = 0 at T), per component: with h = x1 − x0,

        c0 = x0, c1 = ẋ0, c2 = ẍ0 / 2,   c3 = (20 h − 12 ẋ0 T − 3 ẍ0 T²) / (2 T³),
        c4 = (−30 h + 16 ẋ0 T + 3 ẍ0 T²) / (2 T⁴),   c5 = (12 h − 6 ẋ0 T − ẍ0 T²) / (2 T⁵)

    (from rest, ẋ0 = ẍ0 = 0, the minimum-jerk profile of `wbc.references.min_jerk`)."""
    x0, v0, a0, x1 = (np.asarray(a, dtype=float) for a in (x0, v0, a0, x1))
    T = float(duration)
    h = x1 - x0
    return np.array([x0, v0, 0.5 * a0,
                     (20.0 * h - 12.0 * v0 * T - 3.0 * a0 * T**2) / (2.0 * T**3),
                     (-30.0 * h + 16.0 * v0 * T + 3.0 * a0 * T**2) / (2.0 * T**4),
                     (12.0 * h - 6.0 * v0 * T - a0 * T**2) / (2.0 * T**5)])


#: the last share of the swing in which the foot only descends (its horizontal motion ends
#: at t0 + (1 − DESCENT) T, where the lift β is 0.26 of its height): it lands vertically, so that
#: a heel or toe that touches first does not scuff
DESCENT = 0.2


class SwingTrajectory(Trajectory):
    """The swing foot's position over [t0, t0 + T] (world axes, m), s = (t − t0) / T ∈ [0, 1]:

        p_h(t) = quintic from the state at the last (re)plan to the goal at rest at
                 t_h = t0 + (1 − `DESCENT`) T, then the goal,
        p_z(t) = z0 + (z1 − z0) σ(s) + h β(s),   β(s) = 64 s³ (1 − s)³,

    σ the minimum-jerk profile (`quintic_to_rest` from rest), β a lift with β(½) = 1 whose rate
    and acceleration vanish at both ends (at rest at lift-off and at touchdown). `retarget`
    moves the horizontal goal at time t: a new quintic from the reference's own (p, ṗ, p̈) at
    t, so the reference stays twice continuously differentiable.
    """

    dim = 3

    def __init__(self, start: np.ndarray, goal: np.ndarray, height: float, t0: float,
                 duration: float) -> None:
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.height, self.t0, self.duration = float(height), float(t0), float(duration)
        self._z = quintic_to_rest(self.start[2:], np.zeros(1), np.zeros(1), self.goal[2:],
                                  self.duration)
        self._h_t0 = self.t0
        #: the end of the horizontal motion [s]
        self.t_horizontal = self.t0 + (1.0 - DESCENT) * self.duration
        self._h = quintic_to_rest(self.start[:2], np.zeros(2), np.zeros(2), self.goal[:2],
                                  self.t_horizontal - self.t0)

    @staticmethod
    def _poly(c: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        powers = tau ** np.arange(6)
        k = np.arange(6)
        value = powers @ c
        velocity = (k[1:] * powers[:-1]) @ c[1:]
        acceleration = (k[2:] * (k[2:] - 1) * powers[:-2]) @ c[2:]
        return value, velocity, acceleration

    def retarget(self, goal_h: np.ndarray, t: float) -> None:
        """Move the horizontal goal (x, y) to ``goal_h`` from time t (t0 ≤ t < t_h)."""
        now = self.sample(t)
        remaining = self.t_horizontal - t
        self.goal[:2] = goal_h
        self._h_t0 = t
        self._h = quintic_to_rest(now.value[:2], now.velocity[:2], now.acceleration[:2],
                                  self.goal[:2], remaining)

    def sample(self, t: float) -> Sample:
        end = self.t0 + self.duration
        tc = min(max(t, self.t0), end)
        th = min(tc, self.t_horizontal)
        h, dh, ddh = self._poly(self._h, th - self._h_t0)
        z, dz, ddz = self._poly(self._z, tc - self.t0)
        if t >= self.t_horizontal or t <= self.t0:
            dh, ddh = np.zeros(2), np.zeros(2)
        if t >= end or t <= self.t0:
            dz, ddz = np.zeros(1), np.zeros(1)
        s = (tc - self.t0) / self.duration
        u, du = s * (1.0 - s), 1.0 - 2.0 * s
        value = np.array([h[0], h[1], z[0] + self.height * 64.0 * u**3])
        velocity = np.array([dh[0], dh[1],
                             dz[0] + self.height * 192.0 * u**2 * du / self.duration])
        acceleration = np.array([ddh[0], ddh[1], ddz[0] + self.height
                                 * (384.0 * u * du**2 - 384.0 * u**2) / self.duration**2])
        return Sample(value, velocity, acceleration)


@register_task("capture_step")
class CaptureStepTask(SwingFootTask):
    """One recovery step of the foot ``frame`` when ξ leaves the support (module docstring).

    Keys: ``frame``, ``contacts`` (its point contact tasks), ``balance`` (the `capture_point`
    task), ``trigger_margin`` [m], ``swing_time`` [s], ``swing_height`` [m],
    ``landing_offset`` [m] (ξ(T) behind the middle of the new foot, against the step),
    ``max_step`` [m], ``com_height`` [m] (None: unchanged), ``settle_time`` [s],
    ``replan_until`` (a fraction of the swing, < 1 − `DESCENT`; 0: the touchdown point of
    lift-off only), and the swing task's ``kp``, ``kd``, ``mask``, ``level``, ``weight``.
    Needs `bind` (the stack's tasks) before `initialize`.
    """

    def __init__(self, name: str, frame: str, contacts: list[str], balance: str,
                 trigger_margin: float = 0.0, swing_time: float = 0.3,
                 swing_height: float = 0.05, landing_offset: float = 0.0,
                 max_step: float = 0.5, com_height: float | None = None,
                 settle_time: float = 1.0, replan_until: float = 0.0,
                 kp: float | list[float] = 400.0,
                 kd: float | list[float] | None = None, mask: list[bool] | None = None,
                 level: int = 2, weight: float | None = None) -> None:
        super().__init__(name, frame, contacts, kp, kd, mask, "world", level, weight)
        for key, value, positive in (("swing_time", swing_time, True),
                                     ("settle_time", settle_time, True),
                                     ("max_step", max_step, True),
                                     ("swing_height", swing_height, False),
                                     ("trigger_margin", trigger_margin, False)):
            if not (math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)):
                raise ValueError(f"{name}.{key}: expected a finite number "
                                 f"{'> 0' if positive else '>= 0'}, got {value!r}")
        if not (math.isfinite(replan_until) and 0.0 <= replan_until < 1.0 - DESCENT):
            raise ValueError(f"{name}.replan_until: expected a fraction of the swing in "
                             f"[0, {1.0 - DESCENT:g}) (the horizontal motion ends there), got "
                             f"{replan_until!r}")
        self.replan_until = float(replan_until)
        if com_height is not None and not (math.isfinite(com_height) and com_height > 0.0):
            raise ValueError(f"{name}.com_height: expected a height > 0 [m], got {com_height!r}")
        if not math.isfinite(landing_offset):
            raise ValueError(f"{name}.landing_offset: expected a finite number [m], got "
                             f"{landing_offset!r}")
        self.balance_name = str(balance)
        self.trigger_margin, self.swing_time = float(trigger_margin), float(swing_time)
        self.swing_height, self.max_step = float(swing_height), float(max_step)
        self.landing_offset = float(landing_offset)
        #: m_f, the middle of the foot's contact points ahead of the frame at q0 [m]
        self.foot_middle = 0.0
        self.com_height = None if com_height is None else float(com_height)
        self.settle_time = float(settle_time)
        self._contact_tasks: list[PointContactTask] = []
        self._balance: CapturePointTask | None = None
        #: the balance task's reference before the step, and the one the step gave it (put back
        #: by `initialize`, so that a second run starts from the stack's reference)
        self._balance_original = self._set_balance = None
        self._reset_state()

    def _reset_state(self) -> None:
        #: the step's phase (`PHASES`) and the times it entered each [s] (nan: not yet)
        self.phase = "stand"
        self.t_trigger = self.t_liftoff = self.t_touchdown = math.nan
        #: at lift-off: ξ₀, the CoP p of the prediction, ω, the predicted ξ(T) and the foot
        #: frame's touchdown point x_td (world x, m); at touchdown: the measured ξ
        self.xi_liftoff = self.cop_liftoff = self.omega_liftoff = math.nan
        self.xi_predicted = self.touchdown_x = self.xi_touchdown = math.nan
        #: the touchdown point of the last replan (= touchdown_x without replanning) [m]
        self.touchdown_x_final = math.nan
        self._lift_x = math.nan

    def bind(self, tasks: Mapping[str, Task]) -> None:
        missing = [n for n in self.contacts if n not in tasks]
        if missing:
            raise ValueError(f"{self.name}.contacts: no task {', '.join(missing)} in the stack")
        wrong = [n for n in self.contacts if not isinstance(tasks[n], PointContactTask)]
        if wrong:
            raise ValueError(f"{self.name}.contacts: {', '.join(wrong)} is not a point_contact "
                             "task")
        balance = tasks.get(self.balance_name)
        if not isinstance(balance, CapturePointTask):
            what = "no task of that name" if balance is None else \
                f"a {balance.type_name} task"
            raise ValueError(f"{self.name}.balance: expected the name of a capture_point task, "
                             f"got {self.balance_name!r} ({what})")
        self._contact_tasks = [tasks[n] for n in self.contacts]  # type: ignore[misc]
        self._balance = balance

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        if self._balance is None:
            raise RuntimeError(f"task {self.name!r}: bind(tasks) must come before initialize "
                               "(Controller.initialize and wbc.config.build_stack do it)")
        balance = self._balance
        if balance.reference is not None and balance.reference is self._set_balance:
            # a new run starts from the stack's reference, not from the last step's
            if self._balance_original is None:
                balance.reference = None
                balance.initialize(model, q0)
            else:
                balance.set_reference(self._balance_original)
        self._balance_original, self._set_balance = balance.reference, None
        self.reference.position = self.reference.orientation = None  # hold the initial pose
        super().initialize(model, q0)
        self._reset_state()
        model.update(q0, np.zeros(model.nv))
        self.home = model.frame_position(self.frame).copy()
        self.home_rotation = model.frame_rotation(self.frame).copy()
        xs = [model.frame_position(t.frame)[0] for t in self._contact_tasks]
        self.foot_middle = float(np.mean(xs) - self.home[0])

    # ------------------------------------------------------------------ the step
    def _support(self, ctx: TaskContext) -> tuple[np.ndarray, np.ndarray, float]:
        """(x of the support points, their f_min, ω) of the balance task's support now."""
        model = ctx.model
        support = self._balance.support_state(ctx.layout)
        pts = np.array([model.frame_position(f) for f, _, _ in support])
        height = max(float(model.com[2] - pts[:, 2].mean()), 1e-3)
        return pts[:, 0], np.array([s[1] for s in support]), math.sqrt(GRAVITY / height)

    def _capture_state(self, ctx: TaskContext) -> tuple[float, float, float, float]:
        """(ξ, p_min, p_max, ω) along x of the balance task's support now."""
        model = ctx.model
        xs, f_min, omega = self._support(ctx)
        lo, hi = cop_range(xs, f_min, model.mass * GRAVITY)
        return float(capture_point(model.com, model.com_velocity, omega)[0]), lo, hi, omega

    def touchdown_point(self, ctx: TaskContext, duration: float
                        ) -> tuple[float, float, float, float, float]:
        """(ξ₀, p, ω, ξ(T), x_td) at the model's state for a touchdown ``duration`` [s] ahead:
        the stance support's CoP range, p = clip(ξ₀, p_min, p_max), `touchdown_xi`, and the
        frame's touchdown x, ξ(T) − m_f + σ b within ``max_step`` of the lift-off x."""
        xi, lo, hi, omega = self._capture_state(ctx)
        p = min(max(xi, lo), hi)
        predicted = touchdown_xi(xi, p, omega, duration)
        sigma = 1.0 if predicted >= self._lift_x else -1.0
        x_td = predicted - self.foot_middle + sigma * self.landing_offset
        x_td = min(max(x_td, self._lift_x - self.max_step), self._lift_x + self.max_step)
        return xi, p, omega, predicted, x_td

    def begin_step(self, ctx: TaskContext) -> None:
        """Advance the step's phases at time t (module docstring)."""
        if self.phase == "done":
            return
        model, t = ctx.model, ctx.t
        if self.phase == "stand":
            xi, lo, hi, _ = self._capture_state(ctx)
            if lo - self.trigger_margin <= xi <= hi + self.trigger_margin:
                return
            self.phase, self.t_trigger = "release", t
            for contact in self._contact_tasks:
                contact.release(t, contact.release_duration)
            if self.com_height is not None:
                ref = self._balance.reference.sample(t).value
                goal = np.array([ref[0], ref[1], self.com_height])
                duration = max(c.release_duration for c in self._contact_tasks) \
                    + self.swing_time
                self._set_balance = MinJerk(ref.copy(), goal, t, duration)
                self._balance.set_reference(self._set_balance)
            return
        if self.phase == "release":
            if any(c.contact.active for c in self._contact_tasks):
                return
            start = model.frame_position(self.frame).copy()
            self._lift_x = float(start[0])
            xi, p, omega, predicted, x_td = self.touchdown_point(ctx, self.swing_time)
            goal = np.array([x_td, start[1], self.home[2]])
            self.set_reference(SwingTrajectory(start, goal, self.swing_height, t,
                                               self.swing_time))
            self.reference.orientation = FixedOrientation(self.home_rotation)
            self.phase, self.t_liftoff = "swing", t
            self.xi_liftoff, self.cop_liftoff, self.omega_liftoff = xi, p, omega
            self.xi_predicted, self.touchdown_x = predicted, x_td
            self.touchdown_x_final = x_td
            return
        if t < self.t_liftoff + self.swing_time - 1e-12:  # swinging
            if t < self.t_liftoff + self.replan_until * self.swing_time:
                remaining = self.t_liftoff + self.swing_time - t
                x_td = self.touchdown_point(ctx, remaining)[4]
                trajectory = self.reference.position
                trajectory.retarget(np.array([x_td, trajectory.goal[1]]), t)
                self.touchdown_x_final = x_td
            return
        for contact in self._contact_tasks:
            contact.make_contact(t)
        self.reference.position = SetPoint(self.reference.position.sample(t).value.copy())
        balance = self._balance
        xs = np.array([model.frame_position(f)[0] for f in balance.support])
        _, _, omega = self._support(ctx)
        xi = capture_point(model.com, model.com_velocity, omega)
        ref = balance.reference.sample(t).value
        start = np.array([xi[0], ref[1], ref[2]])
        goal = np.array([0.5 * (xs.min() + xs.max()), ref[1],
                         ref[2] if self.com_height is None else self.com_height])
        self._set_balance = MinJerk(start, goal, t, self.settle_time)
        balance.set_reference(self._set_balance)
        balance.integral[:] = 0.0
        balance.reset_integral_at = t + self.settle_time  # what the move's transient wound up
        self.phase, self.t_touchdown, self.xi_touchdown = "done", t, float(xi[0])
