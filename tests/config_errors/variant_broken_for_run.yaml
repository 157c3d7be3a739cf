robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
variants:
  fine: {duration: 1}
  broken: {references: {tool: {type: setpoint, value: [0.4, 0.0]}}}
