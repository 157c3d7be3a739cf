"""Operational-space identities on the WAM at random configurations, and Jacobian statics."""

import numpy as np
import pytest

from wbc.opspace import (
    SingularTaskError,
    estimate_applied_wrench,
    operational_space,
    static_torques,
    task_inertia,
)


def random_configurations(model, count: int, seed: int = 11):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(model.q_min, model.q_max), rng.uniform(-1.5, 1.5, model.nv)


def test_operational_space_identities(wam) -> None:
    """Λ SPD, J J̄ = I, N² = N, J N = 0, J M⁻¹ Nᵀ = 0 and Λ ẍ + μ + p = F for τ = Jᵀ F."""
    rng = np.random.default_rng(5)
    for q, v in random_configurations(wam, 20):
        wam.update(q, v)
        J, drift = wam.frame_jacobian("ee"), wam.frame_drift("ee")
        os = operational_space(J, drift, wam.M_inv, wam.h, wam.g)
        np.testing.assert_allclose(os.Lam, os.Lam.T, atol=1e-9 * np.abs(os.Lam).max())
        assert np.all(np.linalg.eigvalsh(os.Lam) > 0)
        np.testing.assert_allclose(J @ os.J_bar, np.eye(6), atol=1e-8)
        np.testing.assert_allclose(os.N @ os.N, os.N, atol=1e-8)
        np.testing.assert_allclose(J @ os.N, 0.0, atol=1e-8)
        np.testing.assert_allclose(J @ wam.M_inv @ os.N.T, 0.0, atol=1e-8)
        # the operational-space equation of motion under τ = Jᵀ F
        F = rng.normal(size=6) * 10
        dv = np.linalg.solve(wam.M, static_torques(J, F) - wam.h)
        xdd = J @ dv + drift
        np.testing.assert_allclose(os.Lam @ xdd + os.mu + os.p, F, atol=1e-7 * max(
            1.0, np.abs(F).max()))
        # p is the task-space image of gravity, μ that of the Coriolis terms
        np.testing.assert_allclose(os.p, os.J_bar.T @ wam.g, atol=1e-12 * np.abs(wam.g).max()
                                   + 1e-12)


def test_singular_task_raises_and_damping_bounds_it(wam) -> None:
    q = np.zeros(7)  # arm straight up: the Jacobian loses rank
    wam.update(q, np.zeros(7))
    J = wam.frame_jacobian("ee")
    J2 = np.vstack([J[:3], J[:3]])  # exactly rank-deficient
    with pytest.raises(SingularTaskError):
        task_inertia(J2, wam.M_inv)
    Lam = task_inertia(J2, wam.M_inv, damping=1e-2)
    assert np.all(np.isfinite(Lam))
    assert np.linalg.norm(Lam, 2) <= (1.0 + 1e-9) / 1e-2**2  # ‖Λ‖ ≤ 1/λ²


def test_static_wrench_estimate_inverts_statics(wam) -> None:
    """F = (J Jᵀ)⁻¹ J (τ − g) recovers the wrench behind τ = g + Jᵀ F (the seeds' example 3)."""
    rng = np.random.default_rng(2)
    for q, _ in random_configurations(wam, 10):
        wam.update(q, np.zeros(7))
        J = wam.frame_jacobian("ee")
        F = rng.normal(size=6) * np.array([20, 20, 20, 2, 2, 2])
        tau = wam.g + static_torques(J, F)
        np.testing.assert_allclose(estimate_applied_wrench(J, tau, wam.g), F, atol=1e-8)
        damped = estimate_applied_wrench(J, tau, wam.g, damping=1e-3)
        assert np.linalg.norm(damped - F) < 1e-3 * np.linalg.norm(F) * np.linalg.cond(J) ** 2
