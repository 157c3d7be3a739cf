"""Hierarchical QP: strict priorities, any number of levels, solved as a cascade.

Level 0 holds the hard constraints. Its equalities are eliminated once: x = x₀ + Z z with
x₀ a least-squares solution and Z an orthonormal basis of their null space. Then, for each
task level k = 1, 2, … in priority order:

    minimise_{z, w}  Σ_{tasks i at k} w_i ½ ‖A_i (x₀ + Z z) − b_i‖²_{W_i} + ½ ‖w‖²
    subject to       l ≤ C (x₀ + Z z) ≤ u          (level-0 and frozen inequalities)
                     l_k ≤ A_k (x₀ + Z z) − w ≤ u_k  (the level's own inequalities, slack w)

and the level's optimum is frozen before the next one: its equalities by restricting the
search to the null space of A_k Z (x₀ ← x*, Z ← Z null(A_k Z)), its inequalities by
relaxing their bounds to include the slack reached (every bound is relaxed to include x*,
which also absorbs the solver's tolerance, so that x* stays feasible for the levels below).
A lower level therefore searches only where every higher level keeps its optimum: it cannot
change a higher one's result. When Z has no column left, the remaining levels cannot act
and are skipped.

Pinned rows. Below level 1, z = 0 lies on every bound the levels above left active, and
such rows can pin z: rows of opposite sense (in one dimension z ≥ 0 and z ≤ 0) leave a
feasible set that is a point, or a face, of lower dimension. These implicit equalities
are found exactly: a row i active at z = 0 (sense σ_i, σ_i c_i z ≥ 0 near 0) holds with
equality on the whole feasible set iff some λ ≥ 0 gives σ_i c_i + Σ_{j≠i} λ_j σ_j c_j = 0
(Stiemke's alternative over the tangent cone at 0; a non-negative least-squares residual
of zero). When the solver refuses a level, those rows are eliminated like equalities
(Z ← Z null(C_pinned Z)) and the level is solved again (reported as ``pinned_retry`` in
`Solution.fallbacks`, with the solvers' own second attempts).
Nothing changes in exact arithmetic (every feasible z already has C_pinned Z z = 0), but the
rows' activity is decided to a tolerance, so this is a retry and not every solve's first
step: done before every solve, pinning rows that were only nearly active made
biped_foot_lift's hierarchy jump by 61 N·m. Without it, an active-set solver handed a
degenerate vertex can fail: quadprog declared such a problem inconsistent whenever its rounding
put its iterate 1e-15 outside one of the rows: on AMD EPYC it did at 2 of the 3 states of
tests/test_formulations.py (level 2 "not found"), on Intel it did not.

Singular configurations (`wbc.formulations.base`, ``singularity``): a task with directions
u_i of kinematic gain g_i < ε asks there only its damped-least-squares correction about the
level's starting point x₀ (target b̂, weight W_λ), and its level freezes only the rows U_wᵀ A
of its undamped directions. The damped rows go to the level below as a cost, added to that
level's own and frozen with it:

    w̄ ½ Σ_i (u_iᵀ (A x − b̂))² / μ_i²,   w̄ the largest task weight there (1 if it has none).

Along the right singular vector v_i, in y = Lᵀ v̇, this is w̄ κ_i ½ (y_i − t_i)² with t_i the
damped solution and κ_i = σ_i² / μ_i² = g_i² / λ_i² = φ_i / (1 − φ_i): next to a lower task of
unit curvature there (a posture task: its Λ = M weighted cost is w̄ ½ ‖y − y*‖²) the result is

    y_i = φ_i t_i + (1 − φ_i) y*_i,

so the higher level keeps the direction while g_i ≥ ε (φ_i = 1: exactly the undamped cascade)
and gives it up continuously as g_i → 0, where it has no authority left; alone (nothing below
acts there) the direction stays at t_i. Strictness holds exactly along every undamped
direction; along a damped one the level below acts in proportion to 1 − φ_i. (Analytic OSC
with the same damping gives y_i = t_i + (1 − φ_i) y*_i, `wbc.formulations.osc`.) Directions
with κ_i > `MAX_PRIORITY_RATIO` are frozen as undamped.

Below level 1 the previous solution (z = 0) is always feasible, so a failed solve there is
numerical (the default ProxSuite back end retries such a solve with DAQP, see `wbc.qp`).
If a level's QP still fails, the solution of the levels above it is kept (``levels_solved`` says
how many) and the failure is reported; if the first QP fails, there is no solution.
"""

from __future__ import annotations

import numpy as np

from wbc import linalg
from wbc.formulations.base import (
    Formulation,
    SingularityDamping,
    Solution,
    StackTerms,
    TaskCost,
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

#: singular values below this (relative to the largest) count as zero when computing Z
RANK_TOLERANCE = 1e-9
#: a constraint row whose norm in the search space is below this fraction of its norm in x is
#: treated as constant (it can move by at most this fraction of the step)
FROZEN_ROW_TOLERANCE = 1e-4
#: an unconstrained minimiser within this of every bound is accepted as the QP's optimum
FEASIBILITY_TOLERANCE = 1e-9
#: largest violation of the level-0 equalities that still counts as consistent
EQUALITY_TOLERANCE = 1e-6
#: a row whose bound is within this of z = 0 (relative to max(1, |bound|)) is active there
ACTIVE_TOLERANCE = 1e-6
#: relative residual below which an active row is a non-negative combination's negative
PINNED_TOLERANCE = 1e-8


def null_space(A: np.ndarray) -> np.ndarray:
    """Orthonormal basis of {z : A z = 0} (columns), by rank-revealing QR."""
    return linalg.null_space(A, RANK_TOLERANCE)


class HierarchicalQP(Formulation):
    name = "hierarchical"

    def __init__(self, solver_factory, metric="dynamic",
                 singularity: SingularityDamping | None = None) -> None:
        super().__init__(metric, singularity)
        self._solver_factory = solver_factory
        self._solvers: list[QPSolver] = []
        #: the second attempts of the solve in progress (`Solution.fallbacks`)
        self._fallbacks: list[str] = []

    def _solver(self, k: int) -> QPSolver:
        while len(self._solvers) <= k:
            self._solvers.append(self._solver_factory())
        return self._solvers[k]

    def solve(self, model: RobotModel, layout: VariableLayout, terms: StackTerms) -> Solution:
        n = layout.n
        self._fallbacks = fallbacks = []
        A0, b0, _ = stack_rows([t for _, t in terms.hard if t.equality], n)
        C, l, u = stack_rows([t for _, t in terms.hard if not t.equality], n)
        if A0.shape[0]:
            x0 = np.linalg.lstsq(A0, b0, rcond=None)[0]
            violation = float(np.max(np.abs(A0 @ x0 - b0)))
            if violation > EQUALITY_TOLERANCE * max(1.0, float(np.max(np.abs(b0)))):
                return infeasible(f"hard equalities inconsistent (residual {violation:.3g})",
                                  terms, layout)
            Z = null_space(A0)
        else:
            x0, Z = np.zeros(n), np.eye(n)

        solved = 0
        damped = 0
        status = "solved"
        handed_down = _handed_down([], n)
        for k, level in enumerate(terms.levels):
            if Z.shape[1] == 0:
                solved = len(terms.levels)  # fully determined: lower levels cannot act
                break
            result = self._solve_level(k, model, layout, level, x0, Z, C, l, u, handed_down)
            if result is None:
                status = f"level {k + 1} failed: {self._last_status}"
                if solved == 0:
                    return infeasible(status, terms, layout, fallbacks)
                break
            x0, Z, C, l, u, handed_down = result
            damped += handed_down[0].shape[0]
            solved += 1
        tau = torques_from_solution(model, layout, x0, terms.bias)
        return Solution(tau=tau, x=x0, ok=solved == len(terms.levels), status=status,
                        levels_solved=solved, damped=damped, fallbacks=fallbacks)

    def _solve_level(self, k, model, layout, level, x0, Z, C, l, u, handed_down,
                     restricted: bool = False):
        r = Z.shape[1]
        costs = [task_cost(model, layout, task, t, self.metric, self.singularity, x0)
                 for task, t in level if t.equality]
        in_terms = [t for _, t in level if not t.equality]
        m_in = sum(t.rows for t in in_terms)
        nz = r + m_in  # variables: z, then one slack per inequality row of this level
        H = np.zeros((nz, nz))
        g = np.zeros(nz)
        for cost in costs:
            AZ = cost.A @ Z
            H_k, g_k = least_squares_cost(AZ, cost.b - cost.A @ x0, cost.W, cost.weight)
            H[:r, :r] += H_k
            g[:r] += g_k
        R, t, mu_sq = handed_down  # damped rows of the level above: w̄ ½ Σ (R_i x − t_i)² / μ_i²
        if R.shape[0]:
            RZ = R @ Z
            w = max((cost.weight for cost in costs), default=1.0) / mu_sq
            H[:r, :r] += RZ.T @ (w[:, None] * RZ)
            g[:r] -= RZ.T @ (w * (t - R @ x0))
        H[r:, r:] += np.eye(m_in)
        Ak, lk, uk = stack_rows(in_terms, layout.n)
        # constraints on (z, w): previous inequalities, then this level's with their slacks
        Cz = np.zeros((C.shape[0] + m_in, nz))
        Cz[:C.shape[0], :r] = C @ Z
        Cz[C.shape[0]:, :r] = Ak @ Z
        Cz[C.shape[0]:, r:] = -np.eye(m_in)
        offset = np.concatenate([C @ x0, Ak @ x0])
        lz = np.concatenate([l, lk]) - offset
        uz = np.concatenate([u, uk]) - offset
        # rows that z (almost) cannot move are constant here, and feasible at z = 0 (see the
        # bound relaxation below): dropping them spares the solver near-degenerate rows
        row_scale = np.concatenate([np.linalg.norm(C, axis=1), np.linalg.norm(Ak, axis=1)])
        movable = np.linalg.norm(Cz[:, :r], axis=1) > FROZEN_ROW_TOLERANCE * row_scale
        movable[C.shape[0]:] = True  # this level's rows carry their slacks
        Cz, lz, uz = Cz[movable], lz[movable], uz[movable]
        # if the unconstrained minimiser (of the regularised cost) is feasible, it is the optimum
        # of this convex QP: no solver call, and no trouble with a semidefinite H
        H = regularize(H)
        try:
            z_free = linalg.spd_solve(H, -g)
        except np.linalg.LinAlgError:
            z_free = np.linalg.lstsq(H, -g, rcond=None)[0]
        reach = Cz @ z_free
        if np.all(reach >= lz - FEASIBILITY_TOLERANCE) and np.all(
                reach <= uz + FEASIBILITY_TOLERANCE):
            z = z_free[:r]
        else:
            result = self._solver(k).solve(H, g, np.zeros((0, nz)), np.zeros(0),
                                           Cz, lz, uz)
            self._fallbacks += result.fallbacks
            if not result.ok and k > 0 and not restricted and C.shape[0]:
                # a solver that refused a degenerate vertex: the level again without the rows
                # pinned at z = 0 (the same QP in exact arithmetic; module docstring)
                offset = C @ x0
                pinned = pinned_rows(C @ Z, l - offset, u - offset)
                if pinned.size:
                    self._fallbacks.append("pinned_retry")
                    P = C[pinned] @ Z  # (may have more rows than columns: by the SVD)
                    sv, Vt = np.linalg.svd(P)[1:]
                    rank = int(np.sum(sv > RANK_TOLERANCE * max(sv[0], 1.0)))
                    Z = Z @ Vt[rank:].T
                    if Z.shape[1] == 0:  # pinned to z = 0: this level (and those below) cannot act
                        return x0, Z, C, l, u, _handed_down(costs, layout.n)
                    return self._solve_level(k, model, layout, level, x0, Z, C, l, u,
                                             handed_down, restricted=True)
            if not result.ok:
                self._last_status = result.status
                return None
            z = result.x[:r]
        x = x0 + Z @ z
        # freeze this level: equalities through the null space (the undamped rows of its tasks
        # and the damped rows handed down to it), inequalities by relaxing
        frozen = np.vstack([cost.kept @ Z for cost in costs] + [R @ Z])
        if frozen.shape[0]:
            Z = Z @ null_space(frozen)
        if m_in:
            C = np.vstack([C, Ak])
            l = np.concatenate([l, lk])
            u = np.concatenate([u, uk])
        # relax every bound to include the point reached: the slacks of this level, and the
        # solver-tolerance excursions of the others, so that x* stays feasible below
        reached = C @ x
        return (x, Z, C, np.minimum(l, reached), np.maximum(u, reached),
                _handed_down(costs, layout.n))


def pinned_rows(C: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Indices of the rows of l ≤ C z ≤ u that hold with equality on the whole feasible set,
    given that z = 0 is feasible (the implicit equalities; see the module docstring).

    Row i active at 0 in sense σ_i (σ = +1 at its lower bound, −1 at its upper) is pinned iff
    min_{λ ≥ 0} ‖σ_i c_i + Σ_{j≠i} λ_j σ_j c_j‖ ≤ `PINNED_TOLERANCE` ‖c_i‖ over the other
    active rows j.
    """
    from scipy.optimize import nnls

    # (an infinite side is never active: −∞ ≥ −tol·∞ must not count)
    lower = np.flatnonzero(np.isfinite(l) & (l >= -ACTIVE_TOLERANCE * np.maximum(1.0, np.abs(l))))
    upper = np.flatnonzero(np.isfinite(u) & (u <= ACTIVE_TOLERANCE * np.maximum(1.0, np.abs(u))))
    rows = np.concatenate([lower, upper])
    if rows.size < 2:
        return np.zeros(0, dtype=int)
    directed = np.vstack([C[lower], -C[upper]])  # σ_i c_i
    norms = np.linalg.norm(directed, axis=1)
    pinned = []
    for i in range(rows.size):
        if norms[i] == 0.0:
            continue
        others = np.delete(directed, i, axis=0)
        residual = nnls(others.T, -directed[i])[1]
        if residual <= PINNED_TOLERANCE * norms[i]:
            pinned.append(rows[i])
    return np.unique(np.asarray(pinned, dtype=int))


def _handed_down(costs: list[TaskCost], n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The damped rows of a level's tasks, their targets and μ² (empty when none is damped)."""
    if not costs:
        return np.zeros((0, n)), np.zeros(0), np.zeros(0)
    return (np.vstack([c.damped for c in costs]), np.concatenate([c.damped_b for c in costs]),
            np.concatenate([c.damped_mu_sq for c in costs]))
