robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
metrics:
  - {type: constraint_wrench, frame: ee, task: push}
