"""Singularity-robust damping (`wbc.formulations.base.SingularityDamping`) on the WAM.

At exactly singular configurations (elbow stretched, wrist axes aligned) the damped QPs and OSC
are compared with the closed form in which the lost direction passes entirely to the posture,
and inside the damping band the hierarchical QP with the closed form of its hand-over; near
the singularities, with the limits, the damped and undamped joint accelerations are compared;
just outside the band the results equal the undamped ones; in closed loop the damped controller
recovers its tracking and the undamped one's torque rate is over ten times larger.
"""


import numpy as np
import pytest

from wbc.cases import run_case
from wbc.config import ConfigError, load_scenario
from wbc.controller import Controller
from wbc.formulations import SINGULARITY_THRESHOLD, SingularityDamping, make_formulation
from wbc.formulations.base import spectrum
from wbc.references import FixedOrientation, SetPoint
from wbc.resources import data_root
from wbc.tasks.base import TaskContext
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

SCENARIO = data_root() / "scenarios/wam_singularity.yaml"
#: the elbow angle at which the WAM's elbow offsets (0.045 m, link lengths 0.55 m and 0.3 m)
#: line up: the wrist centre is as far from the shoulder as it gets
Q4_STRETCHED = float(np.arctan(0.045 / 0.55) + np.arctan(0.045 / 0.3))
STRETCHED = np.array([0.0, 1.2, 0.0, Q4_STRETCHED, 0.0, 0.6, 0.0])
#: J6 = 0 aligns the J5 and J7 axes; with q5 = -π/2 the lost rotation (about z5 × z6) is normal
#: to the arm's plane, where the elbow swivel cannot make it up
WRIST = np.array([0.0, 0.6, 0.0, 1.9, -np.pi / 2, 0.0, 0.0])
SINGULAR = {"stretched": STRETCHED, "wrist": WRIST}
OFF = SingularityDamping(0.0)


def wam_stack(limits: bool, posture_target):
    tasks = []
    if limits:
        tasks += [JointLimitsTask("limits", max_acceleration=20.0), TorqueLimitsTask("torques")]
    return tasks + [FramePoseTask("tool", "ee", kp=400.0, kd=40.0, level=1),
                    PostureTask("posture", kp=25.0, target=list(posture_target), level=2)]


def controller(wam, q, formulation: str, damping: SingularityDamping | None = None,
               limits: bool = True, shift=(0.005, 0.0, 0.002)) -> Controller:
    """The WAM stack at q, the tool's target ``shift`` [m] from its pose there."""
    c = Controller(wam, wam_stack(limits, q), make_formulation(formulation,
                                                               singularity=damping), dt=1e-3)
    c.initialize(q)
    wam.update(q, np.zeros(7))
    c.task("tool").set_reference(PoseReference(
        SetPoint(wam.frame_position("ee") + np.asarray(shift)),
        FixedOrientation(wam.frame_rotation("ee").copy())))
    return c


def terms_at(c: Controller, name: str):
    """(A, b) of a task at the model's current state."""
    ctx = TaskContext(c.model, c.layout, 0.0, c.dt, c.model.h.copy())
    term = c.task(name).compute(ctx)
    return term.A, term.b


def gains(wam, J: np.ndarray) -> np.ndarray:
    """Kinematic gains g_i = 1/‖J⁺ u_i‖ of the eigenvectors u_i of J M⁻¹ Jᵀ, ascending."""
    _, U = np.linalg.eigh(J @ wam.M_inv @ J.T)
    return np.sort(1.0 / np.linalg.norm(np.linalg.pinv(J) @ U, axis=0))


def test_the_configurations_are_singular(wam) -> None:
    for q in SINGULAR.values():
        wam.update(q, np.zeros(7))
        sv = np.linalg.svd(wam.frame_jacobian("ee"), compute_uv=False)
        assert sv[-1] < 1e-12 < 0.2 < sv[-2]  # rank 5, one lost direction only
    wam.update(wam.keyframe("ready"), np.zeros(7))
    assert np.linalg.svd(wam.frame_jacobian("ee"), compute_uv=False)[-1] > 0.2


def test_damping_schedule_and_kinematic_gains(wam) -> None:
    """λ² = λ_max² (1 − (g/ε)²) below ε; spectrum's φ = g²/(g² + λ²) with g = 1/‖J⁺u‖, which
    does not change when the inertia is scaled."""
    d = SingularityDamping(0.08, 0.05)
    np.testing.assert_allclose(d.damping_sq(np.array([0.0, 0.04, 0.08, 0.2])),
                               [0.05**2, 0.75 * 0.05**2, 0.0, 0.0])
    with pytest.raises(ValueError):
        SingularityDamping(-0.1)
    with pytest.raises(ValueError):
        SingularityDamping(0.1, 0.0)
    q = STRETCHED.copy()
    q[3] += 0.2  # inside the band, not singular
    wam.update(q, np.zeros(7))
    J = wam.frame_jacobian("ee")
    g = gains(wam, J)
    damping = SingularityDamping()
    spec = spectrum(wam, J, "dynamic", damping)
    assert spec.damped == int(np.sum(g < SINGULARITY_THRESHOLD)) == 1
    lam_sq = damping.damping_sq(g)
    np.testing.assert_allclose(spec.phi[:1], g[:1] ** 2 / (g[:1] ** 2 + lam_sq[:1]), rtol=1e-9)

    class Heavier:  # the same robot with every inertia doubled
        M, M_inv = 2.0 * wam.M, 0.5 * wam.M_inv

    heavy = spectrum(Heavier(), J, "dynamic", damping)
    np.testing.assert_allclose(heavy.phi, spec.phi, rtol=1e-9)
    np.testing.assert_allclose(heavy.mu_sq, 0.5 * spec.mu_sq, rtol=1e-9)  # μ² ∝ σ²
    kin = spectrum(wam, J, "kinematic", damping)  # g = σ(J) there
    sv = np.linalg.svd(J, compute_uv=False)[::-1]
    np.testing.assert_allclose(kin.phi[:1], sv[:1] ** 2 / (sv[:1] ** 2 + damping.damping_sq(
        sv[:1])), rtol=1e-9)


@pytest.mark.parametrize("where", sorted(SINGULAR))
def test_exactly_singular_closed_form(wam, where) -> None:
    """At g = 0 the lost direction u₀ passes entirely to the posture: HQP (M metric) and OSC
    both give the posture's projection into the null space of the 5 tool rows B = U_wᵀ J it
    keeps, v̇ = v̇* + M⁻¹Bᵀ(BM⁻¹Bᵀ)⁻¹(c − B v̇*), c = U_wᵀ b; the weighted QP the minimiser of
    w_t ‖B v̇ − c‖²_{(BM⁻¹Bᵀ)⁻¹} + w_p ‖v̇ − v̇*‖²_M."""
    q, v = SINGULAR[where], np.zeros(7)
    outs = {}
    for form in ("hierarchical", "osc", "weighted"):
        c = controller(wam, q, form, limits=False)
        out = c.step(0.0, q, v)
        assert out.ok and out.solution.damped == 1, (form, out.status)
        outs[form] = out.tau
    J, b = terms_at(c, "tool")
    P, v_star = terms_at(c, "posture")
    assert np.array_equal(P, np.eye(7))
    U = np.linalg.svd(J)[0]
    B, rhs = U[:, :5].T @ J, U[:, :5].T @ b  # the 5 directions the tool keeps
    M, Mi, h = wam.M, wam.M_inv, wam.h
    tau = M @ (v_star + Mi @ B.T @ np.linalg.solve(B @ Mi @ B.T, rhs - B @ v_star)) + h
    scale = np.abs(tau).max()
    np.testing.assert_allclose(outs["hierarchical"], tau, atol=1e-6 * scale, rtol=0)
    np.testing.assert_allclose(outs["osc"], tau, atol=1e-6 * scale, rtol=0)
    w_t, w_p = c.task("tool").weight, c.task("posture").weight
    W = np.linalg.inv(B @ Mi @ B.T)
    H = w_t * B.T @ W @ B + w_p * M
    tau_w = M @ np.linalg.solve(H, w_t * B.T @ W @ rhs + w_p * M @ v_star) + h
    # looser: ProxSuite's tolerance and the 1e-9 relative floor of Λ and M in the weights
    np.testing.assert_allclose(outs["weighted"], tau_w, atol=2e-5 * scale, rtol=0)


def test_near_singular_hierarchical_closed_form(wam) -> None:
    """Inside the band (g₀ = ε/2, φ = ¼) the HQP keeps B = U_wᵀ J exactly and the posture
    level minimises ‖v̇ − v̇*‖²_M w_p + (w_p/μ₀²)(u₀ᵀ(J v̇ − b̂))², b̂ = φ u₀ᵀ b along u₀ (the
    KKT system below); undamped it asks joint accelerations several times larger."""
    q = band_edge(wam, -0.5)
    v = np.zeros(7)
    c = controller(wam, q, "hierarchical", limits=False)
    out = c.step(0.0, q, v)
    assert out.ok and out.solution.damped == 1
    J, b = terms_at(c, "tool")
    _, v_star = terms_at(c, "posture")
    M, Mi, h = wam.M, wam.M_inv, wam.h
    sigma_sq, U = np.linalg.eigh(J @ Mi @ J.T)
    g = 1.0 / np.linalg.norm(np.linalg.pinv(J) @ U, axis=0)
    i0 = int(np.argmin(g))
    np.testing.assert_allclose(g[i0], 0.5 * SINGULARITY_THRESHOLD, rtol=1e-6)
    lam_sq = SingularityDamping().damping_sq(g[i0:i0 + 1])[0]
    phi, mu_sq = g[i0] ** 2 / (g[i0] ** 2 + lam_sq), lam_sq * sigma_sq[i0] / g[i0] ** 2
    u0, Uw = U[:, i0], np.delete(U, i0, axis=1)
    B, rhs = Uw.T @ J, Uw.T @ b
    r0, t0 = u0 @ J, phi * (u0 @ b)
    # KKT: min ½ (v̇ − v̇*)ᵀ M (v̇ − v̇*) + ½ (r0 v̇ − t0)² / μ₀²  s.t.  B v̇ = rhs
    K = np.block([[M + np.outer(r0, r0) / mu_sq, B.T], [B, np.zeros((5, 5))]])
    dv = np.linalg.solve(K, np.concatenate([M @ v_star + r0 * t0 / mu_sq, rhs]))[:7]
    tau = M @ dv + h
    np.testing.assert_allclose(out.tau, tau, atol=1e-6 * np.abs(tau).max(), rtol=0)
    undamped = controller(wam, q, "hierarchical", OFF, limits=False).step(0.0, q, v).tau
    assert np.linalg.norm(Mi @ (undamped - h)) > 2 * np.linalg.norm(dv)


@pytest.mark.parametrize("where", sorted(SINGULAR))
@pytest.mark.parametrize("form", ["weighted", "hierarchical", "osc"])
def test_at_and_near_singular_within_limits(wam, where, form) -> None:
    """With the joint limits (|q̈| ≤ 20 rad/s²) and torque limits, 5 mm from the target: at the
    singular configuration and 0.01 rad from it (J4 or J6), finite torques within the limits
    (OSC: none clipped) and damping active. Near it, undamped, the exact solution's joint
    accelerations (∝ 1/σ) pin three or four joints at ±20 rad/s² (QPs) or reach hundreds of
    rad/s² (OSC); damped no joint reaches the bound and |q̈| is under a tenth of that.
    (At g = 0 exactly both coincide: the lost direction is simply unreachable.)"""
    joint = {"stretched": 3, "wrist": 5}[where]
    for offset in (0.0, 0.01):
        q = SINGULAR[where].copy()
        q[joint] += offset
        v = np.zeros(7)
        out = controller(wam, q, form).step(0.0, q, v)
        assert out.ok and out.solution.damped >= 1, out.status
        assert np.all(np.isfinite(out.tau))
        assert np.all(out.tau <= wam.tau_max + 1e-9) and np.all(out.tau >= wam.tau_min - 1e-9)
        assert out.solution.clipped == 0
        dv = wam.M_inv @ (out.tau - wam.h)
        assert np.all(np.abs(dv) < 19.99)
    undamped = controller(wam, q, form, OFF).step(0.0, q, v)
    dv_undamped = wam.M_inv @ (undamped.tau - wam.h)
    assert np.sum(np.abs(dv_undamped) > 19.99) >= 2
    assert np.linalg.norm(dv) < 0.1 * np.linalg.norm(dv_undamped)


def band_edge(wam, side: float) -> np.ndarray:
    """The stretched arm bent until its smallest g is ε (1 + side) (bisection on q4)."""
    lo, hi = Q4_STRETCHED + 0.05, Q4_STRETCHED + 1.2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        q = STRETCHED.copy()
        q[3] = mid
        wam.update(q, np.zeros(7))
        lo, hi = (mid, hi) if gains(wam, wam.frame_jacobian("ee"))[0] < SINGULARITY_THRESHOLD * (
            1.0 + side) else (lo, mid)
    q = STRETCHED.copy()
    q[3] = hi
    return q


@pytest.mark.parametrize("form", ["weighted", "hierarchical", "osc"])
def test_at_the_band_edge(wam, form) -> None:
    """Just outside the band nothing is damped and the torques equal the undamped ones to
    round-off (the same computation: bit-identical here, but the QP back end may differ at
    1e-14 between runs), also at `ready`; just inside one direction is damped and they move by
    less than 1e-3 of their size (continuity at ε)."""
    v = np.zeros(7)
    for q in (band_edge(wam, 1e-4), wam.keyframe("ready")):
        out = controller(wam, q, form).step(0.0, q, v)
        undamped = controller(wam, q, form, OFF).step(0.0, q, v).tau
        assert out.ok and out.solution.damped == 0
        np.testing.assert_allclose(out.tau, undamped, atol=1e-12 * np.abs(undamped).max(),
                                   rtol=0)
    q = band_edge(wam, -1e-4)
    out = controller(wam, q, form).step(0.0, q, v)
    undamped = controller(wam, q, form, OFF).step(0.0, q, v).tau
    assert out.ok and out.solution.damped == 1
    change = np.abs(out.tau - undamped).max() / np.abs(undamped).max()
    assert 1e-9 < change < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("variant", [None, "wrist"])
def test_closed_loop_recovers_and_the_undamped_controller_does_not(variant) -> None:
    """wam_singularity: the damped run holds its thresholds (tracking after the singularity,
    torque rate); the undamped run on the same references has a torque rate over 10 times
    larger."""
    damped = run_case(SCENARIO, variant).result
    failed = [c.expectation.metric for c in damped.checks if not c.passed]
    assert not failed, failed
    undamped = run_case(SCENARIO, variant,
                        settings=["controller.singularity_threshold=0"]).result
    rate = "torques.rate_max_Nm_per_s"
    assert undamped.metrics[rate] > 10 * damped.metrics[rate]


def test_controller_keys() -> None:
    sc = load_scenario(SCENARIO, settings=["controller.singularity_threshold=0.1",
                                           "controller.singularity_damping=0.05"])
    assert sc.controller.formulation.singularity == SingularityDamping(0.1, 0.05)
    assert load_scenario(SCENARIO, "osc").controller.formulation.singularity == \
        SingularityDamping()
    for bad in ("controller.singularity_threshold=-1", "controller.singularity_damping=0"):
        with pytest.raises(ConfigError):
            load_scenario(SCENARIO, settings=[bad])
