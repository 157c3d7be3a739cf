robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: crouch}
duration: 2
