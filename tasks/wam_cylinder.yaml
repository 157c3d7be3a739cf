description: >-
  WAM tool on a vertical cylinder: its position in cylindrical coordinates (ρ, θ, z) about an
  axis in front of the robot, its orientation held, over a null-space posture, within joint and
  torque limits
tasks:
  # wam_circle_robustness.yaml's braking bounds: ā caps the torque that resists a push on
  # joint j at M_jj ā_j, and the tool stack's 20 rad/s² let the light wrist give way (52° under
  # wam_cylinder's 3.5 N push)
  - {name: limits,  type: joint_limits, level: 0,
     max_acceleration: [30, 30, 100, 80, 1000, 1000, 1000]}
  - {name: torques, type: torque_limits, level: 0}
  # (ρ [m], θ [rad], z [m]) about the vertical axis through (0.41582, 0, 0); θ = 0 along world
  # x, where the tool is in `ready`, at ρ = 0.15 m. Gains per coordinate: the radius stiffest
  # (kp 3600 1/s², kd 120 1/s), the height stiff (2500, 100), the angle as stiff here (a
  # scenario makes it compliant); the orientation rows as wam_tool_posture's
  - name: tool
    type: frame_pose
    frame: ee
    level: 1
    coordinates: cylindrical
    origin: [0.41582, 0.0, 0.0]
    axis: [0.0, 0.0, 1.0]
    kp: [3600, 2500, 2500, 400, 400, 400]
    kd: [120, 100, 100, 40, 40, 40]
  - {name: margin,  type: limit_margin, level: 2, weight: 1.0e-2}
  - {name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}
