"""Operational-space algebra (Khatib 1987; the seeds' lecture 4) and Jacobian statics.

For a task with Jacobian J (m × n) on a robot with joint-space inertia M and nonlinear terms
h = C v + g, the operational-space equation of motion is

    Λ(x) ẍ + μ(x, ẋ) + p(x) = F,

    Λ = (J M⁻¹ Jᵀ)⁻¹                  task-space kinetic-energy (inertia) matrix
    J̄ = M⁻¹ Jᵀ Λ                       dynamically consistent generalised inverse of J
    μ = J̄ᵀ (h − g) − Λ J̇ v            task-space centrifugal and Coriolis forces
    p = J̄ᵀ g                           task-space gravity forces
    N = I − J̄ J                        dynamically consistent null-space projector,

and the joint torques realising a task force F plus a posture torque τ₀ that does not disturb
the task are τ = Jᵀ F + Nᵀ τ₀. Statics: τ = Jᵀ F (virtual work), and the force a robot applies
at a contact can be estimated from its joint torques in static conditions as
F = (J Jᵀ)⁻¹ J (τ − g) (the seeds' example 3).

Task representations E(x) (Cartesian, cylindrical, spherical positions; Euler angles, Euler
parameters and direction cosines for orientation) live in :mod:`wbc.representations`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.errors import WbcError


class SingularTaskError(WbcError, np.linalg.LinAlgError):
    """J M⁻¹ Jᵀ is singular: the task Jacobian has lost rank (use damping)."""


def task_inertia(J: np.ndarray, M_inv: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """Λ = (J M⁻¹ Jᵀ + λ² I)⁻¹, the task-space inertia [kg for linear rows, kg·m² for angular].

    With ``damping`` λ = 0 a singular J raises `SingularTaskError`; a λ > 0 gives the damped
    (Tikhonov-regularised) inverse, bounded by 1/λ² near singularities.
    """
    A = J @ M_inv @ J.T
    if damping > 0.0:
        A = A + damping**2 * np.eye(A.shape[0])
    try:
        L = np.linalg.cholesky(A)
    except np.linalg.LinAlgError as exc:
        raise SingularTaskError(
            f"J M⁻¹ Jᵀ is singular (rank {np.linalg.matrix_rank(A)} of {A.shape[0]}); "
            "the task Jacobian lost rank"
        ) from exc
    L_inv = np.linalg.inv(L)
    Lam = L_inv.T @ L_inv
    return 0.5 * (Lam + Lam.T)


def dynamically_consistent_inverse(J: np.ndarray, M_inv: np.ndarray,
                                   Lam: np.ndarray) -> np.ndarray:
    """J̄ = M⁻¹ Jᵀ Λ (n × m): the inverse of J that minimises kinetic energy, J J̄ = I."""
    return M_inv @ J.T @ Lam


def nullspace_projector(J: np.ndarray, J_bar: np.ndarray) -> np.ndarray:
    """N = I − J̄ J (n × n): N² = N, J N = 0; torques Nᵀ τ₀ produce no task acceleration."""
    return np.eye(J.shape[1]) - J_bar @ J


@dataclass(frozen=True)
class OperationalSpace:
    """Λ, μ, p, J̄ and N of one task at the current state (see the module docstring)."""

    Lam: np.ndarray
    mu: np.ndarray
    p: np.ndarray
    J_bar: np.ndarray
    N: np.ndarray


def operational_space(J: np.ndarray, Jdot_v: np.ndarray, M_inv: np.ndarray, h: np.ndarray,
                      g: np.ndarray, damping: float = 0.0) -> OperationalSpace:
    """The operational-space terms of a task with Jacobian ``J`` and drift ``Jdot_v`` = J̇ v.

    μ = J̄ᵀ (h − g) − Λ J̇ v and p = J̄ᵀ g, so that Λ ẍ + μ + p = F holds for τ = Jᵀ F.
    """
    Lam = task_inertia(J, M_inv, damping)
    J_bar = dynamically_consistent_inverse(J, M_inv, Lam)
    mu = J_bar.T @ (h - g) - Lam @ Jdot_v
    p = J_bar.T @ g
    return OperationalSpace(Lam=Lam, mu=mu, p=p, J_bar=J_bar, N=nullspace_projector(J, J_bar))


def static_torques(J: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """τ = Jᵀ F: joint torques that apply the wrench F = (f; m) at the task frame (statics)."""
    return J.T @ wrench


def estimate_applied_wrench(J: np.ndarray, tau: np.ndarray, g: np.ndarray,
                            damping: float = 0.0) -> np.ndarray:
    """F = (J Jᵀ + λ² I)⁻¹ J (τ − g): the wrench the robot applies at the frame, from its torques.

    Valid in static conditions (v = v̇ = 0), where τ = g + Jᵀ F (the seeds' example 3). The
    environment's wrench on the robot is −F. For a redundant arm only the part of τ − g in the
    range of Jᵀ is explained; λ > 0 damps the inverse near singularities.
    """
    JJt = J @ J.T
    if damping > 0.0:
        JJt = JJt + damping**2 * np.eye(JJt.shape[0])
    return np.linalg.solve(JJt, J @ (tau - g))
