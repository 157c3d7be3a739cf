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

**Representations** (the seeds' lecture 4, Khatib 1987: ẋ = E(x) J₀ q̇; one implementation,
wbc/compiled/src/representation.hpp, which the Python path calls too). The position may be
given in ``coordinates``

- ``cartesian`` (default): p in the task frame's axes, as above;
- ``cylindrical``: x = (ρ, θ, z) [m, rad, m] of p_l = R_cᵀ (p − o), ρ = √(x² + y²),
  θ = atan2(y, x);
- ``spherical``: x = (ρ, θ, φ) [m, rad, rad], ρ = |p_l|, θ the azimuth, φ = atan2(√(x² + y²), z)
  the angle from the axis;

about a coordinate frame: ``origin`` o (a point [m], world, ``world`` (the default) or the
name of a frame: its position at `initialize`, then held), ``axis`` (its z, world, default up) and
``zero_angle_direction`` (θ = 0: that direction projected normal to the axis; default world
x, or y for an axis along x). The orientation may be given by its ``representation``:

- ``log_map`` (default): e = log(R_d Rᵀ) as above;
- ``euler_zxz``: x = (ψ, θ, φ) [rad], R = R_z(ψ) R_x(θ) R_z(φ), θ ∈ [0, π], its reference
  an angle trajectory (`PoseReference.angles`); rows E_R J_ω;
- ``quaternion``, ``direction_cosines``: the redundant ones (4 and 9 numbers); they enter by
  their left inverse, e = E⁺ (x_d − x) (2 vec(λ_d ⊗ λ*), ½ Σ r_i × r_d,i), on the rows J_ω
  with the gains per world axis. Both errors are 2 sin(θ/2) u and sin θ u for a rotation θ
  about u (not θ u): the direction-cosine error vanishes at θ = π, an unstable equilibrium.

Then the rows are E J (E R_cᵀ J_v for the position), the drift E J̇ v + Ė J v, and e = x_d − x
(angles wrapped to (−π, π]), ė = ẋ_d − E J v, ẍ_d, gains, mask and ``ki`` are per coordinate:
``kp: [4000, 100, 4000]`` holds a cylinder's radius and height stiffly and leaves its angle
compliant. The formulations see only the rows, so OSC's Λ is that of the representation,
Λ_x = (E J M⁻¹ Jᵀ Eᵀ)⁻¹ = E⁻ᵀ Λ₀ E⁻¹. A position or Euler-angle reference is a trajectory in
those coordinates (a circle about the axis is θ going linearly). Near a representation
singularity (the axis, ρ = 0 or, spherical, sin φ = 0; Euler gimbal lock sin θ = 0) E's
divisor d is damped, d_ε = (d² + ε²)/(2ε) below ε (``singular_distance`` ε [m], default 0.01;
``singular_sine`` ε of sin θ, default 0.05): E, ẋ and the drift stay bounded and are exact
beyond ε, and the feedback K_p e + K_d ė of the angle d divides is scaled by σ = d/d_ε (0 on
the singularity), so that an angle that is undefined there (θ on the axis) and flips as the
frame passes does not step the torques: it is held by its feedforward and the other
coordinates' feedback. At gimbal lock ψ and φ apart are undefined but the turn about z,
ψ + c φ (c = sign cos θ), is not: its error keeps its whole feedback on ψ's row and φ's own
fades by σ (e_ψ ← σ e_ψ + (1 − σ) wrap(e_ψ + c e_φ), e_φ ← σ e_φ, ė alike). A representation needs
``task_frame: world`` (its coordinate frame gives the axes).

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

from wbc import representations
from wbc.model import RobotModel
from wbc.references import (
    Circle,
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


#: the position coordinates and orientation representations a frame task takes, by name (the
#: kernel's enums Coordinates and Representation, in this order)
COORDINATES = ("cartesian", "cylindrical", "spherical")
REPRESENTATIONS = ("log_map", "euler_zxz", "quaternion", "direction_cosines")


@dataclass
class PoseReference:
    """Desired motion of a frame: a position trajectory (in the task's coordinates), an
    orientation trajectory, or, for a ``euler_zxz`` task, an angle trajectory (ψ, θ, φ) [rad]."""

    position: Trajectory | None = None
    orientation: OrientationTrajectory | None = None
    angles: Trajectory | None = None


class FrameTask(Task):
    """Base of the frame tasks; subclasses choose which of the 6 components exist."""

    #: which 3-blocks of (linear; angular) this task type controls
    components: tuple[str, ...] = ("linear", "angular")

    def __init__(self, name: str, frame: str, kp: float | list[float] = 100.0,
                 kd: float | list[float] | None = None, mask: list[bool] | None = None,
                 task_frame: str = "world", level: int = 1, weight: float | None = None,
                 ki: float | list[float] = 0.0,
                 integral_limit: float | list[float] = 10.0,
                 characteristic_length: float = CHARACTERISTIC_LENGTH,
                 coordinates: str = "cartesian", origin: str | list[float] | None = None,
                 axis: list[float] | None = None,
                 zero_angle_direction: list[float] | None = None,
                 singular_distance: float | None = None, representation: str = "log_map",
                 singular_sine: float | None = None) -> None:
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
        self._set_representation(coordinates, origin, axis, zero_angle_direction,
                                 singular_distance, representation, singular_sine)
        self._rows = int(self.mask.sum())
        self._rows6 = np.concatenate([
            np.arange(3) if c == "linear" else np.arange(3, 6) for c in self.components
        ])

    def _set_representation(self, coordinates: str, origin: str | list[float] | None,
                            axis: list[float] | None, zero_angle_direction: list[float] | None,
                            singular_distance: float | None, representation: str,
                            singular_sine: float | None) -> None:
        name = self.name
        if coordinates not in COORDINATES:
            raise ValueError(f"{name}.coordinates: one of {', '.join(COORDINATES)}, got "
                             f"{coordinates!r}")
        if representation not in REPRESENTATIONS:
            raise ValueError(f"{name}.representation: one of {', '.join(REPRESENTATIONS)}, "
                             f"got {representation!r}")
        if coordinates != "cartesian" and "linear" not in self.components:
            raise ValueError(f"{name}.coordinates: the task controls no position")
        if representation != "log_map" and "angular" not in self.components:
            raise ValueError(f"{name}.representation: the task controls no orientation")
        self.coordinates, self.representation = coordinates, representation
        frame_keys = {"origin": origin, "axis": axis,
                      "zero_angle_direction": zero_angle_direction,
                      "singular_distance": singular_distance}
        if coordinates == "cartesian":
            given = [k for k, v in frame_keys.items() if v is not None]
            if given:
                raise ValueError(f"{name}.{given[0]}: a coordinate frame needs coordinates: "
                                 "cylindrical or spherical")
        if singular_sine is not None and representation != "euler_zxz":
            raise ValueError(f"{name}.singular_sine: the damping of Euler angles' gimbal lock "
                             "needs representation: euler_zxz")
        singular_distance = 0.01 if singular_distance is None else singular_distance
        singular_sine = 0.05 if singular_sine is None else singular_sine
        if self.represented and self.task_frame != "world":
            raise ValueError(f"{name}.task_frame: a representation's axes are its own "
                             f"(coordinates {coordinates}, representation {representation}); "
                             "give task_frame: world")
        for key, value, top in (("singular_distance", singular_distance, math.inf),
                                ("singular_sine", singular_sine, 1.0)):
            if not (math.isfinite(value) and 0.0 < value < top):
                raise ValueError(f"{name}.{key}: a number > 0{' and < 1' if top == 1 else ''}, "
                                 f"got {value!r}")
        self.singular_distance, self.singular_sine = float(singular_distance), float(
            singular_sine)
        if origin == "world":  # the world's origin
            origin = None
        self.origin = origin if isinstance(origin, str) else (
            np.zeros(3) if origin is None else _vector3(origin, f"{name}.origin"))
        z = np.array([0.0, 0.0, 1.0]) if axis is None else _unit(axis, f"{name}.axis")
        if zero_angle_direction is None:
            zero_angle_direction = [0.0, 1.0, 0.0] if abs(z[0]) > 0.9 else [1.0, 0, 0]
        zero = _vector3(zero_angle_direction, f"{name}.zero_angle_direction")
        zero = zero - z * (zero @ z)
        if np.linalg.norm(zero) < 1e-6:
            raise ValueError(f"{name}.zero_angle_direction: along the axis; give a direction "
                             "normal to it")
        x = zero / np.linalg.norm(zero)
        #: R_c (world ← coordinate frame): columns θ = 0, θ = 90°, the axis
        self.coordinate_axes = np.column_stack([x, np.cross(z, x), z])
        #: o [m, world], resolved at `initialize` (a frame's position then)
        self.coordinate_origin = None if isinstance(origin, str) else self.origin

    @property
    def represented(self) -> bool:
        """Whether the task uses coordinates or a representation other than the defaults."""
        return self.coordinates != "cartesian" or self.representation != "log_map"

    def resolve_coordinate_frame(self, model: RobotModel) -> None:
        """The origin o at the model's state (a frame's position; a point is kept)."""
        if isinstance(self.origin, str):
            self.coordinate_origin = model.frame_position(self.origin).copy()

    def position_coordinates(self, p: np.ndarray) -> np.ndarray:
        """x of the world point p [m] in the task's coordinates (p itself in cartesian)."""
        if self.coordinates == "cartesian":
            return np.asarray(p, float).copy()
        return self._position_terms(p, np.zeros(3), np.zeros((3, 1)), np.zeros(3), np.zeros(3))[0]

    def angles(self, R: np.ndarray) -> np.ndarray:
        """(ψ, θ, φ) [rad] of R (euler_zxz)."""
        zero = np.zeros(3)
        return self._euler_terms(R, zero, np.zeros((3, 1)), zero, zero, zero)[0]

    def _position_terms(self, p, v, J, drift, x_desired):
        """(x, ẋ, E R_cᵀ J, E R_cᵀ J̇v + D, x_d − x, σ), from the kernel's representation.hpp."""
        return _kernel().position_coordinates(
            COORDINATES.index(self.coordinates), self.coordinate_origin, self.coordinate_axes,
            self.singular_distance, p, v, J, drift, x_desired)

    def _euler_terms(self, R, w, J, drift, x_desired, xdot_desired):
        """(x, ẋ, E J, E J̇v − E Ḃ ẋ, e, ė) of Z-X-Z Euler angles (representation.hpp; e = x_d − x
        and ė = ẋ_d − ẋ blended at gimbal lock)."""
        return _kernel().euler_zxz_terms(self.singular_sine, R, w, J, drift, x_desired,
                                         xdot_desired)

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
        if isinstance(self.origin, str):
            model.frame_id(self.origin)
        model.update(q0, np.zeros(model.nv))
        self.resolve_coordinate_frame(model)
        if self.reference.position is None and "linear" in self.components:
            self.reference.position = SetPoint(
                self.position_coordinates(model.frame_position(self.frame)))
        if "angular" in self.components:
            R0 = model.frame_rotation(self.frame).copy()
            if self.representation == "euler_zxz":
                if self.reference.angles is None:
                    self.reference.angles = SetPoint(self.angles(R0))
            elif self.reference.orientation is None:
                self.reference.orientation = FixedOrientation(R0)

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
            if self.coordinates != "cartesian" and isinstance(reference.position, Circle):
                raise ValueError(f"task {self.name!r}: a circle is a Cartesian reference; in "
                                 f"{self.coordinates} coordinates a circle about the axis is "
                                 "θ moving alone: give waypoints, min_jerk or a sinusoid of θ")
            self.reference.position = reference.position
        euler = self.representation == "euler_zxz"
        if reference.orientation is not None:
            if "angular" not in self.components:
                raise TypeError(f"task {self.name!r} controls no orientation")
            if euler:
                raise ValueError(f"task {self.name!r}: its orientation is in Euler angles; "
                                 "give an angle trajectory (PoseReference.angles)")
            self.reference.orientation = reference.orientation
        if reference.angles is not None:
            if not euler:
                raise ValueError(f"task {self.name!r}: an angle reference needs "
                                 "representation: euler_zxz")
            if reference.angles.dim != 3:
                raise ValueError(f"task {self.name!r}: an angle reference has 3 components")
            self.reference.angles = reference.angles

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

        e = (p_d − p; log(R_d Rᵀ)), ė = (v_d − v; ω_d − ω), ẍ_d = (a_d; α_d); in a
        representation's coordinates e = x_d − x, ė = ẋ_d − ẋ (`terms`).
        """
        return self.terms(model, t)[:3]

    def terms(self, model: RobotModel, t: float) -> tuple[np.ndarray, ...]:
        """(e, ė, ẍ_d, J, J̇ v, σ) stacked over the components, in world axes or the
        representation's coordinates (J and J̇ v then E J and E J̇ v + Ė J v; σ the scale of
        the feedback, 1 but near a representation's singularity)."""
        velocity = model.frame_velocity(self.frame)
        J6, drift6 = model.frame_jacobian(self.frame), model.frame_drift(self.frame)
        err, derr, ff, rows, drift, sigma = [], [], [], [], [], []
        for c in self.components:
            if c == "linear":
                ref = self.reference.position.sample(t)
                p, J, a0 = model.frame_position(self.frame), J6[:3], drift6[:3]
                if self.coordinates == "cartesian":
                    e, xdot, scale = ref.value - p, velocity[:3], np.ones(3)
                else:
                    _, xdot, J, a0, e, scale = self._position_terms(p, velocity[:3], J, a0,
                                                                    ref.value)
                err.append(e)
                derr.append(ref.velocity - xdot)
                ff.append(ref.acceleration)
            else:
                R, J, a0 = model.frame_rotation(self.frame), J6[3:], drift6[3:]
                if self.representation == "euler_zxz":
                    ref = self.reference.angles.sample(t)
                    _, _, J, a0, e, de = self._euler_terms(R, velocity[3:], J, a0, ref.value,
                                                           ref.velocity)
                    scale = np.ones(3)  # blended in the errors themselves
                    derr.append(de)
                    ff.append(ref.acceleration)
                else:
                    scale = np.ones(3)
                    ref = self.reference.orientation.sample(t)
                    e = pin.log3(ref.rotation @ R.T) if self.representation == "log_map" \
                        else _kernel().rotation_error(REPRESENTATIONS.index(self.representation),
                                                      ref.rotation, R)
                    derr.append(ref.omega - velocity[3:])
                    ff.append(ref.alpha)
                err.append(e)
            rows.append(J)
            drift.append(a0)
            sigma.append(scale)
        return (np.concatenate(err), np.concatenate(derr), np.concatenate(ff), np.vstack(rows),
                np.concatenate(drift), np.concatenate(sigma))

    def compute(self, ctx: TaskContext) -> LinearTerm:
        """A = Σ R_tᵀ J (on the v̇ columns), b = Σ (R_tᵀ (ẍ* − J̇ v) + ν); advances ν (``ki``)."""
        model, layout = ctx.model, ctx.layout
        err, derr, ff, J, drift, sigma = self.terms(model, ctx.t)
        if self.task_frame == "world":
            b = ff + sigma * (self.kd * derr + self.kp * err) - drift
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

    def reference_pose(self, t: float) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(p_d [m, world], R_d) at time t, from the reference in the task's coordinates
        (None for a component the task does not control or has no reference for yet)."""
        ref = self.reference
        p_d = R_d = None
        if ref.position is not None:
            x_d = ref.position.sample(t).value
            p_d = x_d.copy() if self.coordinates == "cartesian" else (
                self.coordinate_origin + self.coordinate_axes @ representations.get_representation(
                    self.coordinates).to_position(x_d))
        if ref.angles is not None:
            R_d = representations.euler_zxz_to_rotation(ref.angles.sample(t).value)
        elif ref.orientation is not None:
            R_d = ref.orientation.sample(t).rotation.copy()
        return p_d, R_d

    def tracking_errors(self, model: RobotModel, t: float) -> dict[str, float]:
        """Error norms over the selected axes at the model's state: position [m], orientation [rad].

        In cylindrical coordinates the position's are ``radius`` |Δρ|, ``arc`` |ρ_d Δθ| and
        ``height`` |Δz| [m]; in spherical ``radius``, ``azimuth_arc`` |ρ_d sin φ_d Δθ| and
        ``polar_arc`` |ρ_d Δφ| [m] (each over the mask). In Euler angles ``orientation`` is the
        angle of R_d Rᵀ (R_d from the angles) and ``angles`` the norm of Δ(ψ, θ, φ) [rad].
        The model must be updated at the state to judge (e.g. the plant's true state).
        """
        R_t = self.task_rotation(model)
        out = {}
        for i, c in enumerate(self.components):
            sel = self.mask[3 * i:3 * i + 3]
            if c == "linear":
                x_d = self.reference.position.sample(t).value
                p = model.frame_position(self.frame)
                if self.coordinates == "cartesian":
                    out["position"] = float(np.linalg.norm((R_t.T @ (x_d - p))[sel]))
                    continue
                e = self._position_terms(p, np.zeros(3), np.zeros((3, 1)), np.zeros(3), x_d)[4]
                if self.coordinates == "cylindrical":
                    parts = {"radius": e[0], "arc": x_d[0] * e[1], "height": e[2]}
                else:
                    parts = {"radius": e[0], "azimuth_arc": x_d[0] * math.sin(x_d[2]) * e[1],
                             "polar_arc": x_d[0] * e[2]}
                out.update({k: abs(float(v)) for (k, v), on in zip(parts.items(), sel,
                                                                   strict=True) if on})
            elif self.representation == "euler_zxz":
                x_d = self.reference.angles.sample(t).value
                R = model.frame_rotation(self.frame)
                x = self.angles(R)
                e = np.angle(np.exp(1j * (x_d - x)))  # Δ(ψ, θ, φ) wrapped to (−π, π]
                out["angles"] = float(np.linalg.norm(e[sel]))
                out["orientation"] = float(np.linalg.norm(
                    pin.log3(representations.euler_zxz_to_rotation(x_d) @ R.T)))
            else:
                R_d = self.reference.orientation.sample(t).rotation
                e = pin.log3(R_d @ model.frame_rotation(self.frame).T)
                out["orientation"] = float(np.linalg.norm((R_t.T @ e)[sel]))
        return out


def _kernel():
    """The core's extension, checked once (`kernel_module` digests the sources)."""
    global _KERNEL
    if _KERNEL is None:
        from wbc.compiled import kernel_module

        _KERNEL = kernel_module()
    return _KERNEL


_KERNEL = None


def _vector3(value: list[float], key: str) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{key}: 3 finite numbers, got {value!r}")
    return v


def _unit(value: list[float], key: str) -> np.ndarray:
    v = _vector3(value, key)
    norm = np.linalg.norm(v)
    if norm < 1e-9:
        raise ValueError(f"{key}: a non-zero direction, got {value!r}")
    return v / norm
