"""The seeds' worked examples: the RP arm's closed-form dynamics, the 2-link arm on a wall, and
external-force estimation on the WAM (examples 1 and 3, and the RP-arm M, V, G)."""

import mujoco
import numpy as np
import yaml
from conftest import ROBOTS, ROOT

from wbc.mjcf import load_robot_model
from wbc.opspace import estimate_applied_wrench, static_torques


def christoffel_coriolis(M_of_q, q: np.ndarray, dq: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """V(q, q̇) = Σ_jk b_ijk q̇_j q̇_k, b_ijk = ½ (∂m_ij/∂q_k + ∂m_ik/∂q_j − ∂m_jk/∂q_i)."""
    n = q.size
    dM = np.zeros((n, n, n))  # dM[:, :, k] = ∂M/∂q_k
    for k in range(n):
        e = np.zeros(n)
        e[k] = eps
        dM[:, :, k] = (M_of_q(q + e) - M_of_q(q - e)) / (2 * eps)
    b = np.zeros((n, n, n))
    for i in range(n):
        for j in range(n):
            for k in range(n):
                b[i, j, k] = 0.5 * (dM[i, j, k] + dM[i, k, j] - dM[j, k, i])
    return np.einsum("ijk,j,k->i", b, dq, dq)


def test_rp_arm_matches_the_seed_closed_forms() -> None:
    """M = [[m1 l1² + I1 + m2 d2² + I2, 0], [0, m2]], V = [2 m2 d2 θ̇ ḋ2, −m2 d2 θ̇²],
    G = [(m1 l1 + m2 d2) g cos θ, m2 g sin θ] (seed 000, the revolute-prismatic arm)."""
    p = yaml.safe_load((ROOT / "robots/rp_arm/params.yaml").read_text())
    model = load_robot_model(ROBOTS["rp_arm"])
    rng = np.random.default_rng(0)

    def M_model(q):
        model.update(q, np.zeros(2))
        return model.M.copy()

    for _ in range(20):
        q = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.2, 0.9)])
        dq = rng.uniform(-2, 2, 2)
        th, d2 = q
        M = np.array([[p["m1"] * p["l1"] ** 2 + p["I1"] + p["m2"] * d2**2 + p["I2"], 0.0],
                      [0.0, p["m2"]]])
        V = np.array([2 * p["m2"] * d2 * dq[0] * dq[1], -p["m2"] * d2 * dq[0] ** 2])
        G = np.array([(p["m1"] * p["l1"] + p["m2"] * d2) * p["g"] * np.cos(th),
                      p["m2"] * p["g"] * np.sin(th)])
        model.update(q, dq)
        np.testing.assert_allclose(model.M, M, atol=1e-12)
        np.testing.assert_allclose(model.g, G, atol=1e-12)
        np.testing.assert_allclose(model.h - model.g, V, atol=1e-12)
        # and the Christoffel-symbol construction of V from M(q) alone
        np.testing.assert_allclose(christoffel_coriolis(M_model, q, dq), V, atol=1e-6)


def test_two_link_pushes_the_wall_with_jacobian_transpose_torques() -> None:
    """Example 1: τ = Jᵀ [F, 0]ᵀ equals the closed form, and held in MuJoCo against the wall it
    produces a contact force F within 1 %."""
    model = load_robot_model(ROBOTS["two_link"])
    q = model.keyframe("wall")
    model.update(q, np.zeros(2))
    l1 = l2 = 0.5
    F = 10.0
    J = model.frame_jacobian("ee")[:2]
    tau = static_torques(J, np.array([F, 0.0]))
    s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
    np.testing.assert_allclose(tau, [-F * (l1 * s1 + l2 * s12), -F * l2 * s12], atol=1e-12)

    mj = mujoco.MjModel.from_xml_path(str(ROOT / "robots/two_link/scene_wall.xml"))
    data = mujoco.MjData(mj)
    data.qpos[:] = q
    data.ctrl[:] = tau
    for _ in range(2000):
        mujoco.mj_step(mj, data)
    force = np.zeros(6)
    total = np.zeros(3)
    for i in range(data.ncon):
        mujoco.mj_contactForce(mj, data, i, force)
        frame = data.contact[i].frame.reshape(3, 3)
        total += frame.T @ force[:3]
    assert data.ncon >= 1
    assert np.linalg.norm(data.qvel) < 1e-6  # static equilibrium
    assert abs(abs(total[0]) - F) <= 0.01 * F
    assert abs(total[1]) <= 0.01 * F


def test_wam_external_wrench_is_recovered_from_joint_torques() -> None:
    """Example 3: a known wrench on the tool flange in MuJoCo, the arm held still by
    τ = g − Jᵀ W: F = (J Jᵀ)⁻¹ J (τ − g) recovers the wrench the arm applies (−W) within 1 %."""
    model = load_robot_model(ROBOTS["wam"])
    mj = mujoco.MjModel.from_xml_path(str(ROOT / "robots/wam/scene.xml"))
    data = mujoco.MjData(mj)
    q = model.keyframe("ready")
    model.update(q, np.zeros(7))
    J = model.frame_jacobian("ee")
    W = np.array([12.0, -8.0, 15.0, 0.8, -0.5, 0.3])  # on the robot, at the ee origin
    body = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, "wam_link7")
    data.qpos[:] = q
    mujoco.mj_forward(mj, data)
    ee = model.frame_position("ee")
    tau_cmd = model.g - static_torques(J, W)
    for _ in range(500):
        data.xfrc_applied[body, :3] = W[:3]
        # xfrc_applied acts at the body's CoM: move the moment from the ee origin there
        data.xfrc_applied[body, 3:] = W[3:] + np.cross(ee - data.xipos[body], W[:3])
        data.ctrl[:] = tau_cmd
        mujoco.mj_step(mj, data)
    assert np.abs(data.qpos - q).max() < 1e-6  # still at rest
    tau_measured = np.array([data.sensor(f"tau_wam_j{i}").data[0] for i in range(1, 8)])
    model.update(data.qpos.copy(), np.zeros(7))
    estimate = estimate_applied_wrench(model.frame_jacobian("ee"), tau_measured, model.g)
    np.testing.assert_allclose(estimate, -W, atol=0.01 * np.linalg.norm(W))
