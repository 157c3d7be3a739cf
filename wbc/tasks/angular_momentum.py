"""Centroidal angular momentum: regulate k_G (about the CoM, world axes) to zero or a reference.

The centroidal momentum h_G = (p; k_G) = A_G(q) v (Orin & Goswami; Pinocchio's
`computeCentroidalMap`, linear first, about the CoM, world axes), so

    ḣ_G = A_G v̇ + Ȧ_G v        (Ȧ_G from `computeCentroidalMapTimeVariation`).

The task keeps the selected angular rows (default: y only, the planar pitch axis):

    Σ (A_G v̇ + Ȧ_G v)_ang = Σ (k̇_d + K_p (k_d − k_G))        [N·m]

with k_d = 0 unless a reference is set (`set_reference` with a 3-vector trajectory, the value
is k_d [kg·m²/s]). Regulating k_G to zero lets the QP use the hip (angular-momentum) strategy
only when the CoM and contact tasks need it, at a cost; a low weight lets it rotate the
torso under a push.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.model import RobotModel
from wbc.references import SetPoint, Trajectory
from wbc.tasks.base import LinearTerm, Task, TaskContext, as_gain, register_task


def centroidal_terms(model: RobotModel, data: pin.Data | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(A_G, Ȧ_G v) at the model's state: 6 × n_v and 6, (linear; angular), about the CoM."""
    data = data if data is not None else model.pin_model.createData()
    pin.computeCentroidalMapTimeVariation(model.pin_model, data, model.q, model.v)
    return data.Ag.copy(), data.dAg @ model.v


@register_task("angular_momentum")
class AngularMomentumTask(Task):
    """Centroidal angular momentum about the selected world axes (see the module docstring)."""

    def __init__(self, name: str, kp: float = 10.0, mask: list[bool] | None = None,
                 level: int = 2, weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        self.kp = as_gain(kp, 3, f"{name}.kp")
        self.mask = np.array([False, True, False] if mask is None else mask, dtype=bool)
        if self.mask.shape != (3,) or not self.mask.any():
            raise ValueError(f"{name}.mask: expected 3 booleans selecting at least one axis")
        self.reference: Trajectory = SetPoint(np.zeros(3))
        self._data: pin.Data | None = None

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        self._data = model.pin_model.createData()

    def set_reference(self, reference: Trajectory) -> None:
        if reference.dim != 3:
            raise ValueError(f"task {self.name!r}: an angular-momentum reference has 3 values")
        self.reference = reference

    def momentum(self, model: RobotModel) -> np.ndarray:
        """k_G = (A_G v)_angular [kg·m²/s]."""
        Ag, _ = centroidal_terms(model, self._data)
        return (Ag @ model.v)[3:]

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model, layout = ctx.model, ctx.layout
        if self._data is None:
            self._data = model.pin_model.createData()
        Ag, dAg_v = centroidal_terms(model, self._data)
        k = (Ag @ model.v)[3:]
        ref = self.reference.sample(ctx.t)
        kdot_star = ref.velocity + self.kp * (ref.value - k)
        A = layout.zeros(int(self.mask.sum()))
        A[:, layout.dv] = Ag[3:][self.mask]
        return LinearTerm.eq(A, (kdot_star - dAg_v[3:])[self.mask])
