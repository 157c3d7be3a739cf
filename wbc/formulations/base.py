"""What the three formulations share: the stack of terms they consume and what they return.

The controller evaluates every task at the current state and hands the formulation a
`StackTerms`: the hard constraints (level 0) and the task levels 1, 2, … in priority order,
each a list of (task, term). The formulation returns a `Solution`: the decision variables
x = [v̇; f] where it has them, and the joint torques τ = S (M v̇ + h − J_cᵀ f).

Metric of the task residuals (``metric``):

- ``"kinematic"``: ‖A x − b‖², the Euclidean norm of the task-space acceleration error;
- ``"dynamic"``: ‖A x − b‖²_Λ with Λ = (A M⁻¹ Aᵀ)⁻¹ the task's own inertia, for tasks on
  v̇ only (tasks touching contact forces keep the Euclidean norm). For a posture task (A = S on
  a fixed base, Λ = M) this is ‖v̇ − v̇*‖²_M, which makes a lower level move in the
  dynamically consistent null space of the levels above, as in Khatib's operational-space
  control, when no inequality is active.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from wbc.linalg import spd_inverse
from wbc.model import RobotModel
from wbc.tasks.base import LinearTerm, Task, VariableLayout

Metric = Literal["dynamic", "kinematic"]

#: relative Tikhonov term added to every Hessian so that each QP is strictly convex
HESSIAN_REGULARIZATION = 1e-10


@dataclass
class StackTerms:
    hard: list[tuple[Task, LinearTerm]]
    levels: list[list[tuple[Task, LinearTerm]]]
    #: h + Σ Jᵀ F of commanded wrenches (`wbc.tasks.base.TaskContext.bias`)
    bias: np.ndarray


@dataclass
class Solution:
    tau: np.ndarray | None
    x: np.ndarray | None
    ok: bool
    status: str
    #: how many task levels were solved (all of them when ok)
    levels_solved: int = 0
    #: torque rows clipped to the actuator limits (analytic OSC only)
    clipped: int = 0
    notes: list[str] = field(default_factory=list)
    #: when the hard constraints are infeasible: the groups in conflict (`diagnosis`)
    conflicts: list = field(default_factory=list)


def infeasible(status: str, terms: StackTerms, layout: VariableLayout) -> Solution:
    """A failed Solution whose status names the conflicting hard constraints."""
    from wbc.formulations.diagnosis import describe, diagnose

    conflicts = diagnose([(task.name, term) for task, term in terms.hard], layout.n)
    return Solution(tau=None, x=None, ok=False, status=f"{status}; {describe(conflicts)}",
                    conflicts=conflicts)


class Formulation:
    name = "abstract"

    def __init__(self, metric: Metric = "dynamic") -> None:
        if metric not in ("dynamic", "kinematic"):
            raise ValueError(f"metric must be 'dynamic' or 'kinematic', got {metric!r}")
        self.metric = metric

    def solve(self, model: RobotModel, layout: VariableLayout, terms: StackTerms) -> Solution:
        raise NotImplementedError


def torques_from_solution(model: RobotModel, layout: VariableLayout, x: np.ndarray,
                          bias: np.ndarray) -> np.ndarray:
    """τ = S (M v̇ + bias − J_cᵀ f): the actuated rows of the equation of motion."""
    dv = x[layout.dv]
    generalized = model.M @ dv + bias
    for contact in layout.contacts:
        J = model.frame_jacobian(contact.frame)[:3]
        generalized -= J.T @ x[layout.force(contact.name)]
    return generalized[model.actuated]


def stack_rows(terms: list[LinearTerm], n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack terms into (A, lower, upper); empty (0 × n) when there are none."""
    if not terms:
        return np.zeros((0, n)), np.zeros(0), np.zeros(0)
    return (np.vstack([t.A for t in terms]), np.concatenate([t.lower for t in terms]),
            np.concatenate([t.upper for t in terms]))


def residual_weight(model: RobotModel, layout: VariableLayout, A: np.ndarray,
                    metric: Metric) -> np.ndarray | None:
    """The weight W of ‖A x − b‖²_W (None for the identity), per the module docstring."""
    if metric == "kinematic" or (layout.nf and np.any(A[:, layout.forces])):
        return None
    Av = A[:, layout.dv]
    inv_lam = Av @ model.M_inv @ Av.T
    # tiny damping keeps Λ finite when A loses rank (singular configurations)
    inv_lam += (1e-9 * np.trace(inv_lam) / max(inv_lam.shape[0], 1) + 1e-12) * np.eye(
        inv_lam.shape[0])
    return spd_inverse(inv_lam)


def least_squares_cost(A: np.ndarray, b: np.ndarray, W: np.ndarray | None,
                       weight: float) -> tuple[np.ndarray, np.ndarray]:
    """(H, g) of weight · ½‖A x − b‖²_W = ½ xᵀ H x + gᵀ x + const."""
    WA = A if W is None else W @ A
    return weight * (A.T @ WA), -weight * (WA.T @ b)


def regularize(H: np.ndarray) -> np.ndarray:
    scale = max(float(np.max(np.abs(np.diag(H)))) if H.size else 1.0, 1.0)
    return H + HESSIAN_REGULARIZATION * scale * np.eye(H.shape[0])
