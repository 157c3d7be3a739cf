robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
plant:
  payload: {body: wam_link8, mass: 1.0}
