description: broken stack
tasks:
  - {name: tool, type: frame_position, frame: ee, representation: euler_zxz}
