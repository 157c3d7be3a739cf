robot: robots/wam/nope.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
