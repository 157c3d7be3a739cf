robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
references:
  tool:
    type: setpoint
    value: initial
    angles: {type: setpoint, value: [1.57, 3.0, -1.57]}
