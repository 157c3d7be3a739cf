description: >
  WAM applies a 6-D wrench at the flange (ee) in world axes: all six axes force-controlled with
  PI feedback from the wrist F/T sensor (tool 0.05 kg at 0.05 m beyond the flange), the elbow's
  self-motion held by a null-space posture.
tasks:
  - {name: limits,  type: joint_limits, level: 0, max_acceleration: 20.0}
  - {name: torques, type: torque_limits, level: 0}
  - {name: wrench,  type: force, frame: ee, level: 1, task_frame: world,
     force_axes: [true, true, true, true, true, true],
     force_kp: 0.5, force_ki: 20.0, force_damping: [20, 20, 20, 1, 1, 1],
     integral_limit: [10, 10, 10, 1, 1, 1],
     force_sensor: ft_force, torque_sensor: ft_torque, tool_mass: 0.05, tool_com: [0, 0, 0.05]}
  - {name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}
