"""The WAM's tool traces a circle, wbc running in a control loop of your own around MuJoCo.

No scenario runner and no wbc simulator: MuJoCo's own `MjModel`/`MjData` and `mj_step` are the
robot, and this file is its driver and control loop (docs/api.md). The controller runs the
task stack shipped with wbc (tasks/wam_tool_posture.yaml: joint and torque limits, the tool's
pose, a posture in the null space); the tool's position reference, a 0.10 m circle at 0.5 Hz
in the vertical xz plane, is set in code. At the end it prints the tool's position error as
MuJoCo measures it (the site ``ee``, not the controller's estimate) after a settling time:

    python examples/wam_circle.py                        # 6 s: settling, then 2.5 circles
    python examples/wam_circle.py --duration 2 --backend compiled
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

import wbc
from wbc.references import Circle
from wbc.resources import data_root

RADIUS_M = 0.10
FREQUENCY_HZ = 0.5


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=6.0, help="simulated time [s]")
    parser.add_argument("--backend", choices=("python", "compiled"), default=None,
                        help="the controller's backend (default: the controller's default)")
    args = parser.parse_args()

    # ---- the robot: MuJoCo's model of the WAM, started at its keyframe `ready`
    shipped = data_root()  # the robots/ and tasks/ that come with wbc
    plant = mujoco.MjModel.from_xml_path(str(shipped / "robots/wam/scene.xml"))
    data = mujoco.MjData(plant)
    mujoco.mj_resetDataKeyframe(plant, data, plant.key("ready").id)
    mujoco.mj_forward(plant, data)

    # ---- the controller, initialised at the measured configuration
    controller = wbc.load_controller(shipped / "tasks/wam_tool_posture.yaml",
                                     shipped / "robots/wam/wam.xml", data.qpos.copy(),
                                     backend=args.backend)
    robot, dt = controller.model, controller.dt
    # the driver's maps: the controller's joints and actuators to MuJoCo's (by name)
    qpos = np.array([plant.joint(name).qposadr[0] for name in robot.joint_names])
    qvel = np.array([plant.joint(name).dofadr[0] for name in robot.joint_names])
    actuators = np.array([plant.actuator(a.name).id for a in robot.actuators])
    gear = plant.actuator_gear[actuators, 0]
    substeps = round(dt / plant.opt.timestep)  # MuJoCo steps per control period

    # the circle starts at the tool's initial position (centre + radius along x), moving up
    tool = controller.task("tool")
    start = data.site("ee").xpos.copy()
    tool.set_reference(Circle(start - [RADIUS_M, 0.0, 0.0], RADIUS_M, "xz", FREQUENCY_HZ))

    settle_s = min(1.0, args.duration / 2)
    errors, step_us = [], []
    for k in range(round(args.duration / dt)):
        t = k * dt
        q, v = data.qpos[qpos].copy(), data.qvel[qvel].copy()       # the encoders
        sensors = {name: data.sensor(name).data.copy() for name in controller.sensor_names}
        started = time.perf_counter()
        out = controller.step(t, q, v, sensors)
        step_us.append((time.perf_counter() - started) * 1e6)
        data.ctrl[actuators] = out.tau / gear                       # τ [N·m] to the motors
        for _ in range(substeps):
            mujoco.mj_step(plant, data)
        if t + dt >= settle_s:  # judged by MuJoCo at the new state, time t + dt
            mujoco.mj_kinematics(plant, data)  # (mj_step leaves xpos at the step's start)
            target = tool.reference.position.sample(t + dt).value
            errors.append(np.linalg.norm(data.site("ee").xpos - target))

    errors_mm = 1e3 * np.array(errors)
    taken = {kind: n for kind, n in controller.fallbacks.items() if n}
    print(f"backend {controller.backend}, {k + 1} steps of {dt * 1e3:g} ms, "
          f"controller step median {np.median(step_us):.0f} µs")
    print(f"fallbacks: {taken or 'none'}")
    print(f"tool position error after {settle_s:g} s: rms {np.sqrt(np.mean(errors_mm**2)):.3f} mm,"
          f" max {np.max(errors_mm):.3f} mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
