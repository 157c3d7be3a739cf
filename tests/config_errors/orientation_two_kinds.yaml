robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
references:
  tool:
    orientation: {rpy: [0, 0, 0], rpy_deg: [0, 0, 0]}
