"""Keep joints away from their velocity and position limits while the tasks above allow it.

The hard bounds (`wbc.tasks.joint_limits`, level 0) hold the limits but act only at them: a
task that asks for more than a joint's velocity limit gives way there, at once. This task is
the soft layer in front of them, meant for the posture's level (the null space of the tasks
above): per actuated joint j, two rows on v̇_j, each faded in by a smooth activation
a = σ(u) = u² (3 − 2u), u clipped to [0, 1] (C¹, zero inside the comfortable region):

- velocity: with r = |q̇_j| / q̇max_j and the start fraction ρ (``velocity_start``),
  u = (r − ρ) / (1 − ρ); target v̇_j* = −K_v (q̇_j − clip(q̇_j, ±ρ q̇max_j)) [rad/s²]
  (``velocity_gain`` K_v [1/s]): back towards the band |q̇| ≤ ρ q̇max;
- position: with the range [q_min, q_max], its width w and the margin β w (``position_band``
  β), the distance p = max(0, q_min + β w − q, q − q_max + β w) into the margin,
  u = p / (β w); target v̇_j* = K_p (clip(q, q_min + β w, q_max − β w) − q) − K_d q̇_j
  (``position_kp`` [1/s²], ``position_kd`` [1/s]).

The equality term is a_j v̇_j = a_j v̇_j* per row: a row whose activation is 0 is absent, and
its weight grows continuously with a. The residual is measured in the Euclidean metric
(``residual_metric = "kinematic"``) whatever the formulation's: under the dynamic metric the
cost of a row set does not depend on the rows' scale (Λ = (A M⁻¹ Aᵀ)⁻¹ absorbs it), and M
would make the light wrist joints, the ones that run into their velocity limits first, the
cheapest to leave there. Joints without a finite limit get no row (a = 0).

Give it the lowest level, beside the posture, with a weight above the posture's: in the
hierarchical QP it then shares the null space of the tasks above with the posture; in the
weighted QP the tool's weight must stay well above it. The analytic OSC, which models no
limits, ignores it (``limit_avoidance``). Not damped near singularities (its rows' scale is
a weight; `wbc.formulations.base`). The kernel computes the same term (``LimitMarginTask``
in wbc/compiled/src/kernel.hpp); there its ``weight`` is live, the other keys are read once,
at initialisation.
"""

from __future__ import annotations

import numpy as np

from wbc.model import RobotModel
from wbc.tasks.base import LinearTerm, Task, TaskContext, register_task


def smooth_activation(u: np.ndarray) -> np.ndarray:
    """σ(u) = u² (3 − 2u) on u clipped to [0, 1]: 0 and 1 with zero slope at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


@register_task("limit_margin")
class LimitMarginTask(Task):
    """Soft velocity and position margins on the actuated joints (module docstring)."""

    residual_metric = "kinematic"
    limit_avoidance = True

    def __init__(self, name: str, velocity_start: float = 0.6, velocity_gain: float = 20.0,
                 position_band: float = 0.05, position_kp: float = 100.0,
                 position_kd: float = 20.0, level: int = 2, weight: float | None = None
                 ) -> None:
        super().__init__(name, level, weight)
        if not 0.0 <= velocity_start < 1.0:
            raise ValueError(f"{name}.velocity_start: a fraction of the velocity limit in "
                             f"[0, 1), got {velocity_start!r}")
        if not 0.0 < position_band < 0.5:
            raise ValueError(f"{name}.position_band: a fraction of the joint range in (0, 0.5),"
                             f" got {position_band!r}")
        for key, value in (("velocity_gain", velocity_gain), ("position_kp", position_kp),
                           ("position_kd", position_kd)):
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}.{key}: a gain >= 0, got {value!r}")
        self.velocity_start, self.velocity_gain = float(velocity_start), float(velocity_gain)
        self.position_band = float(position_band)
        self.position_kp, self.position_kd = float(position_kp), float(position_kd)
        self._A: np.ndarray | None = None

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        act = model.actuated
        q_idx = np.array([model.joint_index(j)[0] for j in model.actuated_names()])
        self._q_idx = q_idx
        v_max = model.v_max[act]
        self._v_max = np.where(np.isfinite(v_max) & (v_max > 0), v_max, np.inf)
        q_min, q_max = model.q_min[q_idx], model.q_max[q_idx]
        limited = np.isfinite(q_min) & np.isfinite(q_max) & (q_max > q_min)
        margin = np.where(limited, self.position_band * (q_max - q_min), np.inf)
        self._low = np.where(limited, q_min + margin, -np.inf)   # the margin's inner edges
        self._high = np.where(limited, q_max - margin, np.inf)
        self._margin = margin

    def compute(self, ctx: TaskContext) -> LinearTerm:
        model, layout = ctx.model, ctx.layout
        q, v = model.q[self._q_idx], model.v[model.actuated]
        rho = self.velocity_start
        band = rho * self._v_max
        a_vel = smooth_activation((np.abs(v) / self._v_max - rho) / (1.0 - rho))
        t_vel = -self.velocity_gain * (v - np.clip(v, -band, band))
        inner = np.clip(q, self._low, self._high)
        a_pos = smooth_activation(np.abs(q - inner) / self._margin)
        t_pos = self.position_kp * (inner - q) - self.position_kd * v
        na = model.na
        if self._A is None or self._A.shape[1] != layout.n:
            self._A = layout.zeros(2 * na)
        rows = np.arange(na)
        self._A[rows, model.actuated] = a_vel
        self._A[na + rows, model.actuated] = a_pos
        return LinearTerm.eq(self._A.copy(), np.concatenate([a_vel * t_vel, a_pos * t_pos]))
