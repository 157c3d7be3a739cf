"""RobotModel against MuJoCo's own dynamics, finite differences and the published WAM figures."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import ROBOTS

from wbc.mjcf import _from_mujoco_metadata, load_robot_model
from wbc.model import ModelError, RobotModel


def random_state(model: RobotModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lo = np.where(np.isfinite(model.q_min), model.q_min, -np.pi)
    hi = np.where(np.isfinite(model.q_max), model.q_max, np.pi)
    return rng.uniform(lo, hi), rng.uniform(-2.0, 2.0, model.nv)


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_dynamics_match_mujoco(robot: str) -> None:
    """M, h and g equal MuJoCo's mj_fullM and qfrc_bias on 50 random states (rel. 1e-9)."""
    model = load_robot_model(ROBOTS[robot])
    mj = mujoco.MjModel.from_xml_path(str(ROBOTS[robot]))
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(7)
    M_mj = np.zeros((mj.nv, mj.nv))
    for _ in range(50):
        q, v = random_state(model, rng)
        model.update(q, v)
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_forward(mj, data)
        mujoco.mj_fullM(mj, data, M_mj)
        h_mj = data.qfrc_bias.copy()
        data.qvel[:] = 0.0
        mujoco.mj_forward(mj, data)
        g_mj = data.qfrc_bias.copy()
        assert np.linalg.norm(model.M - M_mj) <= 1e-9 * np.linalg.norm(M_mj)
        assert np.linalg.norm(model.h - h_mj) <= 1e-9 * max(np.linalg.norm(h_mj), 1.0)
        assert np.linalg.norm(model.g - g_mj) <= 1e-9 * max(np.linalg.norm(g_mj), 1.0)


def test_metadata(wam: RobotModel) -> None:
    assert wam.base_kind == "fixed" and wam.na == wam.nv == 7
    np.testing.assert_allclose(wam.tau_max, [82.1, 109.5, 65.2, 31.2, 12.4, 12.4, 2.2])
    np.testing.assert_allclose(wam.q_min, [-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0])
    assert {"ft_force", "ft_torque"} <= set(wam.sensors)
    assert wam.sensors["ft_force"].site == "ft_site"
    np.testing.assert_allclose(wam.keyframe("home"), [0, -2.0, 0, 3.13, 0, 0, 0])
    biped = load_robot_model(ROBOTS["planar_biped"])
    assert biped.base_kind == "planar" and biped.na == 6 and list(biped.actuated) == list(
        range(3, 9))


def test_joint_disagreement_fails_loudly(tmp_path) -> None:
    """Pinocchio's and MuJoCo's joints must agree; a different MuJoCo model is refused."""
    pin_model = pin.buildModelFromMJCF(str(ROBOTS["two_link"]))
    other = mujoco.MjModel.from_xml_path(str(ROBOTS["rp_arm"]))
    with pytest.raises(ModelError, match="disagree on the joints"):
        _from_mujoco_metadata(pin_model, other, ROBOTS["two_link"])
    with pytest.raises(ModelError, match="not found"):
        load_robot_model(tmp_path / "missing.xml")


def test_unknown_frame_names_the_alternatives(wam: RobotModel) -> None:
    with pytest.raises(ModelError, match=r"no frame 'tool_center'.*ee"):
        wam.frame_id("tool_center")


def _rotation_log(R0: np.ndarray, R1: np.ndarray) -> np.ndarray:
    return pin.log3(R1 @ R0.T)  # world-frame rotation vector from R0 to R1


def test_frame_jacobian_and_drift_against_finite_differences(wam: RobotModel) -> None:
    """J q̇ and J̇ v of the tool frame and of the CoM against central differences in time."""
    rng = np.random.default_rng(3)
    eps = 1e-6
    for _ in range(5):
        q, v = random_state(wam, rng)
        a = rng.normal(size=wam.nv)

        def at(t: float, q=q, v=v, a=a):
            qt, vt = q + v * t + 0.5 * a * t * t, v + a * t
            wam.update(qt, vt)
            return (wam.frame_position("ee").copy(), wam.frame_rotation("ee").copy(),
                    wam.frame_velocity("ee").copy(), wam.com.copy(), wam.com_velocity.copy())

        p_m, R_m, V_m, c_m, cv_m = at(-eps)
        p_p, R_p, V_p, c_p, cv_p = at(eps)
        wam.update(q, v)
        J, drift = wam.frame_jacobian("ee"), wam.frame_drift("ee")
        velocity = np.concatenate([(p_p - p_m) / (2 * eps), _rotation_log(R_m, R_p) / (2 * eps)])
        np.testing.assert_allclose(J @ v, velocity, atol=1e-6)
        np.testing.assert_allclose(wam.frame_velocity("ee"), J @ v, atol=1e-12)
        # classical acceleration of the origin, and angular acceleration
        acc = np.concatenate([(V_p[:3] - V_m[:3]) / (2 * eps), (V_p[3:] - V_m[3:]) / (2 * eps)])
        np.testing.assert_allclose(J @ a + drift, acc, atol=1e-5)
        np.testing.assert_allclose(wam.com_jacobian @ v, (c_p - c_m) / (2 * eps), atol=1e-6)
        np.testing.assert_allclose(wam.com_jacobian @ a + wam.com_drift,
                                   (cv_p - cv_m) / (2 * eps), atol=1e-5)


def libbarrett_calgrav(q: np.ndarray) -> np.ndarray:
    """Holding torques from libbarrett's calibrated first moments (robot-parameters.md 1.12).

    τ_i = −z_{i−1} · Σ_{j ≥ i} (R_j μ_j) × g, with g = (0, 0, −9.805) in frame 0 = world and
    standard DH frames (section 1.3, d7 = 0.0609).
    """
    mus = np.array([[-0.4620, 0, -0.00017], [0.0932, -0.1430, 2.3828], [0.0910, 0.1774, 0.1094],
                    [-0.1264, -0.0570, 0.5415], [0.00223, 0.01363, -0.00101],
                    [-0.00090, -0.00499, 0.02592], [-0.00004, -0.00008, 0.00001]])
    dh = [(0, -np.pi / 2, 0), (0, np.pi / 2, 0), (0.045, -np.pi / 2, 0.55),
          (-0.045, np.pi / 2, 0), (0, -np.pi / 2, 0.3), (0, np.pi / 2, 0), (0, 0, 0.0609)]
    frames = [np.eye(3)]
    for (_, alpha, _), theta in zip(dh, q, strict=True):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        frames.append(frames[-1] @ np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa],
                                             [0, sa, ca]]))
    g = np.array([0.0, 0.0, -9.805])
    moments = [np.cross(frames[j + 1] @ mus[j], g) for j in range(7)]
    return np.array([-frames[i][:, 2] @ np.sum(moments[i:], axis=0) for i in range(7)])


def test_wam_gravity_at_published_configurations(wam: RobotModel) -> None:
    """Holding torques against robot-parameters.md §1.12.

    (1) q = (0, π/2, 0, 0, 0, 0, 0), arm horizontal: the rigid-body model of §1.4–1.6 gives
        J2 = −28.0 N·m; our model adds the 0.05 kg tool sphere 0.05 m beyond the flange
        (0.9609 m from the J2 axis), i.e. −0.05 · 9.81 · 0.9609 N·m more.
    (2) At that pose and at (0, π/2, 0, π/2, 0, 0, 0), J2 and J4 agree with libbarrett's
        calibrated gravity model to 10 % (the file reports 3–10 % on J2/J4).
    """
    horizontal = np.array([0.0, np.pi / 2, 0, 0, 0, 0, 0])
    wam.update(horizontal, np.zeros(7))
    expected_j2 = -28.0 - 0.05 * 9.81 * 0.9609
    assert wam.g[1] == pytest.approx(expected_j2, abs=0.06)  # the file rounds to 0.1 N·m
    for q in (horizontal, np.array([0.0, np.pi / 2, 0, np.pi / 2, 0, 0, 0])):
        wam.update(q, np.zeros(7))
        calibrated = libbarrett_calgrav(q)
        for j in (1, 3):
            assert wam.g[j] == pytest.approx(calibrated[j], rel=0.10)


TWO_LINK_URDF = """<robot name="two_link">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.25 0 0"/><mass value="1"/>
    <inertia ixx="1e-4" iyy="0.0208333" izz="0.0208333" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.25 0 0"/><mass value="1"/>
    <inertia ixx="1e-4" iyy="0.0208333" izz="0.0208333" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="20"
    velocity="4"/></joint>
</robot>"""


@pytest.mark.parametrize("root", ["fixed", "free"])
def test_urdf_model(tmp_path, root) -> None:
    """A URDF goes through Pinocchio alone: limits from <limit>, dynamics by Pinocchio."""
    path = tmp_path / "two_link.urdf"
    path.write_text(TWO_LINK_URDF)
    model = RobotModel.from_urdf(path, root=root)
    offset = 6 if root == "free" else 0
    assert model.base_kind == root and model.na == 2
    np.testing.assert_allclose(model.tau_max, [50.0, 20.0])
    np.testing.assert_allclose(model.q_max[-2:], [2.0, 2.5])
    np.testing.assert_allclose(model.v_max[-2:], [3.0, 4.0])
    q = pin.neutral(model.pin_model)
    q[-2:] = [0.3, 0.7]
    model.update(q, np.zeros(model.nv))
    # the planar closed form of the 2-link arm's mass matrix (uniform rods)
    m, l, c2 = 1.0, 0.5, np.cos(0.7)
    i_c = m * l * l / 12 + 0.0
    M22 = i_c + m * (l / 2) ** 2
    M12 = M22 + m * l * (l / 2) * c2
    M11 = 2 * i_c + m * (l / 2) ** 2 + m * (l * l + (l / 2) ** 2 + 2 * l * (l / 2) * c2)
    np.testing.assert_allclose(model.M[offset:, offset:], [[M11, M12], [M12, M22]], atol=1e-6)
    with pytest.raises(ModelError, match="not found"):
        RobotModel.from_urdf(tmp_path / "missing.urdf")
