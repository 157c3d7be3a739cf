"""Weighted QP: one QP, hard constraints, then the weighted sum of the task costs.

    minimise   Σ_k w_k ½ ‖A_k x − b̂_k‖²_{W_k}
    subject to level-0 terms (equalities and inequalities) and every inequality task,

with w_k the task's ``weight`` and W_k its metric weight (`wbc.formulations.base`). Inequality
tasks are always hard constraints here, whatever their level.

Near a singular configuration of task k (a direction u_i with kinematic gain g_i < ε, see
`wbc.formulations.base`), b̂_k and W_k are damped (`wbc.formulations.base.task_cost`): along u_i
the task asks the damped-least-squares correction about x_ref, the unconstrained minimiser of
the costs of all the levels below it (x_ref = 0 for the last level), and its weight there
falls with φ_i = g_i² / (g_i² + λ_i²). Along v_i, in y = Lᵀ v̇, the task alone then ends at
y_i = y_ref,i + φ_i γ_i / σ_i: as g_i → 0 the direction goes to what the lower levels want,
continuously, whatever the ratio of the weights (soft priorities hand a direction over only
when w_k φ_i falls to the lower weights, far too late for a posture weighted 1e-3). Elsewhere
b̂_k = b_k and W_k = Λ_k.
"""

from __future__ import annotations

import numpy as np

from wbc import linalg
from wbc.formulations.base import (
    Formulation,
    SingularityDamping,
    Solution,
    StackTerms,
    infeasible,
    least_squares_cost,
    regularize,
    stack_rows,
    task_cost,
    torques_from_solution,
)
from wbc.model import RobotModel
from wbc.qp import QPSolver
from wbc.tasks.base import VariableLayout


class WeightedQP(Formulation):
    name = "weighted"

    def __init__(self, solver: QPSolver, metric="dynamic",
                 singularity: SingularityDamping | None = None) -> None:
        super().__init__(metric, singularity)
        self.solver = solver

    def solve(self, model: RobotModel, layout: VariableLayout, terms: StackTerms) -> Solution:
        n = layout.n
        eqs = [t for _, t in terms.hard if t.equality]
        ineqs = [t for _, t in terms.hard if not t.equality]
        # the task costs from the last level up, so that each level's damping reference is the
        # unconstrained minimiser x_ref of the costs of the levels below it (0 below the last)
        costs: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in terms.levels]
        H_below, g_below = np.zeros((n, n)), np.zeros(n)
        damped = 0
        for k in reversed(range(len(terms.levels))):
            x_ref = linalg.spd_solve(regularize(H_below), -g_below) if np.any(H_below) else None
            for task, term in terms.levels[k]:
                if term.equality:
                    cost = task_cost(model, layout, task, term, self.metric, self.singularity,
                                     x_ref)
                    damped += cost.damped.shape[0]
                    costs[k].append(least_squares_cost(cost.A, cost.b, cost.W, cost.weight))
            for H_k, g_k in costs[k]:
                H_below += H_k
                g_below += g_k
        # summed again from the first level down, in the stack's order
        H = np.zeros((n, n))
        g = np.zeros(n)
        for level, level_costs in zip(terms.levels, costs, strict=True):
            ineqs += [term for _, term in level if not term.equality]
            for H_k, g_k in level_costs:
                H += H_k
                g += g_k
        A, b, _ = stack_rows(eqs, n)
        C, l, u = stack_rows(ineqs, n)
        H = regularize(H)
        result = self.solver.solve(H, g, A, b, C, l, u)
        if not result.ok:
            return infeasible(f"QP failed ({result.status})", terms, layout, result.fallbacks)
        tau = torques_from_solution(model, layout, result.x, terms.bias)
        return Solution(tau=tau, x=result.x, ok=True, status="solved",
                        levels_solved=len(terms.levels), damped=damped,
                        fallbacks=list(result.fallbacks))
