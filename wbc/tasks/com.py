"""Centre of mass: the CoM acceleration follows a reference on the selected world axes."""

from __future__ import annotations

import numpy as np

from wbc.model import RobotModel
from wbc.references import SetPoint, Trajectory
from wbc.tasks.base import LinearTerm, Task, TaskContext, as_gain, critical_damping, register_task


@register_task("com")
class CoMTask(Task):
    """Σ (J_c v̇ + J̇_c v) = Σ (c̈_d + K_d (ċ_d − ċ) + K_p (c_d − c)), world axes, Σ = mask.

    J_c is Pinocchio's CoM Jacobian (3 × n_v); without a reference the task holds the initial
    CoM.
    """

    def __init__(self, name: str, kp: float | list[float] = 100.0,
                 kd: float | list[float] | None = None, mask: list[bool] | None = None,
                 level: int = 1, weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        self.kp = as_gain(kp, 3, f"{name}.kp")
        self.kd = critical_damping(self.kp) if kd is None else as_gain(kd, 3, f"{name}.kd")
        self.mask = np.array([True] * 3 if mask is None else mask, dtype=bool)
        if self.mask.shape != (3,) or not self.mask.any():
            raise ValueError(f"{name}.mask: expected 3 booleans selecting at least one axis")
        self.reference: Trajectory | None = None

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        if self.reference is None:
            model.update(q0, np.zeros(model.nv))
            self.reference = SetPoint(model.com.copy())

    def set_reference(self, reference: Trajectory) -> None:
        if reference.dim != 3:
            raise ValueError(f"task {self.name!r}: a CoM reference has 3 components")
        self.reference = reference

    def desired_acceleration(self, model: RobotModel, t: float, dt: float) -> np.ndarray:
        """c̈* = c̈_d + K_d (ċ_d − ċ) + K_p (c_d − c) [m/s²], world x, y, z, at the model's state
        (a subclass chooses it otherwise: `wbc.tasks.capture_point`)."""
        ref = self.reference.sample(t)
        return (ref.acceleration + self.kd * (ref.velocity - model.com_velocity)
                + self.kp * (ref.value - model.com))

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model, layout = ctx.model, ctx.layout
        acc = self.desired_acceleration(model, ctx.t, ctx.dt)
        A = layout.zeros(int(self.mask.sum()))
        A[:, layout.dv] = model.com_jacobian[self.mask]
        return LinearTerm.eq(A, (acc - model.com_drift)[self.mask])

    def tracking_errors(self, model: RobotModel, t: float) -> dict[str, float]:
        """‖c_d − c‖ over the selected axes at the model's state [m]."""
        e = self.reference.sample(t).value - model.com
        return {"position": float(np.linalg.norm(e[self.mask]))}
