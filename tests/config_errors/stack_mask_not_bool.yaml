description: broken stack
tasks:
  - {name: tool, type: frame_position, frame: ee, mask: [1, 0, 1]}
