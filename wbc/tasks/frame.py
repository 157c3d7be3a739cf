"""Shared machinery of the frame motion tasks (pose, position, orientation).

A frame task drives the 6-D acceleration of a frame (origin acceleration a, angular
acceleration α, world axes) towards

    ẍ* = ẍ_d + K_d (ẋ_d − ẋ) + K_p e,     e = (p_d − p ; log(R_d Rᵀ)),

where log is the SO(3) logarithm (a rotation vector in world axes). The rows it keeps are
chosen by an axis mask expressed in a *task frame* with rotation R_t: ``"world"`` (R_t = I),
``"local"`` (the frame's own axes, R_t = R) or the name of another frame of the model. The
term is the equality

    Σ R_tᵀ (J v̇ + J̇ v) = Σ (R_tᵀ ẍ* + ν)   (Σ: the selected rows; gains in task-frame axes),

with J the world-aligned frame Jacobian. Gains K_p [1/s²], K_d [1/s] are scalars or per axis.

**Integral action** (``ki`` K_i [1/s³], default 0: off). ν is the integral term, the
integrated error in task-frame axes, advanced once per control step k (period Δt, backward
Euler) and clamped per axis (anti-windup, ``integral_limit`` ν_max [m/s² on position axes,
rad/s² on orientation axes]):

    ν_k = clip(ν_{k−1} + K_i Σ R_tᵀ e_k Δt, −ν_max, ν_max),     ν = 0 at `initialize`.

*Why.* The QP's torques are exact only for the controller's model: an unmodelled payload,
wrong link masses or joint friction make the achieved acceleration ẍ = ẍ* + ν + d with an
unknown disturbance acceleration d in the task space. With PD alone (ν = 0) the error settles
at |e_ss| = |d| / K_p (for a payload of mass m and the model's task inertia Λ:
|e_ss| ≈ m g / (Λ K_p)). With the integral, ë + K_d ė + K_p e + ν = −d and ν̇ = K_i e give,
per axis,

    e⃛ + K_d ë + K_p ė + K_i e = −ḋ,      e(s) / d(s) = −s / (s³ + K_d s² + K_p s + K_i),

so a constant d (a payload's weight, a steady push, the gravity error of wrong link masses in
a held pose) is rejected, e → 0, whenever the polynomial is Hurwitz, i.e. 0 < K_i < K_d K_p
(Routh); a slowly varying d (a payload's inertial force on a circle) is attenuated by the
same transfer function, ~ω/K_i at low frequency ω. A practical choice keeps the integral's
pole well below the PD bandwidth √K_p, e.g. K_i ≈ 0.1 K_d K_p. If the plant's true task
inertia is larger than the model's (a payload), it scales the loop gain by α = Λ_model /
Λ_true < 1 and the bound becomes K_i < α K_d K_p.

*Why here, and not an estimator.* The integral needs nothing beyond the joint encoders, and
it rejects every slowly varying cause at once (payload weight, mass errors, friction, a
steady push), while compensating the wrench measured by the wrist F/T sensor only covers
what hangs below the sensor, and its inertial part is a delayed feedback of the arm's own
acceleration with a gain of payload over arm task inertia, which is not small for a few kg
on the WAM's wrist (not implemented; the gravity part alone is what the integral removes).
Its price is the slower transient of a third-order loop, and windup, which the clamp bounds:
the task does not see the torque limits, so while the QP cannot realise ẍ* (saturated
torques, a higher-priority task) the integral grows at most to ±ν_max, which should be set a
little above the largest disturbance acceleration it must cancel (for the WAM's tool under a
3 kg payload: 15 m/s² on position, 80 rad/s² on the light wrist's orientation; see
scenarios/wam_circle_robustness.yaml). A hard acceleration bound at a higher priority
(``joint_limits``' ``max_acceleration`` ā) caps the torque the integral can add on joint j
at M_jj ā_j: size ā from the torque limits, not from the nominal motion.

The integral is a time integral: it is advanced at most once per control time t (evaluating
the task twice at the same t does not integrate twice); `reset_integral` clears it.

**Characteristic length** (``characteristic_length`` L [m], default 0.1). When a limit or a
competing task makes the pose unreachable, the QP shares the error between position and
orientation by the residual metric, and the dynamic metric Λ prices an orientation error at
the wrist's small rotational inertia: on the WAM at `ready`, 1/230 of a position error of the
same size (rad against m). With L > 0 the formulations weigh the task's angular rows so that
an orientation error θ costs on average at least what a position error L θ does
(`wbc.formulations.base.length_scale`); L = 0 keeps Λ as it is. A task with only angular
(or only linear) rows has nothing to compare and is not rescaled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.model import RobotModel
from wbc.references import (
    FixedOrientation,
    OrientationTrajectory,
    SetPoint,
    Trajectory,
)
from wbc.tasks.base import LinearTerm, Task, TaskContext, as_gain, critical_damping

#: default L [m] of `FrameTask.characteristic_length`: a short tool's reach, the lever at which
#: a user reads a rotation as a displacement (1° of orientation error then weighs, on average
#: over the axes, at least as much as 1.7 mm of position error; `wbc.formulations.base.
#: length_scale`). 0.3 m tracks the
#: weighted QP's orientation closer still (wam_circle_horizontal: 0.04° against 0.43° rms)
#: but made ProxSuite fail 4 steps of wam_circle's Python hierarchy (DAQP took them)
CHARACTERISTIC_LENGTH = 0.1


@dataclass
class PoseReference:
    """Desired motion of a frame: a position trajectory, an orientation trajectory, or both."""

    position: Trajectory | None = None
    orientation: OrientationTrajectory | None = None


class FrameTask(Task):
    """Base of the frame tasks; subclasses choose which of the 6 components exist."""

    #: which 3-blocks of (linear; angular) this task type controls
    components: tuple[str, ...] = ("linear", "angular")

    def __init__(self, name: str, frame: str, kp: float | list[float] = 100.0,
                 kd: float | list[float] | None = None, mask: list[bool] | None = None,
                 task_frame: str = "world", level: int = 1, weight: float | None = None,
                 ki: float | list[float] = 0.0,
                 integral_limit: float | list[float] = 10.0,
                 characteristic_length: float = CHARACTERISTIC_LENGTH) -> None:
        super().__init__(name, level, weight)
        if not (math.isfinite(characteristic_length) and characteristic_length >= 0.0):
            raise ValueError(f"{name}.characteristic_length: a length >= 0 [m], got "
                             f"{characteristic_length!r}")
        self.characteristic_length = float(characteristic_length)
        self.frame = frame
        size = 3 * len(self.components)
        self.kp = as_gain(kp, size, f"{name}.kp")
        self.kd = critical_damping(self.kp) if kd is None else as_gain(kd, size, f"{name}.kd")
        mask = [True] * size if mask is None else list(mask)
        if len(mask) != size:
            raise ValueError(f"{name}.mask: expected {size} booleans, got {len(mask)}")
        if not any(mask):
            raise ValueError(f"{name}.mask: selects no axis")
        self.mask = np.array(mask, dtype=bool)
        self.task_frame = task_frame
        self.ki = as_gain(ki, size, f"{name}.ki")
        self.ki_limit = as_gain(integral_limit, size, f"{name}.integral_limit")
        #: ν, the integral term [m/s², rad/s²], task-frame axes (all 3k components)
        self.integral_term = np.zeros(size)
        self._integral_t: float | None = None
        #: how many times `reset_integral` ran (the compiled backend follows resets by it)
        self.integral_resets = 0
        self.reference = PoseReference()
        self._rows = int(self.mask.sum())
        self._rows6 = np.concatenate([
            np.arange(3) if c == "linear" else np.arange(3, 6) for c in self.components
        ])

    def angular_rows(self) -> np.ndarray:
        """The selected rows that belong to the angular component (task-frame axes)."""
        return self._rows6[self.mask] >= 3

    def reset_integral(self) -> None:
        """ν = 0 (and the next evaluation integrates again)."""
        self.integral_term[:] = 0.0
        self._integral_t = None
        self.integral_resets += 1

    def advance_integral(self, err_task: np.ndarray, t: float, dt: float) -> np.ndarray:
        """ν_k = clip(ν_{k−1} + K_i Σ e_k Δt, ±ν_max) from the error in task-frame axes.

        Advances once per control time ``t`` (a second call at the same t returns ν_k again);
        axes outside the mask keep ν = 0. Returns ν (all 3k components, task-frame axes).
        """
        if not np.any(self.ki) or t == self._integral_t:
            return self.integral_term
        self._integral_t = t
        grow = self.ki * err_task * dt
        grow[~self.mask] = 0.0
        self.integral_term = np.clip(self.integral_term + grow, -self.ki_limit, self.ki_limit)
        self.integral_term[~self.mask] = 0.0
        return self.integral_term

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        self.reset_integral()
        model.frame_id(self.frame)  # fail early on an unknown frame
        if self.task_frame not in ("world", "local"):
            model.frame_id(self.task_frame)
        model.update(q0, np.zeros(model.nv))
        if self.reference.position is None and "linear" in self.components:
            self.reference.position = SetPoint(model.frame_position(self.frame).copy())
        if self.reference.orientation is None and "angular" in self.components:
            self.reference.orientation = FixedOrientation(
                model.frame_rotation(self.frame).copy())

    def set_reference(self, reference: PoseReference | Trajectory | OrientationTrajectory) -> None:
        if isinstance(reference, Trajectory):
            reference = PoseReference(position=reference)
        elif isinstance(reference, OrientationTrajectory):
            reference = PoseReference(orientation=reference)
        if reference.position is not None:
            if "linear" not in self.components:
                raise TypeError(f"task {self.name!r} controls no position")
            if reference.position.dim != 3:
                raise ValueError(f"task {self.name!r}: a position reference has 3 components")
            self.reference.position = reference.position
        if reference.orientation is not None:
            if "angular" not in self.components:
                raise TypeError(f"task {self.name!r} controls no orientation")
            self.reference.orientation = reference.orientation

    def task_rotation(self, model: RobotModel) -> np.ndarray:
        """R_t: the rotation whose axes the mask and the gains refer to."""
        if self.task_frame == "world":
            return np.eye(3)
        if self.task_frame == "local":
            return model.frame_rotation(self.frame)
        return model.frame_rotation(self.task_frame)

    def reference_errors(self, model: RobotModel, t: float
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e, ė, ẍ_d) stacked over the task's components, world axes.

        e = (p_d − p; log(R_d Rᵀ)), ė = (v_d − v; ω_d − ω), ẍ_d = (a_d; α_d).
        """
        velocity = model.frame_velocity(self.frame)
        err, derr, ff = [], [], []
        for c in self.components:
            if c == "linear":
                ref = self.reference.position.sample(t)
                err.append(ref.value - model.frame_position(self.frame))
                derr.append(ref.velocity - velocity[:3])
                ff.append(ref.acceleration)
            else:
                ref = self.reference.orientation.sample(t)
                err.append(pin.log3(ref.rotation @ model.frame_rotation(self.frame).T))
                derr.append(ref.omega - velocity[3:])
                ff.append(ref.alpha)
        return np.concatenate(err), np.concatenate(derr), np.concatenate(ff)

    def compute(self, ctx: TaskContext) -> LinearTerm:
        """A = Σ R_tᵀ J (on the v̇ columns), b = Σ (R_tᵀ (ẍ* − J̇ v) + ν); advances ν (``ki``)."""
        model, layout = ctx.model, ctx.layout
        J = model.frame_jacobian(self.frame)[self._rows6]
        drift = model.frame_drift(self.frame)[self._rows6]
        err, derr, ff = self.reference_errors(model, ctx.t)
        if self.task_frame == "world":
            b = ff + self.kd * derr + self.kp * err - drift
            err_t = err
        else:
            # rotate every 3-block into task-frame axes, where gains and mask are defined
            Rt_T = self.task_rotation(model).T
            k = len(self.components)
            J = (Rt_T @ J.reshape(k, 3, -1)).reshape(3 * k, -1)

            def rotate(x: np.ndarray) -> np.ndarray:
                return (Rt_T @ x.reshape(k, 3).T).T.ravel()

            err_t = rotate(err)
            b = rotate(ff) + self.kd * rotate(derr) + self.kp * err_t - rotate(drift)
        if np.any(self.ki):
            b = b + self.advance_integral(err_t, ctx.t, ctx.dt)
        A = layout.zeros(self._rows)
        A[:, layout.dv] = J[self.mask]
        return LinearTerm.eq(A, b[self.mask])

    def tracking_errors(self, model: RobotModel, t: float) -> dict[str, float]:
        """Error norms over the selected axes at the model's state: position [m], orientation [rad].

        The model must be updated at the state to judge (e.g. the plant's true state).
        """
        R_t = self.task_rotation(model)
        out = {}
        for i, c in enumerate(self.components):
            sel = self.mask[3 * i:3 * i + 3]
            if c == "linear":
                e = self.reference.position.sample(t).value - model.frame_position(self.frame)
                out["position"] = float(np.linalg.norm((R_t.T @ e)[sel]))
            else:
                R_d = self.reference.orientation.sample(t).rotation
                e = pin.log3(R_d @ model.frame_rotation(self.frame).T)
                out["orientation"] = float(np.linalg.norm((R_t.T @ e)[sel]))
        return out
