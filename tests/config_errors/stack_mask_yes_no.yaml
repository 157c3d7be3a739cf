description: a YAML 1.1 boolean
tasks:
  - {name: tip, type: frame_position, frame: ee, level: 1, mask: [yes, no, yes]}
