robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
metrics:
  - {type: contact_force, geom: tool_geom, task: tool}
