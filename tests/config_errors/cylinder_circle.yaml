robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
overrides:
  tool: {coordinates: cylindrical, origin: [0.4, 0.0, 0.0]}
references:
  tool: {type: circle, center: initial, radius: 0.1, plane: xy, frequency_hz: 0.5}
