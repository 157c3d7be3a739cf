description: a YAML 1.1 boolean
tasks:
  - name: tip
    type: frame_position
    frame: ee
    mask: [true, off, true]
