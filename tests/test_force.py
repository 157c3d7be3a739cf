"""The force task against closed forms: τ_F = Jᵀ F, selection, PI with anti-windup, switching,
the F/T sensor conversion (MuJoCo statics), and the seeds' example 1 in closed loop."""


import numpy as np
import pytest

from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.mjcf import load_robot_model
from wbc.references import SetPoint
from wbc.resources import data_root
from wbc.sim import Disturbance, Plant
from wbc.tasks.base import TaskContext, VariableLayout
from wbc.tasks.force import ForceTask

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
WAM = ROOT / "robots/wam/wam.xml"
TWO_LINK = ROOT / "robots/two_link/two_link.xml"


def ctx(model, t=0.0, dt=1e-3, sensors=None):
    return TaskContext(model=model, layout=VariableLayout(model.nv), t=t, dt=dt,
                       bias=model.h.copy(), sensors=sensors or {})


def test_two_link_open_loop_torque_is_JT_F():
    """Seeds' example 1: τ = Jᵀ [F, 0]ᵀ with the closed-form planar Jacobian."""
    model = load_robot_model(TWO_LINK)
    q = model.keyframe("wall")
    task = ForceTask("push", "ee", force_axes=[True, True, False, False, False, False],
                     motion_axes=[False] * 6)
    task.initialize(model, q)
    task.set_reference(SetPoint([10.0, 0, 0, 0, 0, 0]))
    model.update(q, np.zeros(model.nv))
    tau = task.generalized_force(ctx(model))
    q1, q2 = q
    l1 = l2 = 0.5
    J = np.array([[-l1 * np.sin(q1) - l2 * np.sin(q1 + q2), -l2 * np.sin(q1 + q2)],
                  [l1 * np.cos(q1) + l2 * np.cos(q1 + q2), l2 * np.cos(q1 + q2)]])
    np.testing.assert_allclose(tau, J.T @ [10.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("formulation", ["hierarchical", "weighted", "osc"])
def test_two_link_wall_contact_force_within_2_percent(formulation):
    """Closed loop in MuJoCo: the contact force on the wall equals F = 10 N along +x."""
    import mujoco

    model = load_robot_model(TWO_LINK)
    q = model.keyframe("wall")
    task = ForceTask("push", "ee", force_axes=[True, True, False, False, False, False],
                     motion_axes=[False] * 6)
    task.set_reference(SetPoint([10.0, 0, 0, 0, 0, 0]))
    ctrl = Controller(model, [task], make_formulation(formulation, "proxsuite"), dt=1e-3)
    ctrl.initialize(q)
    plant = Plant(ROOT / "robots/two_link/scene_wall.xml", model)
    plant.reset(q)
    for k in range(500):
        qm, vm = plant.joint_state()
        plant.apply_torques(ctrl.step(k * 1e-3, qm, vm).tau)
        plant.step()
    d = plant.data
    assert d.ncon == 1
    f = np.zeros(6)
    mujoco.mj_contactForce(plant.model, d, 0, f)
    normal = d.contact[0].frame[:3]
    # force of the wall on the tip is −F: along the contact normal (wall → tip = −x)
    on_tip = f[0] * normal if d.contact[0].geom2 == plant.model.geom("tip_geom").id else \
        -f[0] * normal
    np.testing.assert_allclose(-on_tip[:2], [10.0, 0.0], atol=0.2)


def test_selection_removes_force_axes_from_motion_rows():
    model = load_robot_model(WAM)
    q = model.keyframe("ready")
    task = ForceTask("push", "tool_tip", force_axes=[True, False, True, False, False, False])
    task.initialize(model, q)
    model.update(q, np.zeros(model.nv))
    c = ctx(model)
    task.generalized_force(c)
    term = task.compute(c)
    assert term.rows == 6                       # 4 motion rows + 2 zero-acceleration rows
    assert list(task.mask) == [False, True, False, True, True, True]
    J = model.frame_jacobian("tool_tip")
    np.testing.assert_allclose(term.A[:, :7], J, atol=1e-12)  # world task frame: rows of J
    # force rows ask for zero task acceleration: b = −J̇ v (= 0 at rest)
    np.testing.assert_allclose(term.b[[0, 2]], 0.0, atol=1e-12)


def _wam_with_sensor(**kw):
    model = load_robot_model(WAM)
    q = model.keyframe("ready")
    task = ForceTask("push", "tool_tip", force_axes=[True, False, False, False, False, False],
                     force_sensor="ft_force", torque_sensor="ft_torque", tool_mass=0.05,
                     tool_com=[0, 0, 0.05], **kw)
    task.initialize(model, q)
    model.update(q, np.zeros(model.nv))
    return model, q, task


def test_measured_wrench_from_mujoco_ft_sensor_statics():
    """An external force F on the tool, held statically: the F/T conversion gives −F."""
    model, q, task = _wam_with_sensor()
    plant = Plant(ROOT / "robots/wam/scene.xml", model)
    plant.reset(q)
    F = np.array([3.0, -2.0, 5.0])
    plant.disturbances = [Disturbance("wam_tool", 0.0, 1.0, tuple(F))]
    J = model.frame_jacobian("tool_tip")[:3]
    plant.apply_torques(model.g - J.T @ F)      # static balance: qacc = 0
    plant.step()
    assert np.abs(plant.data.qacc).max() < 1e-8
    sensors = {n: plant.sensor(n) for n in task.sensors}
    W = task.measured_wrench(model, sensors)
    np.testing.assert_allclose(W[:3], -F, atol=1e-9)   # the robot pushes back with −F
    np.testing.assert_allclose(W[3:], 0.0, atol=1e-9)  # F acts at the frame origin


def test_pi_law_and_anti_windup():
    """F_cmd = F_d + K_P e + I, İ = K_I e, |I| ≤ I_max; no integration while saturated."""
    model, _q, task = _wam_with_sensor(force_kp=0.5, force_ki=10.0, integral_limit=2.0,
                                      force_limit=50.0)
    task.set_reference(SetPoint([10.0, 0, 0, 0, 0, 0]))
    # sensor reading: the tool's weight only, so the measured push is 0
    R_s = model.frame_rotation("ft_site")
    f_s = R_s.T @ np.array([0.0, 0.0, 0.05 * 9.81])  # link 7 holds the tool against gravity
    sensors = {"ft_force": f_s, "ft_torque": np.cross([0, 0, 0.05], f_s)}
    dt = 1e-3
    for k in range(3):
        task.generalized_force(ctx(model, t=k * dt, dt=dt, sensors=sensors))
        e = 10.0
        expected_I = min(10.0 * e * dt * k, 2.0)
        assert task.commanded[0] == pytest.approx(10.0 + 0.5 * e + expected_I, abs=1e-9)
    for k in range(3, 100):
        task.generalized_force(ctx(model, t=k * dt, dt=dt, sensors=sensors))
    assert task.integral[0] == pytest.approx(2.0)          # clamped
    # saturation: output clipped, integral frozen
    task.force_limit[:] = 12.0
    I0 = task.integral[0]
    task.generalized_force(ctx(model, t=0.2, dt=dt, sensors=sensors))
    assert task.commanded[0] == pytest.approx(12.0)
    assert task.integral[0] == pytest.approx(I0)


def test_contact_switch_ramp_and_release():
    model, _q, task = _wam_with_sensor(contact_threshold=2.0, release_threshold=1.0,
                                      ramp_time=0.5)
    from wbc.references import Waypoints

    task.set_reference(Waypoints([0.0, 1.0, 1.2], [np.r_[10.0, np.zeros(5)]] * 2
                                 + [np.zeros(6)]))
    R_s = model.frame_rotation("ft_site")

    def reading(fx):
        f_world = np.array([fx, 0.0, 0.05 * 9.81])   # robot pushes +x with fx; + tool weight
        return {"ft_force": R_s.T @ f_world, "ft_torque": R_s.T @ np.cross(
            R_s @ [0, 0, 0.05], [0, 0, 0.05 * 9.81])}

    task.generalized_force(ctx(model, t=0.0, sensors=reading(0.5)))
    assert not task.in_force[0] and task.mask[0]            # approach: motion control
    task.generalized_force(ctx(model, t=0.1, sensors=reading(2.5)))
    assert task.in_force[0] and not task.mask[0]            # switched on contact
    assert task.desired[0] == pytest.approx(2.5)            # ramp starts at the measurement
    task.generalized_force(ctx(model, t=0.35, sensors=reading(5.0)))
    assert task.desired[0] == pytest.approx(2.5 + 0.5 * 7.5)  # min-jerk midpoint s = 1/2
    task.generalized_force(ctx(model, t=0.7, sensors=reading(10.0)))
    assert task.desired[0] == pytest.approx(10.0)
    task.generalized_force(ctx(model, t=1.19, sensors=reading(1.0)))
    assert not task.in_force[0]                             # reference released → motion
    assert [m for _, _, m in task.switch_log] == ["force", "motion"]


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_force_task_without_motion_axes_has_no_rows_in_approach(formulation):
    """``motion_axes`` all false and a contact threshold: in approach the force task has no
    row at all (no axis motion- or force-controlled). Both paths solve those steps (the
    Python path's Λ of a 0-row term used to fail in LAPACK), and their torques agree."""
    from wbc.config import load_scenario

    controllers = []
    for backend in ("python", "compiled"):
        sc = load_scenario(ROOT / "scenarios" / "wam_wall_push.yaml", settings=[
            f"controller.formulation={formulation}", f"controller.backend={backend}",
            "overrides.push.motion_axes=[false, false, false, false, false, false]"])
        sc.controller.initialize(sc.q0)
        controllers.append(sc.controller)
    plant = sc.plant
    plant.reset(sc.q0)
    for k in range(300):
        q, v = plant.joint_state()
        sensors = {n: plant.sensor(n) for n in controllers[0].sensor_names}
        a, b = (c.step(k * 1e-3, q, v, sensors) for c in controllers)
        assert a.ok and b.ok and a.fallback is None and b.fallback is None
        assert not controllers[0].task("push").in_force.any()
        np.testing.assert_allclose(b.tau, a.tau, atol=1e-3)
        plant.apply_torques(a.tau)
        plant.step(1)
    assert controllers[1].fallbacks["safe"] == 0


def test_force_task_yaml_errors_are_config_errors(tmp_path):
    from wbc.config import ConfigError, load_scenario

    stack = tmp_path / "s.yaml"
    stack.write_text("tasks:\n  - {name: f, type: force, frame: ee, force_axes: [true, false]}\n")
    sc = tmp_path / "c.yaml"
    sc.write_text(f"robot: {WAM}\nstack: {stack}\nduration: 0.1\n")
    with pytest.raises(ConfigError, match="force_axes"):
        load_scenario(sc)


def test_observer_feedback_reads_the_static_external_force():
    """feedback: observer: a force F held statically on the tool reads as F_m = −F (the robot
    pushes back) from the joint torque sensors alone, once the observer's lag (1/K_O) is over."""
    model = load_robot_model(WAM)
    q = model.keyframe("ready")
    task = ForceTask("push", "tool_tip", force_axes=[True] + [False] * 5, feedback="observer",
                     force_kp=0.5, observer_gain=200.0)
    task.initialize(model, q)
    assert task.sensors == tuple(f"tau_wam_j{i}" for i in range(1, 8))
    plant = Plant(ROOT / "robots/wam/scene.xml", model)
    plant.reset(q)
    F = np.array([3.0, -2.0, 5.0])
    plant.disturbances = [Disturbance("wam_tool", 0.0, 1.0, tuple(F))]
    model.update(q, np.zeros(model.nv))
    J = model.frame_jacobian("tool_tip")[:3]
    tau = model.g - J.T @ F                      # static balance: the arm does not move
    for _ in range(100):                         # 0.1 s = 20 / K_O
        qm, vm = plant.joint_state()
        model.update(qm, vm)
        W = task.measured_wrench(model, {n: plant.sensor(n) for n in task.sensors}, dt=1e-3)
        plant.apply_torques(tau)
        plant.step()
    assert np.abs(plant.data.qvel).max() < 1e-9
    # residual lag (1 − K_O dt)^100 ~ 2e-10; the damped pseudo-inverse (λ = 1e-3) biases by ~1e-4
    np.testing.assert_allclose(W[:3], -F, atol=2e-4)
    np.testing.assert_allclose(W[3:], 0.0, atol=2e-4)


def test_observer_feedback_option_errors():
    with pytest.raises(ValueError, match="feedback"):
        ForceTask("f", "ee", force_axes=[True] + [False] * 5, feedback="wrist")
    with pytest.raises(ValueError, match="joint torque"):
        ForceTask("f", "ee", force_axes=[True] + [False] * 5, feedback="observer",
                  force_sensor="ft_force")
    with pytest.raises(ValueError, match="force_sensor"):
        ForceTask("f", "ee", force_axes=[True] + [False] * 5, force_kp=1.0)


def test_constraint_wrench_leaves_the_joint_friction_out():
    """With dry friction on the joints, the welded tool's wrench from MuJoCo's constraint forces
    (`constraint_wrench`, the friction rows taken out) equals what an ideal wrist F/T sensor on
    the tool reads (MuJoCo's sensor: another quantity of the same forward pass), within 1 % of
    the commanded wrench; with the friction rows left in, it did not (17 % moment error)."""
    import mujoco

    from wbc.config import load_scenario
    from wbc.metrics_force import ConstraintWrenchMetric
    from wbc.scenario import Recorder, run

    sc = load_scenario(ROOT / "scenarios" / "wam_wrench.yaml", variant="exact_plant",
                       settings=["plant.joint_friction=0.5", "plant.joint_damping=0.2",
                                 "duration=1.2", "expect=!replace {}"])
    run(sc)
    plant, model, task = sc.plant, sc.model, sc.controller.task("wrench")
    assert np.abs(plant.data.efc_force[plant.data.efc_type[:plant.data.nefc]
                                       == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF]).max() > 0.05
    q, v = plant.joint_state()
    model.update(q, v)
    rec = Recorder(1)
    ConstraintWrenchMetric("ee", "wrench").record(1.2, plant, model, sc.controller, None, rec)
    truth = rec.data["wrench.wrench"][0]
    sensed = task.measured_wrench(model, {n: plant.sensor(n) for n in task.sensors})
    scale = np.linalg.norm([5.0, -5.0, 10.0])
    np.testing.assert_allclose(truth[:3], sensed[:3], atol=0.01 * scale)
    np.testing.assert_allclose(truth[3:], sensed[3:], atol=0.01 * 0.74)
