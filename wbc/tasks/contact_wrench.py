"""Net wrench of a group of contacts (a foot's corners) about a frame, as a regularisation.

    w = Σ_i (f_i ; (p_i − p_o) × f_i) = 0          [N; N·m], world axes

with f_i the forces of the listed point contacts (world axes), p_i their sites and p_o the
origin of ``frame`` (e.g. the sole). As a least-squares term at a low weight it picks, among
the force distributions that hold the robot, the one with the smallest foot wrenches (TSID's
force regularisation of a 6-D contact, with all axis weights 1: ‖Rᵀ w‖ = ‖w‖, so the sole's
axes or the world's give the same cost). Contacts that are inactive contribute nothing.
"""

from __future__ import annotations

import numpy as np

from wbc.tasks.base import LinearTerm, Task, TaskContext, register_task


@register_task("contact_wrench")
class ContactWrenchTask(Task):
    """w = 0 for the point contacts named in ``contacts`` about ``frame`` (module docstring)."""

    def __init__(self, name: str, frame: str, contacts: list[str], level: int = 1,
                 weight: float | None = 1e-5) -> None:
        super().__init__(name, level, weight)
        if not contacts:
            raise ValueError(f"{name}.contacts: expected at least one contact task name")
        self.frame = frame
        self.contacts = list(contacts)
        self._b = np.zeros(6)
        self._key: tuple | None = None

    def _layout(self, ctx: TaskContext) -> None:
        layout = ctx.layout
        by_name = {c.name: c for c in layout.contacts}
        missing = [c for c in self.contacts if c not in by_name]
        if missing:
            raise ValueError(f"{self.name}.contacts: no contact task {', '.join(missing)}; "
                             f"the stack has: {', '.join(by_name) or 'none'}")
        self._frames = [by_name[c].frame for c in self.contacts]
        self._cols = np.concatenate([np.arange(layout.n)[layout.force(c)]
                                     for c in self.contacts])
        # force rows (constant): Σ f_i; the moment rows are filled per step
        self._A0 = layout.zeros(6)
        self._A0[0:3, self._cols] = np.tile(np.eye(3), len(self.contacts))
        self._S = np.zeros((3, 3 * len(self.contacts)))
        self._key = (layout.n, tuple(c.name for c in layout.contacts))

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model, layout = ctx.model, ctx.layout
        if self._key != (layout.n, tuple(c.name for c in layout.contacts)):
            self._layout(ctx)
        p_o = model.frame_position(self.frame)
        r = np.array([model.frame_position(f) for f in self._frames]) - p_o
        rx, ry, rz = r.T
        S = self._S  # [r_i]× side by side: (p_i − p_o) × f_i = [r_i]× f_i
        S[0, 1::3], S[0, 2::3] = -rz, ry
        S[1, 0::3], S[1, 2::3] = rz, -rx
        S[2, 0::3], S[2, 1::3] = -ry, rx
        A = self._A0.copy()
        A[3:6, self._cols] = S
        active = {c.name for c in layout.contacts if c.active}
        for i, c in enumerate(self.contacts):
            if c not in active:
                A[:, self._cols[3 * i:3 * i + 3]] = 0.0
        return LinearTerm.eq(A, self._b)
