"""Shared machinery of the frame motion tasks (pose, position, orientation).

A frame task drives the 6-D acceleration of a frame (origin acceleration a, angular
acceleration α, world axes) towards

    ẍ* = ẍ_d + K_d (ẋ_d − ẋ) + K_p e,     e = (p_d − p ; log(R_d Rᵀ)),

where log is the SO(3) logarithm (a rotation vector in world axes). The rows it keeps are
chosen by an axis mask expressed in a *task frame* with rotation R_t: ``"world"`` (R_t = I),
``"local"`` (the frame's own axes, R_t = R) or the name of another frame of the model. The
term is the equality

    Σ R_tᵀ (J v̇ + J̇ v) = Σ R_tᵀ ẍ*        (Σ: the selected rows; gains in task-frame axes),

with J the world-aligned frame Jacobian. Gains K_p [1/s²], K_d [1/s] are scalars or per axis.
"""

from __future__ import annotations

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
                 task_frame: str = "world", level: int = 1, weight: float | None = None) -> None:
        super().__init__(name, level, weight)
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
        self.reference = PoseReference()
        self._rows = int(self.mask.sum())
        self._rows6 = np.concatenate([
            np.arange(3) if c == "linear" else np.arange(3, 6) for c in self.components
        ])

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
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
        model, layout = ctx.model, ctx.layout
        J = model.frame_jacobian(self.frame)[self._rows6]
        drift = model.frame_drift(self.frame)[self._rows6]
        err, derr, ff = self.reference_errors(model, ctx.t)
        b = ff + self.kd * derr + self.kp * err - drift if self.task_frame == "world" else None
        if b is None:
            # rotate every 3-block into task-frame axes, where gains and mask are defined
            Rt_T = self.task_rotation(model).T
            k = len(self.components)
            J = (Rt_T @ J.reshape(k, 3, -1)).reshape(3 * k, -1)
            def rotate(x: np.ndarray) -> np.ndarray:
                return (Rt_T @ x.reshape(k, 3).T).T.ravel()

            b = rotate(ff) + self.kd * rotate(derr) + self.kp * rotate(err) - rotate(drift)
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
