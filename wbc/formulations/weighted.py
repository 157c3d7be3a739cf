"""Weighted QP: one QP, hard constraints, then the weighted sum of the task costs.

    minimise   Σ_k w_k ½ ‖A_k x − b_k‖²_{W_k}
    subject to level-0 terms (equalities and inequalities) and every inequality task,

with w_k the task's ``weight`` and W_k its metric weight (`wbc.formulations.base`). Inequality
tasks are always hard constraints here, whatever their level.
"""

from __future__ import annotations

import numpy as np

from wbc.formulations.base import (
    Formulation,
    Solution,
    StackTerms,
    infeasible,
    least_squares_cost,
    regularize,
    residual_weight,
    stack_rows,
    torques_from_solution,
)
from wbc.model import RobotModel
from wbc.qp import QPSolver
from wbc.tasks.base import VariableLayout


class WeightedQP(Formulation):
    name = "weighted"

    def __init__(self, solver: QPSolver, metric="dynamic") -> None:
        super().__init__(metric)
        self.solver = solver

    def solve(self, model: RobotModel, layout: VariableLayout, terms: StackTerms) -> Solution:
        n = layout.n
        H = np.zeros((n, n))
        g = np.zeros(n)
        eqs = [t for _, t in terms.hard if t.equality]
        ineqs = [t for _, t in terms.hard if not t.equality]
        for level in terms.levels:
            for task, term in level:
                if not term.equality:
                    ineqs.append(term)
                    continue
                W = residual_weight(model, layout, term.A, self.metric)
                H_k, g_k = least_squares_cost(term.A, term.b, W, task.weight)
                H += H_k
                g += g_k
        A, b, _ = stack_rows(eqs, n)
        C, l, u = stack_rows(ineqs, n)
        H = regularize(H)
        result = self.solver.solve(H, g, A, b, C, l, u)
        if not result.ok:
            return infeasible(f"QP failed ({result.status})", terms, layout)
        tau = torques_from_solution(model, layout, result.x, terms.bias)
        return Solution(tau=tau, x=result.x, ok=True, status="solved",
                        levels_solved=len(terms.levels))
