robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: [9, 0, 0, 1.5, 0, 0, 0]}
duration: 2
