robot: robots/wam/wam.xml
stack: _support/stack.yaml
duration: 2
references: {tool: {type: setpoint, value: [0.5, 0.0, 0.5]}
