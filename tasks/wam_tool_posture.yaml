description: WAM tool pose over a null-space posture, within joint and torque limits
tasks:
  - {name: limits,  type: joint_limits, level: 0, max_acceleration: 20.0}
  - {name: torques, type: torque_limits, level: 0}
  - {name: tool,    type: frame_pose, frame: ee, level: 1, kp: 400, kd: 40}
  # in the tool's null space, beside the posture and above it: keeps each joint below 60 % of
  # its velocity limit and out of the outer 5 % of its range where the tool allows
  # (wbc/tasks/limit_margin.py)
  - {name: margin,  type: limit_margin, level: 2, weight: 1.0e-2}
  - {name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}
