"""Analytic operational-space control (Khatib), the reference the QP formulations are tested on.

With the equality tasks of each level stacked into (J_k, b_k), b_k = ẍ*_k − J̇_k v, and the
lowest level a joint-space posture task giving v̇*₀, the torque is built level by level:

    τ ← τ + J_{k|p}ᵀ F_k,   F_k = Λ_{k|p} (b_k − J_k v̇_p),   v̇_p = M⁻¹ (τ − h),
    J_{k|p} = J_k N_p,   Λ_{k|p} = (J_{k|p} M⁻¹ J_{k|p}ᵀ)⁻¹,   N_p ← N_p − J̄_{k|p} J_{k|p},

starting from τ = 0, N_p = I; the posture enters last as τ ← τ + N_pᵀ τ₀ with
τ₀ = M v̇*₀ + h. For one task level this is the textbook law τ = Jᵀ(Λ ẍ* + μ + p) + Nᵀ τ₀.

Damping near singularities: with J_{k|p} M⁻¹ J_{k|p}ᵀ = U diag(σ²) Uᵀ,

    Λ_{k|p} = U diag(1 / (σ_i² + d² + μ_i²)) Uᵀ,

d the constant ``damping`` [units of σ] and μ_i² the adaptive damping of ``singularity``,
zero unless the direction's kinematic gain g_i is below ε (`wbc.formulations.base`). Along u_i
the task then asks, in y = Lᵀ v̇, the damped-least-squares acceleration t_i = φ_i γ_i / σ_i,
γ_i = u_iᵀ (b_k − J_k v̇_p), φ_i = σ_i² / (σ_i² + d² + μ_i²), and N_p keeps the fraction 1 − φ_i
of that direction for the levels below and the posture, which add (1 − φ_i) y*_i: the same
hand-over as the QP formulations. The constant d alone (1e-4 by default) acts only for
σ_i ≲ d: it keeps Λ finite but lets the task force grow as 1/σ_i² down to there, which the
torque clipping below then turns into bang-bang torques.

What it cannot do: inequalities. Joint limits, torque limits and friction cones are not
enforced (their tasks are ignored, and reported once, as are the soft limit margins of
`wbc.tasks.limit_margin`); the torque is clipped to the actuator
limits afterwards and the number of clipped joints is reported. Contact forces are not
variables: it is meant for fixed-base robots without modelled contacts.
"""

from __future__ import annotations

import numpy as np

from wbc.formulations.base import (
    Formulation,
    SingularityDamping,
    Solution,
    StackTerms,
    spectrum,
)
from wbc.model import RobotModel
from wbc.tasks.base import VariableLayout


class AnalyticOSC(Formulation):
    name = "osc"

    def __init__(self, damping: float = 1e-4,
                 singularity: SingularityDamping | None = None) -> None:
        super().__init__("dynamic", singularity)
        self.damping = damping
        self.ignored: set[str] = set()

    def solve(self, model: RobotModel, layout: VariableLayout, terms: StackTerms) -> Solution:
        if layout.nf:
            return Solution(tau=None, x=None, ok=False,
                            status="analytic OSC does not handle contact forces")
        nv = model.nv
        M_inv = model.M_inv
        tau = np.zeros(nv)
        N = np.eye(nv)
        notes = []
        levels = [terms.hard, *terms.levels]
        posture_b = None
        damped = 0
        for level in levels:
            J_rows, b_rows = [], []
            for task, term in level:
                if not term.equality or task.limit_avoidance:
                    self._note_ignored(task, notes)
                    continue
                if getattr(task, "joint_space", False) and level is levels[-1]:
                    posture_b = (task, term)
                    continue
                J_rows.append(term.A[:, layout.dv])
                b_rows.append(term.b)
            if not J_rows:
                continue
            J = np.vstack(J_rows)
            b = np.concatenate(b_rows)
            dv_p = M_inv @ (tau - model.h)
            J_p = J @ N
            Lam, d = self._task_inertia(model, J_p)
            damped += d
            F = Lam @ (b - J @ dv_p)
            tau += J_p.T @ F
            N = N - M_inv @ J_p.T @ Lam @ J_p
        if posture_b is not None:
            task, term = posture_b
            dv_star = term.A[:, layout.dv].T @ term.b  # posture rows select actuated joints
            tau += N.T @ (model.M @ dv_star + model.h)
        else:
            tau += N.T @ model.h  # hold the null space still against gravity/Coriolis
        tau += terms.bias - model.h  # Jᵀ F of commanded wrenches (unified motion/force)
        tau_a = tau[model.actuated]
        clipped_tau = np.clip(tau_a, model.tau_min, model.tau_max)
        clipped = int(np.sum(clipped_tau != tau_a))
        return Solution(tau=clipped_tau, x=None, ok=True, status="solved",
                        levels_solved=len(terms.levels), clipped=clipped, notes=notes,
                        damped=damped)

    def _task_inertia(self, model: RobotModel, J_p: np.ndarray) -> tuple[np.ndarray, int]:
        """(Λ_{k|p}, number of damped directions) per the module docstring."""
        spec = spectrum(model, J_p, "dynamic", self.singularity)
        if spec is None:
            inv_lam = J_p @ model.M_inv @ J_p.T
            return np.linalg.inv(inv_lam + self.damping**2 * np.eye(inv_lam.shape[0])), 0
        Lam = (spec.U / (spec.sigma_sq + self.damping**2 + spec.mu_sq)) @ spec.U.T
        return 0.5 * (Lam + Lam.T), spec.damped

    def _note_ignored(self, task, notes: list[str]) -> None:
        if task.name not in self.ignored:
            self.ignored.add(task.name)
            notes.append(ignored_note(task))


def ignored_note(task) -> str:
    """What the analytic OSC says, once, of a task it does not take (a limit or a limit margin)."""
    kind = "limit-margin" if task.limit_avoidance else "inequality"
    return f"analytic OSC ignores {kind} task {task.name!r}"
