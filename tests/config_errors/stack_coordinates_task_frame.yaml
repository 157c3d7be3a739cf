description: broken stack
tasks:
  - {name: tool, type: frame_position, frame: ee, coordinates: cylindrical,
     task_frame: local}
