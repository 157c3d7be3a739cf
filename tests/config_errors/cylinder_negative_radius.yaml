robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
overrides:
  tool: {coordinates: cylindrical, origin: [0.4, 0.0, 0.0]}
references:
  tool: {type: setpoint, value: [-0.1, 0.0, 0.5], orientation: initial}
