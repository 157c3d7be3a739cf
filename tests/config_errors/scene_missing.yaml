robot: robots/wam/wam.xml
scene: robots/wam/scene_nope.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
