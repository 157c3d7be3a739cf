robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
overrides:
  tool: {representation: euler_zxz}
references:
  tool:
    type: setpoint
    value: initial
    angles: {type: waypoints, points: [{t: 0.5, value: initial}, {t: 1.0, value: [1.57, 3.3, -1.57]}]}
