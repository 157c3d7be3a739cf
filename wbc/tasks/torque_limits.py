"""Actuator torque limits, as an inequality on the QP variables."""

from __future__ import annotations

from wbc.tasks.base import LinearTerm, Task, TaskContext, register_task


@register_task("torque_limits")
class TorqueLimitsTask(Task):
    """τ_min ≤ S (M v̇ + bias − J_cᵀ f) ≤ τ_max, the limits read from the MJCF actuators.

    bias = h, plus Jᵀ F of commanded wrenches (see `TaskContext`).

    ``scale`` (0, 1] shrinks the limits, leaving headroom for feedback that is not in the QP.
    """

    is_constraint = True

    def __init__(self, name: str, scale: float = 1.0, level: int = 0,
                 weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        self.scale = scale

    @property
    def scale(self) -> float:
        """s ∈ (0, 1]: the limits' share the QP may use (live: assigning it acts at the next
        step, on the compiled path too)."""
        return self._scale

    @scale.setter
    def scale(self, value: float) -> None:
        value = float(value)
        if not 0.0 < value <= 1.0:
            raise ValueError(f"{self.name}.scale: expected a number in (0, 1], got {value}")
        self._scale = value

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model, layout = ctx.model, ctx.layout
        act = model.actuated_rows  # a slice when the actuated joints are contiguous
        A = layout.zeros(model.na)
        A[:, layout.dv] = model.M[act]
        for contact in layout.contacts:
            J = model.frame_jacobian(contact.frame)[:3]
            A[:, layout.force(contact.name)] = -J[:, act].T
        h = ctx.bias[act]
        return LinearTerm.ineq(A, self.scale * model.tau_min - h, self.scale * model.tau_max - h)
