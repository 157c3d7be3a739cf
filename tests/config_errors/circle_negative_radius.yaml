robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
references:
  tool: {type: circle, center: initial,
         radius: -0.1, plane: xz, frequency_hz: 0.5}
