robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
disturbances:
  - {body: wam_lnk7, start: 0.5, duration: 0.1, force: [5, 0, 0]}
