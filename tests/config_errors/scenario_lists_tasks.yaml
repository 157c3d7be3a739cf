robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
tasks:
  - {name: tool, type: frame_pose, frame: ee}
