robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
expect:
  tool.position_rms_mm: {max: 0.5}
variants:
  loose:
    expect:
      tool.position_max_mm: !delete
