"""Analytic operational-space control (Khatib), the reference the QP formulations are tested on.

With the equality tasks of each level stacked into (J_k, b_k), b_k = ẍ*_k − J̇_k v, and the
lowest level a joint-space posture task giving v̇*₀, the torque is built level by level:

    τ ← τ + J_{k|p}ᵀ F_k,   F_k = Λ_{k|p} (b_k − J_k v̇_p),   v̇_p = M⁻¹ (τ − h),
    J_{k|p} = J_k N_p,   Λ_{k|p} = (J_{k|p} M⁻¹ J_{k|p}ᵀ)⁻¹,   N_p ← N_p − J̄_{k|p} J_{k|p},

starting from τ = 0, N_p = I; the posture enters last as τ ← τ + N_pᵀ τ₀ with
τ₀ = M v̇*₀ + h. For one task level this is the textbook law τ = Jᵀ(Λ ẍ* + μ + p) + Nᵀ τ₀.
Λ uses a damped inverse (``damping``) so that singular configurations stay bounded.

What it cannot do: inequalities. Joint limits, torque limits and friction cones are not
enforced (their tasks are ignored, and reported once); the torque is clipped to the actuator
limits afterwards and the number of clipped joints is reported. Contact forces are not
variables: it is meant for fixed-base robots without modelled contacts.
"""

from __future__ import annotations

import numpy as np

from wbc.formulations.base import Formulation, Solution, StackTerms
from wbc.model import RobotModel
from wbc.tasks.base import VariableLayout


class AnalyticOSC(Formulation):
    name = "osc"

    def __init__(self, damping: float = 1e-4) -> None:
        super().__init__("dynamic")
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
        for level in levels:
            J_rows, b_rows = [], []
            for task, term in level:
                if not term.equality:
                    self._note_ignored(task.name, notes)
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
            inv_lam = J_p @ M_inv @ J_p.T
            Lam = np.linalg.inv(inv_lam + self.damping**2 * np.eye(inv_lam.shape[0]))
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
                        levels_solved=len(terms.levels), clipped=clipped, notes=notes)

    def _note_ignored(self, name: str, notes: list[str]) -> None:
        if name not in self.ignored:
            self.ignored.add(name)
            notes.append(f"analytic OSC ignores inequality task {name!r}")
