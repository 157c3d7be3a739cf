description: broken stack
tasks:
  - {name: tool, type: frame_position, frame: ee, coordinates: cylindrical, axis: [0, 0, 0]}
