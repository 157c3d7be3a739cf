"""Unified motion/force control of one frame (Khatib 1987): a ``force`` task.

One task owns the six axes of a frame in a *task frame* (rotation R_t: ``world``, ``local`` or a
frame of the model). Each axis is, at every step, either motion-controlled or force-controlled:

- **motion axes** track the task's pose reference exactly like a ``frame_pose`` task
  (ẍ* = ẍ_d + K_d (ẋ_d − ẋ) + K_p e, see `wbc.tasks.frame`);
- **force axes** (selection Ω_f, the ``force_axes`` booleans: fx fy fz mx my mz in task-frame
  axes) apply a commanded wrench

      F_cmd = F_d + K_P (F_d − F_m) + I − D ẋ_t,     İ = K_I (F_d − F_m),  |I| ≤ I_max,

  with F_m the measured wrench the robot applies to its environment (wrist F/T sensor), ẋ_t the
  frame's twist in task-frame axes (active damping D [N·s/m, N·m·s/rad]) and a clamped
  integrator (anti-windup: the integral is held inside ±``integral_limit`` and does not integrate
  further while the output F_cmd is saturated at ±``force_limit``).

The commanded wrench enters the dynamics, not a cost: `generalized_force` returns
τ_F = Jᵀ blkdiag(R_t, R_t) Ω_f F_cmd (J: the world-aligned frame Jacobian, wrench about the frame
origin), which the controller adds to the bias so that τ = S (M v̇ + h + τ_F − J_cᵀ f) in the QP
formulations (torque limits see it) and τ += τ_F in analytic OSC. Along the force axes the task
asks for zero free-space acceleration, Ω_f R_tᵀ (J v̇ + J̇ v) = 0: the torques then cancel the
arm's own inertial/Coriolis coupling along those axes (Khatib's Λ, μ compensation) and lower
priorities cannot push along them, so that the net wrench on the environment is F_cmd; in free
space the wrench accelerates the frame along the force axes (Λ ẍ = F_cmd), towards the surface.

**Design (why one task, not a force task plus a frame task).** The force-controlled axes must
be removed from the motion task of the same frame, and with contact-aware switching the split
changes at run time. Keeping both halves in one task makes the complementary selection
Ω_m = I − Ω_f structural: there is no second task to find, mask and keep in sync. A motion-only
subset is chosen with ``motion_axes`` (default all six); an axis listed in ``force_axes`` is
motion-controlled whenever it is not in force mode.

**Contact-aware transitions** (``contact_threshold`` F_c [N or N·m] given): every force axis starts
in motion control (approach). It switches to force control at the first step where the measured
force along it, signed like the desired force, reaches F_c; the desired force is then ramped from
the measured value to the reference with a minimum-jerk profile over ``ramp_time`` and the
integral starts from 0. It switches back to motion control when the reference's magnitude falls
below ``release_threshold`` (default F_c / 2) after the ramp, i.e. when the reference releases
the contact. Without a threshold the force axes are force-controlled from the start.

**Contact-wrench compensation** (``motion_compensation`` c ∈ [0, 1]): the measured wrench on
the *motion* axes (friction while sliding, its moment about the frame) is added to the command,
c Ω_m F_m, so that the motion axes see (1 − c) of the contact's disturbance. Acceleration-level
gains on a light wrist (Λ of the tool rotation ~ 1e-3 kg·m²) give little torque stiffness, so
without it friction rolls the tool sphere instead of letting it slide.

**Measured wrench.** The MuJoCo force/torque sensors (``force_sensor``, ``torque_sensor``) on
site s report (f_s, m_s), the wrench the link before the sensor exerts on the tool beyond it, in
site axes, torque about the site. With a tool of mass m_tool and centre of mass r (site axes)
in static balance, the wrench the robot applies to its environment, about the site, world axes:

    f = R_s f_s + m_tool g,      m = R_s m_s + (R_s r) × (m_tool g)     (g = (0, 0, −9.81) m/s²),

and about the task frame's origin p: m_p = m + (p_s − p) × f. Without sensors (``feedback`` off)
F_m is not used: F_cmd = F_d − D ẋ_t (open-loop force control, e.g. τ = Jᵀ F alone).

**Observer feedback** (``feedback: observer``, no F/T sensor needed): F_m comes from the joint
torque sensors (``joint_torque_sensors``, default every ``jointactuatorfrc`` sensor) through the
generalised-momentum observer of `wbc.estimation.MomentumObserver` run on the controller's
model: r ≈ τ_ext with a first-order lag 1/K_O (``observer_gain`` K_O [1/s]), the environment's
wrench on the frame F_ext = (J Jᵀ + λ² I)⁻¹ J r (world axes, about the frame origin, λ = 1e-3),
and F_m = −F_ext. The model carries the tool's mass, so there is no weight term; whatever the
model does not carry (payload, friction) is read as an external force.

**Reference.** A 6-D trajectory (`wbc.references`, e.g. ``setpoint``, ``waypoints`` for steps
and ramps) of the desired wrench (f; m) [N; N·m] in task-frame axes, set from YAML with
``wrench: {type: …}``, and/or a pose reference as for ``frame_pose`` (``type``/``orientation``)
for the motion axes. Only the components on ``force_axes`` are used.
"""

from __future__ import annotations

import numpy as np

from wbc.estimation import MomentumObserver, wrench_from_joint_torque
from wbc.model import RobotModel
from wbc.references import SetPoint, Trajectory, min_jerk
from wbc.tasks.base import LinearTerm, TaskContext, as_gain, register_task
from wbc.tasks.frame import FrameTask, PoseReference

GRAVITY = np.array([0.0, 0.0, -9.81])


class WrenchReference:
    """A pose reference and/or a desired-wrench trajectory (6-D, task-frame axes)."""

    def __init__(self, pose: PoseReference | None = None, wrench: Trajectory | None = None):
        self.pose = pose
        self.wrench = wrench


@register_task("force")
class ForceTask(FrameTask):
    """Hybrid motion/force control of ``frame`` (see the module docstring for the law)."""

    components = ("linear", "angular")

    def __init__(self, name: str, frame: str, force_axes: list[bool] | None,
                 task_frame: str = "world", motion_axes: list[bool] | None = None,
                 kp: float | list[float] = 100.0, kd: float | list[float] | None = None,
                 force_kp: float | list[float] = 0.0, force_ki: float | list[float] = 0.0,
                 force_damping: float | list[float] = 0.0,
                 integral_limit: float | list[float] = 20.0,
                 force_limit: float | list[float] = 200.0,
                 force_sensor: str | None = None, torque_sensor: str | None = None,
                 tool_mass: float = 0.0, tool_com: list[float] | None = None,
                 contact_threshold: float | None = None, release_threshold: float | None = None,
                 ramp_time: float = 0.5, motion_compensation: float = 0.0,
                 feedback: str = "ft_sensor", joint_torque_sensors: list[str] | None = None,
                 observer_gain: float = 200.0,
                 level: int = 1, weight: float | None = None) -> None:
        # (annotated "| None" only so that config.py reads it as a list; it is required)
        if force_axes is None or len(force_axes) != 6:
            raise ValueError(f"{name}.force_axes: expected 6 booleans (fx fy fz mx my mz), "
                             f"got {force_axes!r}")
        motion = [True] * 6 if motion_axes is None else list(motion_axes)
        if len(motion) != 6:
            raise ValueError(f"{name}.motion_axes: expected 6 booleans, got {len(motion)}")
        # FrameTask wants a non-empty mask; the live mask is recomputed every step
        super().__init__(name, frame, kp=kp, kd=kd, mask=[True] * 6, task_frame=task_frame,
                         level=level, weight=weight)
        self.force_axes = np.array(force_axes, dtype=bool)
        if not self.force_axes.any():
            raise ValueError(f"{name}.force_axes: selects no axis")
        self.motion_axes = np.array(motion, dtype=bool)
        self.force_kp = as_gain(force_kp, 6, f"{name}.force_kp")
        self.force_ki = as_gain(force_ki, 6, f"{name}.force_ki")
        self.force_damping = as_gain(force_damping, 6, f"{name}.force_damping")
        self.integral_limit = as_gain(integral_limit, 6, f"{name}.integral_limit")
        self.force_limit = as_gain(force_limit, 6, f"{name}.force_limit")
        if feedback not in ("ft_sensor", "observer"):
            raise ValueError(f"{name}.feedback: expected ft_sensor or observer, got {feedback!r}")
        self.feedback = feedback
        if feedback == "observer" and (force_sensor or torque_sensor):
            raise ValueError(f"{name}: feedback: observer reads the joint torque sensors; drop "
                             "force_sensor/torque_sensor (or use feedback: ft_sensor)")
        if not observer_gain > 0:
            raise ValueError(f"{name}.observer_gain: must be > 0")
        self.observer_gain = float(observer_gain)
        self.joint_torque_sensors = list(joint_torque_sensors) if joint_torque_sensors else None
        has_feedback = force_sensor is not None or feedback == "observer"
        if not has_feedback and (np.any(self.force_kp) or np.any(self.force_ki)
                                 or contact_threshold is not None):
            raise ValueError(f"{name}: force feedback (force_kp, force_ki, contact_threshold) "
                             "needs a force_sensor (or feedback: observer)")
        self.force_sensor = force_sensor
        self.torque_sensor = torque_sensor
        self.sensors = tuple(s for s in (force_sensor, torque_sensor) if s)
        if feedback == "observer" and self.joint_torque_sensors:
            self.sensors = tuple(self.joint_torque_sensors)
        self._observer = None
        if tool_mass < 0:
            raise ValueError(f"{name}.tool_mass: must be >= 0")
        self.tool_mass = float(tool_mass)
        self.tool_com = np.zeros(3) if tool_com is None else np.asarray(tool_com, float)
        if self.tool_com.shape != (3,):
            raise ValueError(f"{name}.tool_com: expected 3 numbers")
        if contact_threshold is not None and contact_threshold <= 0:
            raise ValueError(f"{name}.contact_threshold: must be > 0")
        self.contact_threshold = contact_threshold
        self.release_threshold = (release_threshold if release_threshold is not None else
                                  (0.5 * contact_threshold if contact_threshold else 0.0))
        if ramp_time < 0:
            raise ValueError(f"{name}.ramp_time: must be >= 0")
        self.ramp_time = float(ramp_time)
        if not 0.0 <= motion_compensation <= 1.0:
            raise ValueError(f"{name}.motion_compensation: must be in [0, 1]")
        if motion_compensation and not has_feedback:
            raise ValueError(f"{name}: motion_compensation needs a force_sensor (or feedback: "
                             "observer)")
        self.motion_compensation = float(motion_compensation)
        self.wrench_reference: Trajectory = SetPoint(np.zeros(6))
        self._sensor_site: str | None = None
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial mode (approach, or force control without a threshold)."""
        switching = self.contact_threshold is not None
        self.in_force = self.force_axes.copy() if not switching else np.zeros(6, bool)
        self.integral = np.zeros(6)
        self.switch_time = np.full(6, -np.inf if not switching else np.nan)
        self.switch_force = np.zeros(6)
        self.switch_log: list[tuple[float, int, str]] = []
        #: last step's values, task-frame axes (for logging and metrics)
        self.desired = np.zeros(6)
        self.commanded = np.zeros(6)
        self.measured = np.full(6, np.nan)
        if self._observer is not None:
            self._observer.reset()
        self._update_mask()

    def _update_mask(self) -> None:
        self.mask = self.motion_axes & ~self.in_force

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        super().initialize(model, q0)
        for s in self.sensors:
            if s not in model.sensors:
                raise ValueError(f"task {self.name!r}: the robot has no sensor {s!r}; it has "
                                 f"{', '.join(model.sensors) or 'none'}")
        if self.force_sensor is not None:
            site = model.sensors[self.force_sensor].site
            if site is None or not model.has_frame(site):
                raise ValueError(f"task {self.name!r}: sensor {self.force_sensor!r} is not on "
                                 "a site of the model")
            self._sensor_site = site
        if self.feedback == "observer":
            if self.joint_torque_sensors is None:
                self.joint_torque_sensors = model.joint_torque_sensors
            names = self.joint_torque_sensors
            if len(names) != model.na or any(n not in model.sensors for n in names):
                raise ValueError(f"task {self.name!r}: feedback: observer needs one joint torque "
                                 f"sensor per actuator ({model.na}); got {names}")
            self.sensors = tuple(names)
            self._observer = MomentumObserver(model, self.observer_gain)
        self.reset()

    def set_reference(self, reference) -> None:
        """A `WrenchReference`, a 6-D wrench `Trajectory`, or a pose reference (frame_pose)."""
        if isinstance(reference, WrenchReference):
            if reference.pose is not None:
                super().set_reference(reference.pose)
            if reference.wrench is not None:
                self.set_wrench(reference.wrench)
            return
        if isinstance(reference, Trajectory) and reference.dim == 6:
            self.set_wrench(reference)
            return
        super().set_reference(reference)

    def set_wrench(self, trajectory: Trajectory) -> None:
        if trajectory.dim != 6:
            raise ValueError(f"task {self.name!r}: a wrench reference has 6 components "
                             "(fx fy fz mx my mz)")
        self.wrench_reference = trajectory

    def reference_initial(self, model: RobotModel, q0: np.ndarray) -> np.ndarray:
        """The value 'initial' stands for in a wrench reference: no wrench."""
        return np.zeros(6)

    # ------------------------------------------------------------------ measurement
    def measured_wrench(self, model: RobotModel, sensors: dict[str, np.ndarray],
                        dt: float | None = None) -> np.ndarray:
        """F_m = (f; m): the wrench the robot applies to its environment, about the frame
        origin, task-frame axes [N; N·m] (see the module docstring). NaN without a sensor.

        With ``feedback: observer`` this advances the observer by one control period ``dt``
        (the joint torque readings are the torques applied over the period that just ended):
        call it once per step."""
        if self.force_sensor is None and self._observer is None:
            return np.full(6, np.nan)
        self.require_readings(sensors)
        if self._observer is not None:
            return self._observer_wrench(model, sensors, dt)
        R_s = model.frame_rotation(self._sensor_site)
        p_s = model.frame_position(self._sensor_site)
        weight = self.tool_mass * GRAVITY
        f = R_s @ np.asarray(sensors[self.force_sensor], float) + weight
        if self.torque_sensor is not None:
            m = R_s @ np.asarray(sensors[self.torque_sensor], float) + np.cross(
                R_s @ self.tool_com, weight)
        else:
            m = np.zeros(3)
        m = m + np.cross(p_s - model.frame_position(self.frame), f)
        R_t = self.task_rotation(model)
        return np.concatenate([R_t.T @ f, R_t.T @ m])

    def require_readings(self, sensors: dict[str, np.ndarray]) -> None:
        """KeyError naming the readings of the task's ``sensors`` missing from ``sensors``."""
        missing = [s for s in self.sensors if s not in sensors]
        if missing:
            raise KeyError(f"task {self.name!r} needs sensor reading(s) {missing}; pass them "
                           "to Controller.step(t, q, v, sensors)")

    def _observer_wrench(self, model: RobotModel, sensors: dict[str, np.ndarray],
                         dt: float | None) -> np.ndarray:
        """F_m = −(J Jᵀ + λ² I)⁻¹ J r from the momentum observer's r ≈ τ_ext (task axes)."""
        if dt is None:
            raise ValueError(f"task {self.name!r}: the observer needs the control period dt")
        tau = np.zeros(model.nv)
        tau[model.actuated] = [float(np.asarray(sensors[n]).ravel()[0])
                               for n in self.joint_torque_sensors]
        r = self._observer.update(model.q, model.v, tau, dt)
        W = -wrench_from_joint_torque(model.frame_jacobian(self.frame), r)
        R_t = self.task_rotation(model)
        return np.concatenate([R_t.T @ W[:3], R_t.T @ W[3:]])

    # ------------------------------------------------------------------ the law
    def _switch(self, t: float, measured: np.ndarray, reference: np.ndarray) -> None:
        if self.contact_threshold is None:
            return
        for i in np.flatnonzero(self.force_axes):
            if not self.in_force[i]:
                sign = np.sign(reference[i]) if reference[i] != 0.0 else 0.0
                value = measured[i] * sign if sign else abs(measured[i])
                if np.isfinite(value) and value >= self.contact_threshold:
                    self.in_force[i] = True
                    self.switch_time[i] = t
                    self.switch_force[i] = measured[i]
                    self.integral[i] = 0.0
                    self.switch_log.append((t, int(i), "force"))
            elif (t - self.switch_time[i] >= self.ramp_time
                  and abs(reference[i]) < self.release_threshold):
                self.in_force[i] = False
                self.integral[i] = 0.0
                self.switch_log.append((t, int(i), "motion"))
        self._update_mask()

    def desired_wrench(self, t: float, reference: np.ndarray) -> np.ndarray:
        """F_d: the reference, ramped (minimum jerk) from the force measured at the switch."""
        out = reference.copy()
        for i in np.flatnonzero(self.in_force):
            if np.isfinite(self.switch_time[i]) and self.ramp_time > 0:
                s = min_jerk(t, self.switch_time[i], self.ramp_time)[0]
                out[i] = self.switch_force[i] + s * (reference[i] - self.switch_force[i])
        return out

    def generalized_force(self, ctx: TaskContext) -> np.ndarray | None:
        """τ_F = Jᵀ blkdiag(R_t, R_t) Ω_f F_cmd; also advances the PI and the mode switches."""
        model, t = ctx.model, ctx.t
        reference = self.wrench_reference.sample(t).value
        measured = self.measured_wrench(model, ctx.sensors, ctx.dt)
        self._switch(t, measured, reference)
        self.measured = measured
        sel = self.in_force
        F_d = self.desired_wrench(t, reference)
        R_t = self.task_rotation(model)
        twist = model.frame_velocity(self.frame)
        twist_t = np.concatenate([R_t.T @ twist[:3], R_t.T @ twist[3:]])
        command = F_d - self.force_damping * twist_t
        if self.force_sensor is not None or self._observer is not None:
            error = np.where(np.isfinite(measured), F_d - measured, 0.0)
            command = command + self.force_kp * error + self.integral
            # conditional integration (anti-windup): not while the output is saturated in the
            # direction the error pushes it, and within ±integral_limit
            saturated = (np.abs(command) >= self.force_limit) & (np.sign(command) ==
                                                                np.sign(error))
            grow = sel & ~saturated
            self.integral[grow] += self.force_ki[grow] * error[grow] * ctx.dt
            self.integral = np.clip(self.integral, -self.integral_limit, self.integral_limit)
            self.integral[~sel] = 0.0
        command = np.clip(command, -self.force_limit, self.force_limit)
        command[~sel] = 0.0
        self.desired = np.where(sel, F_d, np.nan)
        self.commanded = command.copy()
        if self.motion_compensation > 0.0:
            # contact-wrench compensation on the motion axes: the environment's wrench −F_m on
            # them (e.g. sliding friction) is cancelled by adding c F_m to the robot's wrench
            comp = self.mask & np.isfinite(measured)
            command[comp] += self.motion_compensation * measured[comp]
        if not np.any(command != 0.0) and not sel.any():
            return None
        wrench_world = np.concatenate([R_t @ command[:3], R_t @ command[3:]])
        return model.frame_jacobian(self.frame).T @ wrench_world

    def angular_rows(self) -> None:
        """None: the rows change with the contact state (Ω_m), so the task keeps the
        formulation's metric as it is (no `characteristic_length`)."""
        return None

    def compute(self, ctx: TaskContext) -> LinearTerm:
        """Motion rows on Ω_m (frame_pose law) and zero-acceleration rows on the force axes."""
        model, layout = ctx.model, ctx.layout
        J = model.frame_jacobian(self.frame)
        drift = model.frame_drift(self.frame)
        err, derr, ff = self.reference_errors(model, ctx.t)
        rot = np.kron(np.eye(2), self.task_rotation(model).T)
        acc_star = rot @ ff + self.kd * (rot @ derr) + self.kp * (rot @ err)
        acc_star = np.where(self.in_force, 0.0, acc_star)
        rows = self.mask | self.in_force
        A = layout.zeros(int(rows.sum()))
        A[:, layout.dv] = (rot @ J)[rows]
        b = (acc_star - rot @ drift)[rows]
        return LinearTerm.eq(A, b)

    def tracking_errors(self, model: RobotModel, t: float) -> dict[str, float]:
        """Pose error over the axes currently motion-controlled (see `FrameTask`)."""
        if not self.mask.any():
            return {}
        out = super().tracking_errors(model, t)
        if not self.mask[:3].any():
            out.pop("position", None)
        if not self.mask[3:].any():
            out.pop("orientation", None)
        return out
