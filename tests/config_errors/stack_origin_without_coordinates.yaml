description: broken stack
tasks:
  - {name: tool, type: frame_position, frame: ee, origin: [0.4, 0.0, 0.0]}
