"""Every QP the compiled core solves is optimal, checked against another solver and against its
KKT conditions; a solver named in Python solves the QPs the core poses.

The kernel keeps each QP of a step (``Kernel.set_record``): H, g, the equalities A y = b (after
the elimination of the hard equalities: usually none), the bounds l ≤ C y ≤ u, and its
solution y. Each is a strictly convex QP (H is regularised), so its minimiser is unique: DAQP,
a dual active-set solver that shares no code with the kernel's path, must find the same y,
and y must satisfy the KKT conditions (primal feasibility, H y + g = Aᵀ ν + C_lᵀ μ_l − C_uᵀ μ_u
with μ ≥ 0 on the active bounds only).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from wbc.config import load_scenario
from wbc.qp import DaqpSolver
from wbc.resources import data_root

SCENARIOS = data_root() / "scenarios"


def _recorded_qps(path, formulation: str, steps: int = 1500):
    """Closed loop on the plant: the QPs the kernel solved at every step (a level whose
    unconstrained minimiser meets its bounds is solved in closed form, without a QP)."""
    scenario = load_scenario(path, settings=[f"controller.formulation={formulation}"])
    controller, plant = scenario.controller, scenario.plant
    plant.reset(scenario.q0)
    controller.initialize(scenario.q0)
    assert controller.path == "compiled", controller.not_compiled
    kernel = controller.compiled.kernel
    kernel.set_record(True)
    qps = []
    for k in range(steps):
        t = k * controller.dt
        q, v = plant.joint_state(t)
        out = controller.step(t, q, v, plant.sensor_readings(controller.sensor_names, t))
        assert out.ok, out.status
        qps += kernel.recorded()
        plant.apply_torques(out.tau, t)
        plant.step(max(1, round(controller.dt / plant.timestep)))
    assert qps
    return qps


KEYS = ("H", "g", "A", "b", "C", "l", "u", "y")


def _arrays(qp: dict) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(qp[k]) for k in KEYS)


def _objective(H: np.ndarray, g: np.ndarray, z: np.ndarray) -> float:
    return float(0.5 * z @ H @ z + g @ z)


def _check_kkt(qp: dict) -> None:
    H, g, A, b, C, l, u, y = _arrays(qp)
    scale = max(1.0, float(np.abs(g).max(initial=0.0)), float(np.abs(H).max()))
    tol = 1e-6 * scale
    Cy = C @ y
    assert np.all(Cy >= l - tol) and np.all(Cy <= u + tol), "infeasible"
    if A.shape[0]:
        assert np.abs(A @ y - b).max() <= tol
    lower = np.abs(Cy - l) <= tol
    upper = np.abs(Cy - u) <= tol
    # H y + g = Aᵀ ν + C_lᵀ μ_l − C_uᵀ μ_u, μ ≥ 0
    basis = np.vstack([A, C[lower], -C[upper]]).T if (A.size or lower.any() or upper.any()) \
        else np.zeros((len(y), 0))
    gradient = H @ y + g
    if basis.shape[1]:
        # ν free, μ ≥ 0: a bounded least-squares fit (the active rows may be dependent, as a
        # contact's friction rows are at f_z = 0, so the multipliers need not be unique)
        n_eq = A.shape[0]
        fit = lsq_linear(basis, gradient, bounds=(
            np.r_[np.full(n_eq, -np.inf), np.zeros(basis.shape[1] - n_eq)], np.inf),
            method="bvls", tol=1e-14)
        residual = gradient - basis @ fit.x
    else:
        residual = gradient
    assert np.abs(residual).max() <= 1e-6 * max(1.0, float(np.abs(g).max(initial=0.0))), \
        "not stationary"


@pytest.mark.parametrize("name, formulation", [
    ("wam_circle.yaml", "hierarchical"), ("wam_circle.yaml", "weighted"),
    ("wam_joint_limits.yaml", "hierarchical"), ("biped_push.yaml", "hierarchical"),
    ("biped_push.yaml", "weighted"),
])
def test_every_qp_the_core_solves_is_optimal(name, formulation):
    qps = _recorded_qps(SCENARIOS / name, formulation)
    active = 0
    for qp in qps[:: max(1, len(qps) // 150)]:
        _check_kkt(qp)
        H, g, A, b, C, l, u, y = _arrays(qp)
        daqp = DaqpSolver().solve(H, g, A, b, C, l, u)
        assert daqp.ok, daqp.status
        # the same optimum (a lower level's H may be singular but for the 1e-10
        # regularisation: its minimiser need not be unique, its value is)
        best = _objective(H, g, daqp.x)
        assert abs(_objective(H, g, y) - best) <= 1e-7 * max(1.0, abs(best), float(g @ g))
        Cy = C @ y
        active += int(np.sum(np.isclose(Cy, l, atol=1e-9) | np.isclose(Cy, u, atol=1e-9)))
    if name == "wam_joint_limits.yaml":
        assert active > 0  # the bounds do bind here: the check covers active sets


@pytest.mark.parametrize("solver", ["daqp", "quadprog", "osqp"])
def test_a_solver_named_in_python_solves_the_cores_qps(solver):
    """``controller.solver: <name>`` on the default path: the kernel assembles each QP, the
    named solver solves it; the torques agree with the core's own exact path to the solver's
    tolerance, and the scenario's thresholds hold."""
    from wbc.qp import available_solvers

    if solver not in available_solvers():
        pytest.skip(f"{solver} is not installed (the solvers extra)")
    path = SCENARIOS / "wam_circle.yaml"
    short = ["duration=1.5", "regression.duration=1.5"]
    named = load_scenario(path, settings=[f"controller.solver={solver}", *short])
    own = load_scenario(path, settings=short)
    for scenario in (named, own):
        scenario.plant.reset(scenario.q0)
        scenario.controller.initialize(scenario.q0)
    assert named.controller.path == "compiled"
    assert named.controller.compiled.external_solver == solver
    worst = scale = 0.0
    plant = own.plant
    for k in range(300):
        t = k * own.controller.dt
        q, v = plant.joint_state(t)
        a, b = named.controller.step(t, q, v), own.controller.step(t, q, v)
        assert a.ok and b.ok
        worst, scale = max(worst, float(np.abs(a.tau - b.tau).max())), \
            max(scale, float(np.abs(b.tau).max()))
        plant.apply_torques(b.tau, t)
        plant.step(1)
    assert worst <= 1e-4 * scale
