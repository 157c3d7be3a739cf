robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
expect:
  solver.failures: {max: 0}
  hand.position_rms_mm: {max: 0.5}
