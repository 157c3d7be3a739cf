robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
overrides:
  tool: {representation: euler_zxz}
references:
  tool: {type: setpoint, value: initial, orientation: initial}
