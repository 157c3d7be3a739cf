description: >-
  WAM tool pose with its orientation in Z-X-Z Euler angles (ψ, θ, φ), gains per angle, over a
  null-space posture, within joint and torque limits
tasks:
  - {name: limits,  type: joint_limits, level: 0, max_acceleration: 20.0}
  - {name: torques, type: torque_limits, level: 0}
  # position in world axes; orientation R = R_z(ψ) R_x(θ) R_z(φ), its reference a trajectory of
  # the angles [rad] and its gains per angle [1/s², 1/s]. In `ready` the tool points 2.4°
  # from straight down (θ = 3.10 rad): inside the gimbal-lock band sin θ < 0.05
  # (singular_sine), where the turn ψ − φ keeps its feedback and φ's own fades
  # (wbc/tasks/frame.py)
  - name: tool
    type: frame_pose
    frame: ee
    level: 1
    representation: euler_zxz
    kp: [400, 400, 400, 400, 400, 400]
    kd: [40, 40, 40, 40, 40, 40]
  - {name: margin,  type: limit_margin, level: 2, weight: 1.0e-2}
  - {name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}
