"""Constraints that the controller adds by itself, from the robot and its contacts.

- Floating or planar base: the unactuated rows u of the equation of motion hold exactly,
  M_u v̇ + bias_u = J_{c,u}ᵀ f (no actuator acts there): an equality at level 0.
"""

from __future__ import annotations

import numpy as np

from wbc.model import RobotModel
from wbc.tasks.base import LinearTerm, VariableLayout


def base_dynamics(model: RobotModel, layout: VariableLayout,
                  bias: np.ndarray) -> LinearTerm | None:
    """[M_u  −J_{c,u}ᵀ] x = −bias_u for the unactuated indices u (None if fixed base).

    bias = h plus Jᵀ F of commanded wrenches (see `wbc.tasks.base.TaskContext`).
    """
    unactuated = np.setdiff1d(np.arange(model.nv), model.actuated)
    if unactuated.size == 0:
        return None
    A = layout.zeros(unactuated.size)
    A[:, layout.dv] = model.M[unactuated]
    for contact in layout.contacts:
        if contact.active:
            J = model.frame_jacobian(contact.frame)[:3]
            A[:, layout.force(contact.name)] = -J[:, unactuated].T
    return LinearTerm.eq(A, -bias[unactuated])
