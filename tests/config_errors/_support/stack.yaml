description: a valid WAM stack the broken scenarios of this corpus build on
tasks:
  - {name: limits,  type: joint_limits, level: 0, max_acceleration: 20.0}
  - {name: torques, type: torque_limits, level: 0}
  - {name: tool,    type: frame_pose, frame: ee, level: 1, kp: 400, kd: 40}
  - {name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}
