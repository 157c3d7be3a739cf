"""The WAM's tool reaches a pose (position and orientation) along a minimum-jerk motion and
holds it, wbc running in a control loop of your own around MuJoCo (docs/api.md).

The controller is built in code from task objects (the stack of tasks/wam_tool_posture.yaml),
the plant is MuJoCo's `MjModel`/`MjData` stepped with `mj_step`. The target: 10 cm forward and
5 cm down, tilted 10° about x, reached in 0.8 s from t = 0.2 s. At the end it prints the tool's
errors as MuJoCo measures them (site ``ee``) over the whole run, motion included:

    python examples/wam_reach_pose.py --duration 2
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
import pinocchio as pin

from wbc import Controller, load_robot, make_formulation
from wbc.references import MinJerk, OrientationWaypoints
from wbc.resources import data_root
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

START_S, MOVE_S = 0.2, 0.8
OFFSET_M = np.array([0.10, 0.0, -0.05])
TILT_RAD = np.radians(10.0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    args = parser.parse_args()

    shipped = data_root()
    plant = mujoco.MjModel.from_xml_path(str(shipped / "robots/wam/scene.xml"))
    data = mujoco.MjData(plant)
    mujoco.mj_resetDataKeyframe(plant, data, plant.key("ready").id)
    mujoco.mj_forward(plant, data)

    # ---- the controller, in code: hard limits, the tool's pose, a posture below it
    robot = load_robot(shipped / "robots/wam/wam.xml")
    tool = FramePoseTask("tool", "ee", kp=400, kd=40, level=1)
    tasks = [JointLimitsTask("limits", level=0, max_acceleration=20.0),
             TorqueLimitsTask("torques", level=0), tool,
             PostureTask("posture", level=2, kp=25, kd=10, target="ready")]
    controller = Controller(robot, tasks, make_formulation("hierarchical"), dt=1e-3)
    controller.initialize(data.qpos.copy())

    p0, R0 = data.site("ee").xpos.copy(), data.site("ee").xmat.reshape(3, 3).copy()
    R1 = pin.utils.rpyToMatrix(TILT_RAD, 0.0, 0.0) @ R0
    tool.set_reference(PoseReference(
        position=MinJerk(p0, p0 + OFFSET_M, START_S, MOVE_S),
        orientation=OrientationWaypoints([START_S, START_S + MOVE_S], [R0, R1])))

    qpos = np.array([plant.joint(name).qposadr[0] for name in robot.joint_names])
    qvel = np.array([plant.joint(name).dofadr[0] for name in robot.joint_names])
    actuators = np.array([plant.actuator(a.name).id for a in robot.actuators])
    gear = plant.actuator_gear[actuators, 0]
    dt = controller.dt
    substeps = round(dt / plant.opt.timestep)

    position_mm, orientation_deg = [], []
    for k in range(round(args.duration / dt)):
        t = k * dt
        out = controller.step(t, data.qpos[qpos].copy(), data.qvel[qvel].copy())
        data.ctrl[actuators] = out.tau / gear
        for _ in range(substeps):
            mujoco.mj_step(plant, data)
        mujoco.mj_kinematics(plant, data)  # the site's pose at the new state, time t + dt
        reference = tool.reference
        position_mm.append(1e3 * np.linalg.norm(
            reference.position.sample(t + dt).value - data.site("ee").xpos))
        R = data.site("ee").xmat.reshape(3, 3)
        R_d = reference.orientation.sample(t + dt).rotation
        orientation_deg.append(np.degrees(np.linalg.norm(pin.log3(R_d @ R.T))))

    position_mm, orientation_deg = np.array(position_mm), np.array(orientation_deg)
    taken = {kind: n for kind, n in controller.fallbacks.items() if n}
    print(f"fallbacks: {taken or 'none'}")
    print(f"tool orientation error after 0 s: rms {np.sqrt(np.mean(orientation_deg**2)):.3f}°, "
          f"max {np.max(orientation_deg):.3f}°")
    print(f"tool position error after 0 s: rms {np.sqrt(np.mean(position_mm**2)):.3f} mm, "
          f"max {np.max(position_mm):.3f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
