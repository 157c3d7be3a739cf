description: >
  WAM tool sphere against a wall: unified motion/force control of tool_tip in world axes. x (the
  wall normal) is motion-controlled on approach and switches to force control (PI on the wrist
  F/T sensor, active damping) when the measured push exceeds 2 N; y, z and the orientation stay
  motion-controlled (stiff tangential gains against sliding friction); null-space posture.
  Sliding friction (mu = 0.1 on the wall's pad, ~1 N at 10 N) and its moment about tool_tip
  (0.02 m lever, ~0.02 N.m) are compensated at 80 % from the F/T reading (motion_compensation 0.8):
  c = 1 would make the compensation an integrator while the contact sticks (F_cmd(k) = PD +
  F_m(k-1) = PD + F_cmd(k-1)), unbounded against a tangential obstacle; with c = 0.8 it is a
  stable lag (stick gain 1/(1-c) = 5) and the rest is held by stiffer orientation gains
  (kp 1600: Lambda_rot ~1e-3 kg m^2 gives ~1.6 N.m/rad).
tasks:
  - {name: limits,  type: joint_limits, level: 0, max_acceleration: 500.0}
  - {name: torques, type: torque_limits, level: 0}
  - {name: push,    type: force, frame: tool_tip, level: 1, task_frame: world,
     force_axes: [true, false, false, false, false, false],
     kp: [400, 2500, 2500, 1600, 1600, 1600], kd: [40, 100, 100, 80, 80, 80],
     force_kp: 0.5, force_ki: 20.0, force_damping: 30.0, integral_limit: 10.0,
     force_sensor: ft_force, torque_sensor: ft_torque, tool_mass: 0.05, tool_com: [0, 0, 0.05],
     contact_threshold: 2.0, release_threshold: 1.0, ramp_time: 0.5, motion_compensation: 0.8}
  - {name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}
