robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
references:
  tool: {type: setpoint, value: initial, orientation: {rpy: [0, 165, 10]}}
