"""Task representations in the frame tasks (issue 22), against independent references.

The maps themselves (E(x), the drift, the redundant representations' E⁺) are checked against
`wbc.representations` (the lecture's maps in numpy) and finite differences in
tests/test_task_fd.py, and the kernel's terms against the Python path's in
tests/test_compiled.py. Here: the formulations' invariance (a square representation with
isotropic gains commands what the Cartesian task does, to 1e-9, where the two coincide: on
the reference), its failure with anisotropic gains, OSC's Λ of the representation, the damping
on the singularities, and the compliance of a held coordinate under a push (MuJoCo's
Jacobian of the push point).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from wbc import representations
from wbc.config import load_scenario
from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.model import RobotModel
from wbc.references import Sample, SetPoint, Trajectory
from wbc.resources import data_root
from wbc.scenario import run
from wbc.tasks.base import TaskContext
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.posture import PostureTask

ORIGIN, AXIS = np.array([0.40, 0.05, 0.1]), np.array([0.0, 0.0, 1.0])


class Held(Trajectory):
    """A reference that is one sample at every time (value, velocity, acceleration)."""

    def __init__(self, value: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray):
        self.sample_ = Sample(np.asarray(value, float), np.asarray(velocity, float),
                              np.asarray(acceleration, float))
        self.dim = 3

    def sample(self, t: float) -> Sample:
        return self.sample_


def state(wam: RobotModel, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """q near `ready`; v moving the joints but not the tool's origin (ṗ = 0, J̇ v ≠ 0)."""
    rng = np.random.default_rng(seed)
    q = wam.keyframe("ready") + rng.uniform(-0.2, 0.2, wam.nq)
    wam.update(q, np.zeros(wam.nv))
    J = wam.frame_jacobian("ee")[:3]
    null = np.linalg.svd(J)[2][3:].T
    return q, null @ rng.normal(size=null.shape[1])


def cylinder_axes() -> np.ndarray:
    x = np.array([1.0, 0.0, 0.0])
    return np.column_stack([x, np.cross(AXIS, x), AXIS])


def torques(wam: RobotModel, tool: FramePositionTask, formulation: str, q: np.ndarray,
            v: np.ndarray, reference: Trajectory) -> np.ndarray:
    posture = PostureTask("posture", kp=25.0, kd=10.0, level=2, weight=1e-2)
    c = Controller(wam.copy(), [tool, posture], make_formulation(formulation))
    c.initialize(wam.keyframe("ready"))
    assert c.path == "compiled", c.not_compiled
    tool.set_reference(reference)
    out = c.step(0.3, q, v)
    assert out.ok, out.status
    return out.tau


@pytest.mark.parametrize("formulation", ["hierarchical", "weighted", "osc"])
def test_cylindrical_with_isotropic_gains_commands_the_cartesian_torques(wam, formulation):
    """On the reference (p_d = p, ṗ_d = ṗ = 0, p̈_d = a): the cylindrical task's rows are E
    times the Cartesian ones, x_d = φ(p), ẋ_d = 0, ẍ_d = E a; the hierarchy solves either
    exactly, the weighted QP's cost under the dynamic metric and OSC's Λ_x = E⁻ᵀ Λ₀ E⁻¹ are
    the same: the torques agree to 1e-9. Off the reference by 2 mm, isotropic gains still
    agree to second order while anisotropic ones do not (the representation then matters)."""
    R_c = cylinder_axes()
    for seed in range(3):
        q, v = state(wam, seed)
        wam.update(q, v)
        p = wam.frame_position("ee").copy()
        a = np.random.default_rng(seed).normal(size=3)
        x = representations.cartesian_to_cylindrical(R_c.T @ (p - ORIGIN))
        E = representations.E_cylindrical(x) @ R_c.T
        cartesian = FramePositionTask("tool", "ee", kp=400.0, kd=40.0, level=1)
        cylindrical = FramePositionTask("tool", "ee", kp=400.0, kd=40.0, level=1,
                                        coordinates="cylindrical", origin=ORIGIN.tolist(),
                                        axis=AXIS.tolist())
        tau_p = torques(wam, cartesian, formulation, q, v, Held(p, np.zeros(3), a))
        tau_x = torques(wam, cylindrical, formulation, q, v, Held(x, np.zeros(3), E @ a))
        scale = np.max(np.abs(tau_p))
        assert np.max(np.abs(tau_x - tau_p)) <= 1e-9 * scale, (seed, tau_x - tau_p)
    # displaced: the same target point p_d = p + δ in both coordinates
    delta = np.array([0.002, -0.001, 0.0015])
    x_d = representations.cartesian_to_cylindrical(R_c.T @ (p + delta - ORIGIN))
    tau_p = torques(wam, FramePositionTask("tool", "ee", kp=400.0, kd=40.0, level=1),
                    formulation, q, v, SetPoint(p + delta))
    differences = []
    for kp in (400.0, [400.0, 25.0, 400.0]):
        task = FramePositionTask("tool", "ee", kp=kp, kd=40.0, level=1,
                                 coordinates="cylindrical", origin=ORIGIN.tolist(),
                                 axis=AXIS.tolist())
        differences.append(np.max(np.abs(torques(wam, task, formulation, q, v,
                                                 SetPoint(x_d)) - tau_p)))
    isotropic, anisotropic = differences  # O(|δ|²/ρ) against O(|δ|): 1 % of it here
    assert anisotropic > 1e-3 * np.max(np.abs(tau_p)), differences
    assert isotropic < 0.05 * anisotropic, differences


@pytest.mark.parametrize("variant", [{"coordinates": "cylindrical"},
                                     {"coordinates": "spherical"},
                                     {"representation": "euler_zxz"}])
def test_osc_task_inertia_of_a_representation(wam, variant):
    """Λ_x = (J_x M⁻¹ J_xᵀ)⁻¹ of the kernel's rows J_x = E J₀ equals E⁻ᵀ Λ₀ E⁻¹ (Λ₀ of the
    basic Jacobian, E from `wbc.representations`) where E is square and invertible."""
    position = "coordinates" in variant
    cls = FramePositionTask if position else FrameOrientationTask
    extra = {"origin": ORIGIN.tolist(), "axis": AXIS.tolist()} if position else {}
    tool = cls("tool", "ee", kp=100.0, level=1, **variant, **extra)
    c = Controller(wam.copy(), [tool], make_formulation("osc"))
    q0 = wam.keyframe("ready")
    c.initialize(q0)
    R_c = cylinder_axes()
    for seed in range(3):
        q, v = state(wam, seed)
        model = c.model
        model.update(q, v)
        A = c.compiled.kernel.task_terms(0, 0.0, q, v, 1e-3)[0][0][:, :model.nv]
        M_inv = np.linalg.inv(model.M)
        if position:
            name = variant["coordinates"]
            x = representations.get_representation(name).from_position(
                R_c.T @ (model.frame_position("ee") - ORIGIN))
            E = getattr(representations, f"E_{name}")(x) @ R_c.T
            J0 = model.frame_jacobian("ee")[:3]
        else:
            E = representations.E_euler_zxz(
                representations.rotation_to_euler_zxz(model.frame_rotation("ee")))
            J0 = model.frame_jacobian("ee")[3:]
        np.testing.assert_allclose(A, E @ J0, atol=1e-10 * np.abs(E @ J0).max())
        Lambda_x = np.linalg.inv(A @ M_inv @ A.T)
        Lambda_0 = np.linalg.inv(J0 @ M_inv @ J0.T)
        E_inv = np.linalg.inv(E)
        expected = E_inv.T @ Lambda_0 @ E_inv
        np.testing.assert_allclose(Lambda_x, expected, rtol=1e-8,
                                   atol=1e-8 * np.abs(expected).max())


def test_singularities_give_finite_terms_and_no_angle_feedback(wam):
    """On the cylinder's axis (ρ = 0) and at gimbal lock (sin θ = 0): finite terms on both
    paths; the feedback of the undefined angle is scaled by σ = d / d_ε to 0 (θ's row does
    not see K_p Δθ there), the other coordinates' feedback is whole; at ρ = 2ε the damping is
    off (the rows are E J₀ exactly). At gimbal lock the defined turn ψ ± φ keeps its feedback."""
    q = wam.keyframe("ready")
    wam.update(q, np.zeros(wam.nv))
    p = wam.frame_position("ee").copy()
    v = np.random.default_rng(4).normal(size=wam.nv)
    for backend in ("compiled", "python"):
        for rho in (0.0, 0.02):
            origin = p - [rho, 0.0, 0.0]
            rows = []
            for kp in (0.0, 300.0):
                tool = FramePositionTask("tool", "ee", kp=kp, kd=0.0, level=1,
                                         coordinates="cylindrical", origin=origin.tolist())
                c = Controller(wam.copy(), [tool], make_formulation("hierarchical"),
                               backend=backend)
                c.initialize(q)
                tool.set_reference(SetPoint([rho + 0.001, 0.5, p[2] - origin[2] + 0.001]))
                c.model.update(q, v)
                ctx = TaskContext(c.model, c.layout, 0.0, 1e-3, c.model.h.copy())
                if backend == "python":
                    term = tool.compute(ctx)
                    A, b = term.A, term.b
                else:
                    c.compiled.follow_references(0.0)
                    A, b = c.compiled.kernel.task_terms(0, 0.0, q, v, 1e-3)[0][:2]
                assert np.all(np.isfinite(A)) and np.all(np.isfinite(b))
                rows.append((A, b))
            feedback = rows[1][1] - rows[0][1]
            if rho == 0.0:  # θ undefined: no feedback on it; ρ and z whole
                assert feedback[1] == 0.0
                np.testing.assert_allclose(feedback[[0, 2]], 300.0 * 0.001, rtol=1e-9)
            else:
                np.testing.assert_allclose(feedback, 300.0 * np.array([0.001, 0.5, 0.001]),
                                           rtol=1e-9)
                R_c = np.eye(3)
                x = representations.cartesian_to_cylindrical(R_c.T @ (p - origin))
                J = wam.frame_jacobian("ee")[:3]
                np.testing.assert_allclose(rows[0][0][:, :wam.nv],
                                           representations.E_cylindrical(x) @ J, atol=1e-12)
    # gimbal lock: the tool straight down, θ = π, where only ψ − φ is defined (c = −1): its
    # error keeps its whole feedback on ψ's row, φ's own is gone; beyond ε nothing changes
    R_down = np.diag([1.0, -1.0, -1.0])
    w = np.array([0.3, -0.2, 0.5])
    x0 = _kernel().euler_zxz_terms(0.05, R_down, w, np.eye(3), np.zeros(3), np.zeros(3),
                                   np.zeros(3))[0]
    x, xdot, J, drift, e, de = _kernel().euler_zxz_terms(
        0.05, R_down, w, np.eye(3), np.zeros(3), x0 + [0.1, 0.0, 0.2], np.zeros(3))
    assert np.all(np.isfinite(np.concatenate([x, xdot, J.ravel(), drift, e, de])))
    np.testing.assert_allclose(e, [0.1 - 0.2, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(de, [-xdot[0] + xdot[2], -xdot[1], 0.0], atol=1e-12)
    assert abs(xdot[0] - xdot[2] - w[2]) < 1e-12  # ψ̇ + cos θ φ̇ = ω_z, at θ = π ψ̇ − φ̇
    assert np.abs(J).max() <= 2.0 / 0.05 + 1.0  # E's 1/sin θ damped to at most 2/ε
    R_tilted = representations.euler_zxz_to_rotation([0.3, 2.0, -0.5])
    x, xdot, _, _, e, de = _kernel().euler_zxz_terms(
        0.05, R_tilted, w, np.eye(3), np.zeros(3), [0.4, 2.1, -0.3], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(e, np.array([0.4, 2.1, -0.3]) - x, atol=1e-12)
    np.testing.assert_allclose(de, np.array([0.1, 0.2, 0.3]) - xdot, atol=1e-12)


def _kernel():
    from wbc.compiled import kernel_module

    return kernel_module()


@pytest.mark.slow
def test_radial_push_deflects_the_angle_by_the_gains_compliance():
    """wam_cylinder[radial_push], at rest under the push (t = 6.5 s): K_p e = −J_x M⁻¹ J_cᵀ F,
    J_c MuJoCo's Jacobian of the push point (link 7's centre of mass), J_x = E J₀, the error
    and the state the plant's truth: the radius gives 0.6 mm, the angle 22 mm of arc."""
    path = data_root() / "scenarios" / "wam_cylinder.yaml"
    scenario = load_scenario(Path(path), "radial_push")
    held = {}

    def at_rest(t, plant, controller, out):
        if abs(t - 6.499) < 5e-4:
            held["q"], held["v"] = (x.copy() for x in plant.true_joint_state())

    result = run(scenario, on_step=at_rest)
    assert result.passed
    model = scenario.model.copy()
    q = held["q"]
    assert np.abs(held["v"]).max() < 1e-3  # at rest
    model.update(q, np.zeros(model.nv))
    tool = next(t for t in scenario.controller.tasks if t.name == "tool")
    plant_model = scenario.plant.model
    data = mujoco.MjData(plant_model)
    data.qpos[:] = q
    mujoco.mj_forward(plant_model, data)
    body = mujoco.mj_name2id(plant_model, mujoco.mjtObj.mjOBJ_BODY, "wam_link7")
    J_c = np.zeros((3, plant_model.nv))
    mujoco.mj_jac(plant_model, data, J_c, None, data.xipos[body], body)
    F = np.array(scenario.plant.disturbances[0].force)
    R_c = tool.coordinate_axes
    x = representations.cartesian_to_cylindrical(
        R_c.T @ (model.frame_position("ee") - tool.coordinate_origin))
    J = model.frame_jacobian("ee")
    J_x = np.vstack([representations.E_cylindrical(x) @ R_c.T @ J[:3], J[3:]])
    # ẍ = ẍ* + J_x M⁻¹ J_cᵀ F with ẍ* = K_p e at rest, and ẍ = 0
    implied = -(J_x @ np.linalg.solve(model.M, J_c.T @ F)) / np.asarray(tool.kp)
    x_d = tool.reference.position.sample(6.499).value
    error = np.array([x_d[0] - x[0], x_d[1] - x[1], x_d[2] - x[2]])
    np.testing.assert_allclose(error, implied[:3], rtol=0.02, atol=2e-5)
    assert 0.0005 < abs(error[0]) < 0.001 and abs(x_d[0] * error[1]) > 0.02
    R_err = pin.log3(tool.reference.orientation.sample(6.499).rotation
                     @ model.frame_rotation("ee").T)
    np.testing.assert_allclose(R_err, implied[3:], rtol=0.02, atol=1e-4)


@pytest.mark.parametrize("coordinates", ["cylindrical", "spherical"])
def test_origin_frame_and_reference_pose(wam, coordinates):
    """An origin given as a frame is its position at `initialize`; `reference_pose` (the
    recordings' target) turns a reference in coordinates into the world point whose
    coordinates (the core's map) it is; Euler angles into their rotation."""
    q0 = wam.keyframe("ready")
    tool = FramePositionTask("tool", "ee", level=1, coordinates=coordinates, origin="wam_link2",
                             axis=[0.3, 0.0, 1.0])
    tool.initialize(wam, q0)
    wam.update(q0, np.zeros(wam.nv))
    np.testing.assert_array_equal(tool.coordinate_origin, wam.frame_position("wam_link2"))
    x_d = tool.position_coordinates(wam.frame_position("ee")) + [0.01, 0.3, -0.2]
    tool.set_reference(SetPoint(x_d))
    p_d, R_d = tool.reference_pose(0.0)
    assert R_d is None
    np.testing.assert_allclose(tool.position_coordinates(p_d), x_d, atol=1e-12)
    wrist = FrameOrientationTask("wrist", "ee", level=1, representation="euler_zxz")
    wrist.initialize(wam, q0)
    angles = np.array([0.4, 2.5, -1.0])
    wrist.set_reference(PoseReference(angles=SetPoint(angles)))
    np.testing.assert_allclose(wrist.angles(wrist.reference_pose(0.0)[1]), angles, atol=1e-12)


@pytest.mark.slow
def test_spherical_coordinates_in_closed_loop():
    """The tool on a sphere of its initial radius about a centre below and behind it (spherical
    coordinates, the cylinder's stack): the azimuth swept ±30° and the polar angle by 5°, the
    radius held, against MuJoCo: every coordinate within the cylinder's goals."""
    path = data_root() / "scenarios" / "wam_cylinder.yaml"
    settings = ["overrides.tool.coordinates=spherical",
                "overrides.tool.origin=[0.41582, 0.0, 0.35]",
                "references.tool={type: waypoints, points: [{t: 0.3, value: initial}, "
                "{t: 1.3, value: [0.21232, 0.5236, 0.87]}, {t: 2.3, value: [0.21232, -0.5236, "
                "0.70]}, {t: 3.0, value: initial}], orientation: initial}", "duration=3.5"]
    m = run(load_scenario(Path(path), settings=settings)).metrics
    assert m["tool.radius_rms_mm"] <= 0.3 and m["tool.azimuth_arc_rms_mm"] <= 0.5
    assert m["tool.polar_arc_rms_mm"] <= 0.5 and m["tool.orientation_rms_deg"] <= 0.5
    assert m["torques.limit_ratio_max"] < 1.0 and m["fallbacks.total"] == 0
    assert m["tool.azimuth_arc_max_mm"] > 0.0 and m["tool.polar_arc_max_mm"] > 0.0
