description: >
  WAM tool pose held stiffly against unknown pushes on the tool (force estimation scenarios), over
  a null-space posture, within joint and torque limits. An unknown external force F on the tool
  is rejected only by feedback: in steady state the commanded acceleration must reach
  -M^-1 J^T F, several hundred rad/s^2 on the light wrist joints for 10-30 N, so the joint-limit
  task's braking acceleration is set per joint from what the torque limits can deliver
  (tau_max / M_jj at `ready`: ~70, 70, 260, 180, 2800, 2700, 5500 rad/s^2), and the tool gains
  are stiff (Lambda K_p ~ 7e3 N/m, ~20-100 N.m/rad on the wrist) so that the pushes deflect the
  tool by millimetres and milliradians instead of driving the joints into their limits.
tasks:
  - {name: limits,  type: joint_limits, level: 0,
     max_acceleration: [50, 50, 200, 150, 2000, 2000, 4000]}
  - {name: torques, type: torque_limits, level: 0}
  - {name: tool,    type: frame_pose, frame: ee, level: 1,
     kp: [2500, 2500, 2500, 10000, 10000, 10000], kd: [100, 100, 100, 200, 200, 200]}
  - {name: posture, type: posture, level: 2, kp: 25, kd: 10, target: ready}
