"""External-force estimation against closed forms and MuJoCo: the static estimate at rest and the
generalised-momentum observer in motion (first-order response, exact steady state)."""


import numpy as np
import pinocchio as pin
import pytest

from wbc.estimation import MomentumObserver, static_external_wrench, wrench_from_joint_torque
from wbc.mjcf import load_robot_model
from wbc.resources import data_root
from wbc.sim import Disturbance, Plant

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
WAM = ROOT / "robots/wam/wam.xml"


def test_static_estimate_exact_at_rest():
    model = load_robot_model(WAM)
    q = model.keyframe("ready")
    model.update(q, np.zeros(model.nv))
    F_ext = np.array([10.0, -20.0, 30.0, 0.0, 0.0, 0.0])
    J = model.frame_jacobian("tool_tip")
    tau = model.g - J.T @ F_ext          # statics: τ + Jᵀ F_ext = g
    np.testing.assert_allclose(static_external_wrench(model, "tool_tip", tau), F_ext,
                               atol=1e-9)


def test_wrench_from_joint_torque_least_squares():
    model = load_robot_model(WAM)
    model.update(model.keyframe("ready"), np.zeros(model.nv))
    J = model.frame_jacobian("ee")
    F = np.array([5.0, -5.0, 10.0, 0.5, 0.5, 0.2])
    np.testing.assert_allclose(wrench_from_joint_torque(J, J.T @ F, damping=0.0), F, atol=1e-9)


def test_coriolis_matrix_property():
    """Ṁ − 2C is skew-symmetric (the property the observer relies on: Ṁ = C + Cᵀ)."""
    model = load_robot_model(WAM)
    rng = np.random.default_rng(0)
    q = model.keyframe("ready") + 0.1 * rng.standard_normal(7)
    v = rng.standard_normal(7)
    data = model.pin_model.createData()
    C = pin.computeCoriolisMatrix(model.pin_model, data, q, v)
    eps = 1e-7

    def M(qq):
        m = pin.crba(model.pin_model, model.pin_model.createData(), qq)
        return np.triu(m) + np.triu(m, 1).T

    Mdot = (M(q + eps * v) - M(q - eps * v)) / (2 * eps)
    np.testing.assert_allclose(Mdot, C + C.T, atol=1e-6)


def test_observer_first_order_response_in_motion():
    """A step of τ_ext = Jᵀ F during free motion: r follows 1 − e^(−K_O t); steady state exact."""
    model = load_robot_model(WAM)
    plant = Plant(ROOT / "robots/wam/scene.xml", model)
    q0 = model.keyframe("ready")
    plant.reset(q0, 0.3 * np.array([0.3, -0.2, 0.4, 0.5, -0.3, 0.6, 0.2]))
    F = np.array([0.0, 4.0, -2.0])
    t_on = 0.1
    plant.disturbances = [Disturbance("wam_tool", t_on, 10.0, tuple(F))]
    K = 100.0
    obs = MomentumObserver(model, K)
    dt = plant.timestep
    tau = np.zeros(7)
    est = []
    for k in range(300):
        q, v = plant.joint_state()
        model.update(q, v)
        r = obs.update(q, v, tau, dt)          # τ applied over the last interval
        est.append((k * dt, wrench_from_joint_torque(model.frame_jacobian("tool_tip"), r)[:3]))
        assert plant.data.nefc == 0           # no joint-limit constraint: τ_ext is the force
        tau = model.g.copy()                  # gravity compensation: the arm coasts (Coriolis)
        plant.apply_torques(tau)
        plant.step()
    times = np.array([t for t, _ in est])
    F_hat = np.array([f for _, f in est])
    before = times < t_on
    assert np.abs(F_hat[before]).max() < 0.05            # no force: r ≈ 0 in motion
    # first-order response: after τ = 1/K the estimate is at 1 − 1/e of the step
    i = np.searchsorted(times, t_on + 1.0 / K)
    frac = F_hat[i] @ F / (F @ F)
    assert abs(frac - (1 - np.exp(-1.0))) < 0.05
    late = times > t_on + 10.0 / K
    err = np.linalg.norm(F_hat[late] - F, axis=1) / np.linalg.norm(F)
    assert err.max() < 0.02               # O(dt) error of the rectangle-rule integral


def test_observer_takes_the_models_joint_friction_out():
    """A plant with joint friction (MuJoCo's damping b and frictionloss τ_c) and no external
    force, coasting under gravity compensation: the observer on a model that knows b and τ_c
    reads ~0; on the frictionless model it reads the friction, ≈ b v + τ_c sgn(v) per joint."""
    model = load_robot_model(WAM)
    b, tau_c = 0.4, 0.6
    plant = Plant(ROOT / "robots/wam/scene.xml", model, joint_damping=b, joint_friction=tau_c)
    q0 = model.keyframe("ready")
    plant.reset(q0, np.array([0.5, -0.4, 0.6, 0.7, -0.8, 0.9, 0.6]))
    names = model.joint_names
    knowing = model.with_parameters({}, {n: (b, tau_c) for n in names})
    observers = {"frictionless": MomentumObserver(model, 100.0),
                 "knowing": MomentumObserver(knowing, 100.0)}
    dt, tau = plant.timestep, np.zeros(7)
    residual = {name: [] for name in observers}
    moving = []
    for _ in range(150):
        q, v = plant.joint_state()
        model.update(q, v)
        for name, obs in observers.items():
            residual[name].append(obs.update(q, v, tau, dt))
        moving.append(np.abs(v) > 0.05)
        tau = model.g.copy()
        plant.apply_torques(tau)
        plant.step()
    late = slice(60, None)  # 10 observer time constants after the start
    r_know = np.array(residual["knowing"])[late]
    r_none = np.array(residual["frictionless"])[late]
    mask = np.array(moving)[late]  # joints sliding (sgn(v) defined): where τ_c acts as modelled
    assert np.abs(r_know[mask]).max() < 0.05 * tau_c
    assert np.abs(r_none[mask]).min() > 0.5 * tau_c  # without it, friction reads as a force


def test_static_window_averages_and_is_checked():
    """``static_window_s``: the static estimate is the mean over the window, judged only where
    the whole window is at rest (on the noisy hold, 0.6 % against 10.8 % per sample); a
    negative window is refused, naming the key."""
    from wbc.config import ConfigError, load_scenario
    from wbc.resources import data_root

    hold = data_root() / "scenarios" / "wam_force_estimation_hold.yaml"
    with pytest.raises(ConfigError, match="static_window_s"):
        load_scenario(hold, settings=["metrics=[{type: wrench_estimation, frame: tool_tip, "
                                      "static_window_s: -1}]"])
    from wbc.cases import run_case

    windowed = run_case(hold, "links_1.1_identified_noisy", duration=2.0).result.metrics
    single = run_case(hold, "links_1.1_identified_noisy", duration=2.0, settings=[
        "metrics=[{type: wrench_estimation, frame: tool_tip, name: est, gain: 200.0, "
        "rest_speed: 0.002, settle_s: 0.05}]"]).result.metrics
    assert windowed["est.static_rel_error_max"] < 0.02 < single["est.static_rel_error_max"]
    assert windowed["est.rest_samples"] < single["est.rest_samples"]
