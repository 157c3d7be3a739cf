"""Contact-force regularisation: share the weight between the active contacts.

    f_i = f_i,nom  for every active contact i,   f_i,nom = (m g / n_active) n_i       [N]

as a least-squares task on the force columns (an equality term the formulation turns into a
cost at the task's level / weight). With the base-dynamics equality fixing the total wrench,
this picks, among the force distributions that hold the robot, the one closest to an equal
share (for two point contacts under one foot and the CoM over the foot's middle, exactly the
equal share). ``tangential`` weights the tangential components relative to the normal one.
Contacts being released (ramp active) get a nominal force scaled with their ramp bound.
"""

from __future__ import annotations

import numpy as np

from wbc.tasks.base import LinearTerm, Task, TaskContext, register_task

GRAVITY = 9.81


@register_task("contact_force_share")
class ContactForceShareTask(Task):
    def __init__(self, name: str, tangential: float = 1.0, level: int = 3,
                 weight: float | None = 1e-4) -> None:
        super().__init__(name, level, weight)
        if tangential < 0:
            raise ValueError(f"{name}.tangential: expected >= 0")
        self.tangential = float(tangential)
        self._w = np.ones(3)
        self._A_key: tuple[int, int, float] | None = None
        self._A: np.ndarray | None = None

    def nominal(self, ctx: TaskContext) -> dict[str, np.ndarray]:
        model, layout = ctx.model, ctx.layout
        shares = {}
        for c in layout.contacts:
            if not c.active:
                continue
            share = 1.0
            if np.isfinite(c.fz_max) and c.fz_max < model.mass * GRAVITY:
                share = c.fz_max / (model.mass * GRAVITY)
            shares[c.name] = share
        total = sum(shares.values()) or 1.0
        return {name: model.mass * GRAVITY * s / total * np.array([0.0, 0.0, 1.0])
                for name, s in shares.items()}

    def compute(self, ctx: TaskContext) -> LinearTerm:
        layout = ctx.layout
        nominal = self.nominal(ctx)
        key = (layout.n, layout.nf, self.tangential)
        if self._A_key != key:  # the rows are constant for a layout: built once
            self._w = np.array([np.sqrt(self.tangential), np.sqrt(self.tangential), 1.0])
            w = self._w
            A = layout.zeros(layout.nf)
            for i, c in enumerate(layout.contacts):
                A[3 * i:3 * i + 3, layout.force(c.name)] = np.diag(w)
            self._A, self._A_key = A, key
        w = self._w
        b = np.zeros(layout.nf)
        for i, c in enumerate(layout.contacts):
            if c.name in nominal:
                b[3 * i:3 * i + 3] = w * nominal[c.name]
        return LinearTerm.eq(self._A, b)
