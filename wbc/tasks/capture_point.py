"""Capture-point balance: the CoM acceleration from the divergent component of motion (issue 17).

The linear inverted pendulum (LIP) on a flat floor at height z_f, with the CoM at height
z = c_z − z_f and ω = √(g / z):

    c̈_h = ω² (c_h − p),           ξ = c_h + ċ_h / ω  (capture point, horizontal axes h),
    ξ̇ = ω (ξ − p),               ċ_h = −ω (c_h − ξ),

so the CoM follows ξ stably and only ξ diverges; p is the centre of pressure (CoP). The task
chooses the CoP from ξ's error, the capture-point law (Englsberger et al. 2011),

    p* = ξ − ξ̇_d / ω + (k_ξ / ω) (ξ − ξ_d) − ν / ω²,     ξ_d = c_d + ċ_d / ω,

which makes ξ̇ − ξ̇_d = −k_ξ (ξ − ξ_d) while p* is realisable, clips it to the CoP range the
contacts can realise (below), and commands the CoM acceleration that CoP gives:

    c̈_h* = ω_a² (c_h − p) + a_hip,     p = clip(p*, p_min, p_max),
    a_hip = clip(hip_gain ω_a² (p − p*), ±hip_limit)                     (hip strategy),

with ω_a² = (g + z̈*) / z (the LIP with the commanded vertical acceleration). Inside the support
a_hip = 0 and the centroidal angular momentum is free to stay at zero (the `angular_momentum`
task below this one); where the CoP saturates, a_hip asks the rest of the horizontal force of
the centroidal moment, i.e. of a rate of angular momentum (the centroidal moment pivot leaves
the support: torso pitch and hip torques), which the lower tasks (torso pitch, momentum)
give back once ξ is inside again.

The realisable CoP range. With n point contacts at x_i, each carrying at least f_min [N] of a
total normal force F = m (g + z̈*) (the model's mass), the CoP Σ f_i x_i / F reaches at most

    p_max = x_max − f_min Σ_i (x_max − x_i) / F,   p_min = x_min + f_min Σ_i (x_i − x_min) / F

(every point but the edge one at f_min); the task keeps ``cop_margin`` [m] more inside. With
per-point bounds f_min,i ≤ f_i ≤ f_max,i (a contact's release or touchdown ramp) p_max puts every
point at f_min,i and the rest F − Σ f_min,i on the points in decreasing x, each up to f_max,i
(the closed form above when the front point can take all of it; p_min mirrored).

The support is the listed frames whose contact (the stack's point contact on that frame) is
active, each with f_min = min(``fz_min``, f_max) and the contact's current f_max
(`PointContactTask.update_state`: a released foot leaves the support, a foot touching down
joins it with its ramp); a frame without a contact
task counts as always in support at ``fz_min``. The height z and ω are taken over the same
points.

Vertical axis: c̈_z* = c̈_d + K_d (ċ_d − ċ) + K_p (c_d − c) + ν_z. Integral action on every
selected axis, ν_k = clip(ν_{k−1} + K_i e_k Δt, ±integral_limit) with e = c_d − c, removes the
CoM's steady error under model mismatch (wrong link masses: a weight the model does not know,
or a CoM the model puts elsewhere); horizontally it shifts the CoP by −ν/ω², and it is held
(not integrated) while the CoP is clipped (anti-windup); ``reset_integral_at`` clears it once.

The term is the CoM task's: Σ (J_c v̇ + J̇_c v) = Σ c̈* over the selected world axes, so that it
runs wherever the `com` task would (either QP formulation, on the compiled path as a
Python-defined task: it reads q and v, the CoM Jacobian and the support frames' positions).

Velocity filter: with ``velocity_filter`` = τ > 0 [s] the law (ξ and the vertical K_d term) uses
a first-order low-pass of the measured CoM velocity, ċ_f ← ċ_f + Δt / (τ + Δt) (ċ − ċ_f),
advanced once per time t (encoder noise on v enters ξ with a gain (1 + k_ξ/ω)/ω and c̈_z with
K_d; the filter trades it for a lag ≈ τ). τ = 0 (default): the measured velocity.
"""

from __future__ import annotations

import math

import numpy as np

from wbc.model import RobotModel
from wbc.tasks.base import LinearTerm, TaskContext, VariableLayout, as_gain, register_task
from wbc.tasks.com import CoMTask

GRAVITY = 9.81


def capture_point(c: np.ndarray, cdot: np.ndarray, omega: float) -> np.ndarray:
    """ξ = c + ċ / ω (horizontal components, or any)."""
    return np.asarray(c, dtype=float) + np.asarray(cdot, dtype=float) / omega


def cop_range(xs: np.ndarray, f_min: float | np.ndarray, total: float,
              f_max: np.ndarray | None = None) -> tuple[float, float]:
    """(p_min, p_max) [m] of Σ f_i x_i / F over f_min,i ≤ f_i ≤ f_max,i, Σ f_i = F [N] (see
    the module docstring); ``f_min`` one floor for all points or one per point, ``f_max``
    per point (None: unbounded).

    Empty (p_min > p_max) when Σ f_min,i > F; the caller then keeps the middle. When
    Σ f_max,i < F both ends are the CoP of every point at its f_max,i.
    """
    xs = np.asarray(xs, dtype=float)
    lo, hi = float(xs.min()), float(xs.max())
    if total <= 0.0:
        mid = 0.5 * (lo + hi)
        return mid, mid
    fmin = np.broadcast_to(np.asarray(f_min, dtype=float), xs.shape)
    if (f_max is None or float(fmin.sum()) >= total
            or float(np.min(np.asarray(f_max, dtype=float) - fmin)) >= total):
        # no upper bound binds: the edge point takes the rest (closed form)
        return (lo + float(np.sum(fmin * (xs - lo))) / total,
                hi - float(np.sum(fmin * (hi - xs))) / total)
    fmax = np.maximum(np.asarray(f_max, dtype=float), fmin)
    if float(fmax.sum()) <= total:
        p = float(np.sum(fmax * xs) / fmax.sum()) if fmax.sum() > 0.0 else 0.5 * (lo + hi)
        return p, p

    def extreme(order: np.ndarray) -> float:
        rest = total - float(fmin.sum())
        f = fmin.copy()
        for i in order:  # the rest on the points in order, each up to its f_max
            add = min(max(rest, 0.0), float(fmax[i] - fmin[i]))
            f[i] += add
            rest -= add
        return float(np.sum(f * xs)) / total

    return extreme(np.argsort(xs, kind="stable")), extreme(np.argsort(-xs, kind="stable"))


@register_task("capture_point")
class CapturePointTask(CoMTask):
    """CoM acceleration from the capture point's error, CoP kept in the support (module doc).

    ``support``: the contact frames whose positions span the support (e.g. the four foot
    corners); ``fz_min`` their normal-force floor [N] (the contacts' own); ``cop_margin`` [m];
    ``k_xi`` [1/s] the capture-point gain; ``kp``, ``kd`` the vertical PD (and the horizontal
    PD when the support is empty); ``ki`` [1/s³] and ``integral_limit`` [m/s²] per axis;
    ``hip_gain`` (0: ankle strategy only, 1: the whole unrealisable CoP shift asked of the
    angular momentum) and ``hip_limit`` [m/s²]; ``velocity_filter`` [s] the time constant of
    the low-pass on the CoM velocity the law uses (0: none); ``mask`` over (x, y, z) as for
    `com`. A `CoMTask` whose desired acceleration is the law above: its term, reference and
    tracking errors are the `com` task's.
    """

    def __init__(self, name: str, support: list[str], fz_min: float = 5.0,
                 cop_margin: float = 0.005, k_xi: float = 3.0,
                 kp: float | list[float] = 30.0, kd: float | list[float] | None = None,
                 ki: float | list[float] = 0.0, integral_limit: float | list[float] = 3.0,
                 hip_gain: float = 0.0, hip_limit: float = 2.0,
                 velocity_filter: float = 0.0, mask: list[bool] | None = None, level: int = 1,
                 weight: float | None = None) -> None:
        super().__init__(name, kp=kp, kd=kd, mask=[True, False, True] if mask is None else mask,
                         level=level, weight=weight)
        if not support:
            raise ValueError(f"{name}.support: name at least one contact frame")
        self.support = [str(s) for s in support]
        self.fz_min = float(fz_min)
        self.cop_margin = float(cop_margin)
        self.k_xi = float(k_xi)
        for key, value in (("fz_min", self.fz_min), ("cop_margin", self.cop_margin),
                           ("k_xi", self.k_xi), ("hip_gain", float(hip_gain)),
                           ("hip_limit", float(hip_limit)),
                           ("velocity_filter", float(velocity_filter))):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}.{key}: expected a finite number >= 0, got {value!r}")
        self.ki = as_gain(ki, 3, f"{name}.ki")
        self.integral_limit = as_gain(integral_limit, 3, f"{name}.integral_limit")
        self.hip_gain = float(hip_gain)
        self.hip_limit = float(hip_limit)
        self.velocity_filter = float(velocity_filter)
        #: the filtered CoM velocity (None until the first step) and the time it was advanced
        self.com_velocity: np.ndarray | None = None
        self._filter_t = -math.inf
        #: ν [m/s²], the integral term per axis (world x, y, z)
        self.integral = np.zeros(3)
        self._last_t = -math.inf
        #: ν is reset to 0 once, at the first step at or after this time [s]: at the end of a
        #: planned move whose start was far from the CoM (`capture_step`'s settling), what ν
        #: integrated was that move's transient, not a steady error
        self.reset_integral_at = math.inf
        #: the last step's quantities (for logs and tests): ξ, the CoP law's p* and the CoP
        #: kept, the range, a_hip (horizontal components x, y; z unused) and ω
        self.xi = np.zeros(3)
        self.cop_desired = np.zeros(3)
        self.cop = np.zeros(3)
        self.cop_min = np.zeros(3)
        self.cop_max = np.zeros(3)
        self.hip_acceleration = np.zeros(3)
        self.omega = 0.0
        #: the support at this step: (frame, f_min [N], f_max [N]) of each listed frame in
        #: support (`support_state`); None: every frame at ``fz_min``
        self.support_now: list[tuple[str, float, float]] | None = None

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        for frame in self.support:
            if not model.has_frame(frame):
                raise ValueError(f"task {self.name!r}: the robot has no frame {frame!r}")
        super().initialize(model, q0)
        self.integral = np.zeros(3)
        self._last_t = -math.inf
        self.reset_integral_at = math.inf
        self.com_velocity = None
        self._filter_t = -math.inf

    def support_state(self, layout: VariableLayout) -> list[tuple[str, float, float]]:
        """(frame, f_min, f_max) of each listed frame in support: those whose point contact
        (a contact of ``layout`` on that frame) is active, with f_min = min(``fz_min``, its
        current f_max) and its current f_max [N] (a release or touchdown ramp), and those
        without a contact, at ``fz_min`` and unbounded (module docstring)."""
        by_frame = {c.frame: c for c in layout.contacts}
        out = []
        for frame in self.support:
            contact = by_frame.get(frame)
            if contact is None:
                out.append((frame, self.fz_min, math.inf))
            elif contact.active:  # the task's floor, capped by the contact's ramp
                out.append((frame, min(self.fz_min, float(contact.fz_max)),
                            float(contact.fz_max)))
        return out

    def compute(self, ctx: TaskContext) -> LinearTerm:
        self.support_now = self.support_state(ctx.layout)
        return super().compute(ctx)

    def filtered_velocity(self, measured: np.ndarray, t: float, dt: float) -> np.ndarray:
        """ċ_f: the measured CoM velocity through the first-order low-pass of time constant
        ``velocity_filter`` (advanced once per time t; the measurement itself when 0)."""
        measured = np.asarray(measured, dtype=float)
        if self.velocity_filter <= 0.0:
            return measured
        if self.com_velocity is None:
            self.com_velocity = measured.copy()
            self._filter_t = t
        elif t > self._filter_t:
            alpha = dt / (self.velocity_filter + dt) if dt > 0.0 else 1.0
            self.com_velocity = self.com_velocity + alpha * (measured - self.com_velocity)
            self._filter_t = t
        return self.com_velocity

    def desired_acceleration(self, model: RobotModel, t: float, dt: float,
                             integrate: bool = True) -> np.ndarray:
        """c̈* (world x, y, z) at the model's state; advances ν once per time t if
        ``integrate`` (see the module docstring)."""
        ref = self.reference.sample(t)
        c = model.com
        cdot = self.filtered_velocity(model.com_velocity, t, dt)
        support = self.support_now
        if not support:  # no contact information (or nothing in support): every listed frame
            support = [(f, self.fz_min, math.inf) for f in self.support]
        pts = np.array([model.frame_position(f) for f, _, _ in support])
        f_min = np.array([s[1] for s in support])
        f_max = np.array([s[2] for s in support])
        height = c[2] - float(pts[:, 2].mean())
        omega = math.sqrt(GRAVITY / max(height, 1e-3))
        err = ref.value - c
        acc = np.zeros(3)
        # vertical: PD (+ ν below)
        acc[2] = (ref.acceleration[2] + self.kd[2] * (ref.velocity[2] - cdot[2])
                  + self.kp[2] * err[2] + self.integral[2])
        if not self.mask[2]:
            acc[2] = 0.0
        total = model.mass * max(GRAVITY + acc[2], 0.0)
        w2 = max(GRAVITY + acc[2], 0.0) / max(height, 1e-3)
        xi = capture_point(c, cdot, omega)
        xi_d = capture_point(ref.value, ref.velocity, omega)
        xi_d_dot = ref.velocity + ref.acceleration / omega
        clipped = np.zeros(3, dtype=bool)
        for k in (0, 1):
            p_star = (xi[k] - xi_d_dot[k] / omega + self.k_xi / omega * (xi[k] - xi_d[k])
                      - self.integral[k] / omega**2)
            lo, hi = cop_range(pts[:, k], f_min, total, f_max)
            lo, hi = lo + self.cop_margin, hi - self.cop_margin
            if lo > hi:
                lo = hi = 0.5 * (lo + hi)
            p = min(max(p_star, lo), hi)
            clipped[k] = p != p_star
            a_hip = max(-self.hip_limit, min(self.hip_limit, self.hip_gain * w2 * (p - p_star)))
            acc[k] = w2 * (c[k] - p) + a_hip
            self.cop_desired[k], self.cop[k] = p_star, p
            self.cop_min[k], self.cop_max[k] = lo, hi
            self.hip_acceleration[k] = a_hip
        self.xi, self.omega = xi, omega
        if t >= self.reset_integral_at:
            self.integral[:] = 0.0
            self.reset_integral_at = math.inf
        if integrate and t > self._last_t:
            self._last_t = t
            grow = self.mask & ~clipped
            self.integral[grow] = np.clip(self.integral[grow] + self.ki[grow] * err[grow] * dt,
                                          -self.integral_limit[grow],
                                          self.integral_limit[grow])
        return acc
