description: broken stack
tasks:
  - {name: limits, type: joint_limits, level: 0}
  - {name: tool, type: frame_pose, frame: ee, level: 2}
