description: broken stack
tasks:
  - {name: tool, type: frame_pose, frame: ee, kp: high}
