"""Swing foot: a frame pose task that acts only while the foot's contacts are all inactive.

While any of the named contacts is active (including during its release ramp) the foot is
held by the contact constraints, and a pose task on it would be redundant with them: its
rows A Z in the null space of the hard constraints are ~0 while its residual (e.g. after
micro-slip) is not, so a strict hierarchy would amplify it without bound. The task then
returns rows of zeros (0 · x = 0: no cost, no priority consumed). Once every listed contact
is inactive it is the frame pose task of `wbc.tasks.frame` (same keys, same reference types).
"""

from __future__ import annotations

from wbc.tasks.base import LinearTerm, TaskContext, register_task
from wbc.tasks.frame import FrameTask


@register_task("swing_foot")
class SwingFootTask(FrameTask):
    components = ("linear", "angular")

    def __init__(self, name: str, frame: str, contacts: list[str] | None = None,
                 kp: float | list[float] = 100.0, kd: float | list[float] | None = None,
                 mask: list[bool] | None = None, task_frame: str = "world", level: int = 1,
                 weight: float | None = None) -> None:
        super().__init__(name, frame, kp, kd, mask, task_frame, level, weight)
        if not contacts:
            raise ValueError(f"{name}.contacts: name the contact tasks of this foot")
        self.contacts = list(contacts)

    def swinging(self, ctx: TaskContext) -> bool:
        by_name = {c.name: c for c in ctx.layout.contacts}
        missing = [n for n in self.contacts if n not in by_name]
        if missing:
            raise ValueError(f"task {self.name!r}: no contact task {', '.join(missing)}")
        return not any(by_name[n].active for n in self.contacts)

    def compute(self, ctx: TaskContext) -> LinearTerm:
        term = super().compute(ctx)
        if self.swinging(ctx):
            return term
        return LinearTerm.eq(0.0 * term.A, 0.0 * term.b)
