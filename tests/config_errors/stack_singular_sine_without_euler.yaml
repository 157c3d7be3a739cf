description: broken stack
tasks:
  - {name: tool, type: frame_orientation, frame: ee, singular_sine: 0.1}
