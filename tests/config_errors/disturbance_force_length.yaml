robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
disturbances:
  - {body: wam_link7, start: 1.0, duration: 0.1, force: [10, 0]}
