robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: [0.0, 0.5]}
duration: 2
