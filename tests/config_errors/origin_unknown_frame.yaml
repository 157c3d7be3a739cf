robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
overrides:
  tool: {coordinates: cylindrical, origin: wam_link99}
