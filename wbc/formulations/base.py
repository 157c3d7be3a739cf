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

A task may fix its own metric (``Task.residual_metric``: ``"kinematic"`` for a term whose rows
carry their own weights, `wbc.tasks.limit_margin`), whatever the formulation's. Such a task is
not damped near singularities (below): its rows' scale is a weight, not a kinematic gain.

Characteristic length (``Task.characteristic_length`` L [m], on the frame tasks). Λ is the
kinetic-energy metric, invariant under a change of task coordinates: scaling the angular rows
by L changes nothing. On the WAM's tool at `ready` the mean diagonal of Λ's rotational block
[kg m²] is about 1/230 of its linear block's [kg], so per unit² an orientation error costs
1/230 of a position error, and when a limit forces a compromise the QP gives up orientation
first. For a term with both linear rows ℓ and angular rows a, with the weight
W₀ the metric gives it (Λ, or W_λ where the singularity damping below acts, or I for the
kinematic metric),

    s² = max(1, L² · mean_{i∈ℓ} (W₀)_ii / mean_{i∈a} (W₀)_ii),    W ← S W S,
    S = diag(1 on ℓ, s on a):

an orientation error θ then costs on average at least what a position error L θ does (an
average over the axes: at `ready` the flange's roll, Λ ≈ 5e-4 kg m² against a mean of 0.012,
stays about 25 times cheaper than L θ at L = 0.1 m; a floor per direction, W_aa ⪰ L² m̄ I, would
not leave it so). S
multiplies the residual's angular part only, so where the task is met exactly (a
hierarchy's level with no limit active, or OSC, which has no compromise to share) nothing
changes: the M-metric equivalence of the hierarchy with OSC holds; in the weighted QP it moves
the O(1/w) leak of the lower tasks out of the orientation (`length_scale`).

Singularity-robust damping (``SingularityDamping``, on by default). For a task on v̇ with
rows A_v (its v̇ columns), let G = A_v M⁻¹ A_vᵀ = U diag(σ²) Uᵀ (Λ = G⁻¹) and, for each
direction u_i, its kinematic gain

    g_i = (u_iᵀ (A_v A_vᵀ)⁻¹ u_i)^(−½) = 1 / ‖A_v⁺ u_i‖   [m/rad along linear directions, 1 along
                                                          angular ones]:

the task acceleration along u_i per unit (Euclidean) joint acceleration, for the smallest
joint acceleration that gives it alone. It equals σ_i for the kinematic metric
(G = A_v A_vᵀ: the Jacobian's singular values), does not depend on the link masses, and goes
to 0 exactly where A_v loses rank (the stretched elbow, J6 = 0 with the wrist axes aligned):
there the exact solution asks a joint acceleration growing as 1/σ_i along u_i, and the torque
and acceleration limits turn it into bang-bang torques. (σ_i itself is a poor detector: the
WAM's light wrist keeps it above 0.2 kg^-½ until 0.05 rad before the wrist singularity, while its
joints already run into their velocity limits.) Each direction with g_i below ε gets the damping
of Chiaverini's variable-damping DLS, per singular value as in Maciejewski and Klein's
numerical filtering,

    λ_i² = λ_max² (1 − (g_i/ε)²)  if g_i < ε,  else 0;       φ_i = g_i² / (g_i² + λ_i²) ∈ [0, 1],

i.e. μ_i² = λ_i² σ_i² / g_i² in the units of σ², φ_i = σ_i² / (σ_i² + μ_i²), and the task's
cost ‖A x − b‖²_Λ becomes ‖A x − b̂‖²_{W_λ} with

    b̂ = b − U (I − Φ) Uᵀ (b − A x_ref),    W_λ = U diag(φ_i / σ_i²) Uᵀ = U diag(1/(σ_i² + μ_i²)) Uᵀ

(W_λ = U Φ Uᵀ for the kinematic metric). Alone, its minimiser is the damped-least-squares
solution about the reference x_ref: with y = Lᵀ v̇ (M = L Lᵀ) and v_i the right singular
vectors of A_v L⁻ᵀ, minimising (σ_i y_i − u_iᵀ b)² + μ_i² (y_i − y_ref,i)² along each v_i gives

    y_i = y_ref,i + φ_i γ_i / σ_i,   γ_i = u_iᵀ (b − A x_ref),

whose correction φ_i / σ_i = σ_i / (σ_i² + μ_i²) vanishes with g_i instead of growing as
1/σ_i. The reference is what the lower priorities want: in the weighted QP the unconstrained
minimiser of the levels below (`wbc.formulations.weighted`); in the hierarchical QP the
level's starting point, the damped directions being handed to the level below
(`wbc.formulations.hierarchical`). The weight along u_i falls with φ_i, so a direction the
task has lost its authority over passes continuously to the lower tasks. Where every g_i ≥ ε
nothing changes (b̂ = b, W_λ = Λ); tasks touching contact forces are not damped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.linalg import lapack

from wbc.linalg import spd_inverse
from wbc.model import RobotModel
from wbc.tasks.base import LinearTerm, Task, VariableLayout

Metric = Literal["dynamic", "kinematic"]

#: relative Tikhonov term added to every Hessian so that each QP is strictly convex
HESSIAN_REGULARIZATION = 1e-10
#: default threshold ε of `SingularityDamping` [m/rad, the units of g]. On the WAM's tool task
#: (smallest g = 0.21 at ``ready``, ≥ 0.15 within ±0.3 rad of it) damping starts about 0.5 rad
#: before the stretched elbow and 0.4 rad before the wrist singularity (g ≈ 0.155 Δq₄ and
#: ≈ 0.2 q₆ there); wam_singularity.yaml shows the effect of the choice.
SINGULARITY_THRESHOLD = 0.08
#: a direction whose damping would give κ = φ/(1 − φ) = g²/λ² above this keeps its full
#: priority (φ ≥ 1 − 1e-6): spares the QPs the near-infinite weights of the hand-over just
#: below ε
MAX_PRIORITY_RATIO = 1e6


@dataclass(frozen=True)
class SingularityDamping:
    """Adaptive damped least squares near singular configurations (see the module docstring).

    ``threshold`` ε ≥ 0 (0 switches damping off) and ``max_damping`` λ_max > 0 (default ε), in
    the units of the kinematic gains g: m/rad along a task's linear directions, 1 along its
    angular ones. With λ_max = ε, φ = (g/ε)² below ε.
    """

    threshold: float = SINGULARITY_THRESHOLD
    max_damping: float | None = None

    def __post_init__(self) -> None:
        if not self.threshold >= 0.0:
            raise ValueError(f"singularity threshold must be >= 0, got {self.threshold}")
        if self.max_damping is not None and not self.max_damping > 0.0:
            raise ValueError(f"singularity damping must be > 0, got {self.max_damping}")

    def damping_sq(self, g: np.ndarray) -> np.ndarray:
        """λ_i² = λ_max² (1 − (g_i/ε)²) for g_i < ε, else 0."""
        if self.threshold == 0.0:
            return np.zeros_like(g)
        lam_max = self.threshold if self.max_damping is None else self.max_damping
        return lam_max**2 * np.clip(1.0 - (g / self.threshold) ** 2, 0.0, None)


@dataclass
class Spectrum:
    """A task's directions u_i (columns of U) in order of increasing kinematic gain g_i, with
    σ_i² (eigenvalues of A_v M⁻¹ A_vᵀ, or of A_v A_vᵀ for the kinematic metric), φ_i and the
    damping μ_i² = λ_i² σ_i² / g_i²; the first ``damped`` directions are damped, φ_i = 1 and
    μ_i² = 0 for the others (module docstring)."""

    U: np.ndarray
    sigma_sq: np.ndarray
    phi: np.ndarray
    mu_sq: np.ndarray
    damped: int

    def damped_inertia(self) -> np.ndarray:
        """W_λ = U diag(φ_i / (σ_i² + δ)) Uᵀ (δ as in `residual_weight`)."""
        W = (self.U * (self.phi / (self.sigma_sq + _floor(self.sigma_sq)))) @ self.U.T
        return 0.5 * (W + W.T)


def spectrum(model: RobotModel, Av: np.ndarray, metric: Metric,
             damping: SingularityDamping) -> Spectrum | None:
    """The `Spectrum` of the rows Av (on v̇; m ≥ 1 rows), or None when nothing is damped.

    With A_v A_vᵀ = W diag(κ) Wᵀ: g_i = (Σ_k (w_kᵀ u_i)² / κ_k)^(−½), and g_i ≥ √κ₁, so
    that a task with κ₁ > ε² is not damped and costs one Cholesky factorisation.
    Eigenvalues κ_k ≤ 1e-12 mean(κ) (round-off at a singular configuration) count as zero.
    """
    m = Av.shape[0]
    if damping.threshold == 0.0:
        return None
    K = Av @ Av.T
    if lapack.dpotrf(K - damping.threshold**2 * np.eye(m), clean=0)[1] == 0:
        return None  # A_v A_vᵀ − ε² I positive definite: κ₁ > ε², every g_i > ε
    kappa, Wk = _eigh(K)
    if metric == "dynamic":
        sigma_sq, U = _eigh(Av @ model.M_inv @ Av.T)
    else:
        sigma_sq, U = kappa, Wk
    tiny = 1e-12 * float(kappa.sum()) / m + 1e-300
    inv_g_sq = ((Wk.T @ U) ** 2 / np.maximum(kappa, tiny)[:, None]).sum(axis=0)
    order = np.argsort(inv_g_sq, kind="stable")[::-1]  # g_i = inv_g_sq^(−½) ascending
    inv_g_sq, sigma_sq, U = inv_g_sq[order], sigma_sq[order], U[:, order]
    g_sq = 1.0 / inv_g_sq
    lam_sq = damping.damping_sq(np.sqrt(g_sq))
    damped = lam_sq * MAX_PRIORITY_RATIO > g_sq  # a prefix: κ = g²/λ² grows with g
    d = int(np.sum(damped))
    if d == 0:
        return None
    phi, mu_sq = np.ones(m), np.zeros(m)
    phi[:d] = g_sq[:d] / (g_sq[:d] + lam_sq[:d])
    if metric == "dynamic":  # σ²/g² ≥ 1/λ_max(M) ≥ 1/tr(M) (Cauchy–Schwarz): a round-off floor
        mu_sq[:d] = lam_sq[:d] * np.maximum(sigma_sq[:d] * inv_g_sq[:d],
                                            1.0 / float(np.trace(model.M)))
    else:  # σ = g
        mu_sq[:d] = lam_sq[:d]
    return Spectrum(U, sigma_sq, phi, mu_sq, d)


def _eigh(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ascending eigenvalues (clipped at 0) and eigenvectors of the symmetric S (dsyevd)."""
    w, V, info = lapack.dsyevd(0.5 * (S + S.T), compute_v=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"eigendecomposition failed (dsyevd info {info})")
    return np.maximum(w, 0.0), V


@dataclass
class TaskCost:
    """One equality task as the cost weight · ½ ‖A x − b‖²_W (W None: the identity).

    ``kept`` are the rows (in x) whose result a hierarchical QP freezes: all of A when nothing
    is damped, U_wᵀ A (the undamped directions) otherwise; ``damped`` are the rows U_dᵀ A of
    the damped directions with their targets U_dᵀ b̂ and damping μ² (empty when undamped).
    """

    A: np.ndarray
    b: np.ndarray
    W: np.ndarray | None
    weight: float
    kept: np.ndarray
    damped: np.ndarray
    damped_b: np.ndarray
    damped_mu_sq: np.ndarray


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
    #: task-space directions damped at this step (`SingularityDamping`), over all tasks
    damped: int = 0
    #: the second attempts made inside the solve, in order: ``solver_retry`` and
    #: ``solver_fallback`` (`wbc.qp.QPResult.fallbacks`), ``pinned_retry`` (a hierarchy level
    #: solved again without its pinned rows, `wbc.formulations.hierarchical`)
    fallbacks: list[str] = field(default_factory=list)


def infeasible(status: str, terms: StackTerms, layout: VariableLayout,
               fallbacks: list[str] | tuple[str, ...] = ()) -> Solution:
    """A failed Solution whose status names the conflicting hard constraints."""
    from wbc.formulations.diagnosis import describe, diagnose

    conflicts = diagnose([(task.name, term) for task, term in terms.hard], layout.n)
    return Solution(tau=None, x=None, ok=False, status=f"{status}; {describe(conflicts)}",
                    conflicts=conflicts, fallbacks=list(fallbacks))


class Formulation:
    name = "abstract"

    def __init__(self, metric: Metric = "dynamic",
                 singularity: SingularityDamping | None = None) -> None:
        if metric not in ("dynamic", "kinematic"):
            raise ValueError(f"metric must be 'dynamic' or 'kinematic', got {metric!r}")
        self.metric = metric
        self.singularity = SingularityDamping() if singularity is None else singularity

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


def _touches_forces(layout: VariableLayout, A: np.ndarray) -> bool:
    return bool(layout.nf and np.any(A[:, layout.forces]))


def _floor(sigma_sq: np.ndarray) -> float:
    """δ = 1e-9 mean(σ_i²) + 1e-12: keeps Λ = (A M⁻¹ Aᵀ + δ I)⁻¹ finite when A loses rank."""
    return 1e-9 * float(np.sum(sigma_sq)) / max(sigma_sq.shape[0], 1) + 1e-12


def residual_weight(model: RobotModel, layout: VariableLayout, A: np.ndarray,
                    metric: Metric) -> np.ndarray | None:
    """The weight W of ‖A x − b‖²_W (None for the identity), per the module docstring."""
    if metric == "kinematic" or _touches_forces(layout, A):
        return None
    Av = A[:, layout.dv]
    inv_lam = Av @ model.M_inv @ Av.T
    inv_lam += _floor(np.diagonal(inv_lam)) * np.eye(inv_lam.shape[0])
    return spd_inverse(inv_lam)


def length_scale(task: Task, diagonal: np.ndarray | None
                 ) -> tuple[np.ndarray, float] | None:
    """(angular rows, s) of the characteristic length (module docstring), or None when s = 1.

    ``diagonal``: the diagonal of W₀ (None: the identity, the kinematic metric); near a
    singularity the damped W_λ's, whose damped directions weigh less, not the undamped Λ's,
    which grows without bound there.
    """
    length = task.characteristic_length
    if not length > 0.0:
        return None
    angular = task.angular_rows()
    if angular is None or angular.all() or not angular.any():
        return None
    ratio = 1.0 if diagonal is None else (
        float(np.mean(diagonal[~angular])) / float(np.mean(diagonal[angular])))
    s_sq = length * length * ratio
    return (angular, math.sqrt(s_sq)) if s_sq > 1.0 else None


def _scaled(W: np.ndarray | None, scale: tuple[np.ndarray, float] | None
            ) -> np.ndarray | None:
    """S W S with S = diag(1, s on the angular rows) (W None: the identity)."""
    if scale is None:
        return W
    angular, s = scale
    S = np.where(angular, s, 1.0)
    return np.diag(S * S) if W is None else W * S[:, None] * S[None, :]


def task_metric(task: Task, metric: Metric) -> Metric:
    """The metric of the task's residual: its own ``residual_metric``, else the formulation's."""
    return task.residual_metric or metric


def task_cost(model: RobotModel, layout: VariableLayout, task: Task, term: LinearTerm,
              metric: Metric, damping: SingularityDamping,
              x0: np.ndarray | None = None) -> TaskCost:
    """The cost of an equality task with its singularity damping (module docstring).

    b̂ and W_λ damp the directions with g_i < ε, about the reference ``x0`` (default 0).
    Undamped, W is `residual_weight`'s: Λ (dynamic metric) or the identity (None). Either is
    then scaled by the task's characteristic length (`length_scale`).
    """
    metric = task_metric(task, metric)
    A, b = term.A, term.b
    empty = np.zeros((0, A.shape[1]))
    spec = None
    if np.any(A) and not _touches_forces(layout, A) and task.residual_metric is None:
        spec = spectrum(model, A[:, layout.dv], metric, damping)  # (switched off: A = 0)
    if spec is None:
        W = residual_weight(model, layout, A, metric)
        if not _touches_forces(layout, A):
            W = _scaled(W, length_scale(task, None if W is None else np.diagonal(W)))
        return TaskCost(A, b, W, task.weight, A, empty, np.zeros(0), np.zeros(0))
    U, d, phi = spec.U, spec.damped, spec.phi
    residual = b if x0 is None else b - A @ x0
    b_hat = b - U @ ((1.0 - phi) * (U.T @ residual))
    if metric == "dynamic":
        W = spec.damped_inertia()
        W = _scaled(W, length_scale(task, np.diagonal(W)))
    else:
        W = _scaled((U * phi) @ U.T, length_scale(task, None))  # U Φ Uᵀ kinematic
    rows = U.T @ A
    return TaskCost(A, b_hat, W, task.weight, rows[d:], rows[:d], U[:, :d].T @ b_hat,
                    spec.mu_sq[:d])


def least_squares_cost(A: np.ndarray, b: np.ndarray, W: np.ndarray | None,
                       weight: float) -> tuple[np.ndarray, np.ndarray]:
    """(H, g) of weight · ½‖A x − b‖²_W = ½ xᵀ H x + gᵀ x + const."""
    WA = A if W is None else W @ A
    return weight * (A.T @ WA), -weight * (WA.T @ b)


def regularize(H: np.ndarray) -> np.ndarray:
    scale = max(float(np.max(np.abs(np.diag(H)))) if H.size else 1.0, 1.0)
    return H + HESSIAN_REGULARIZATION * scale * np.eye(H.shape[0])
