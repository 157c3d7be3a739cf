robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
references:
  tool:
    type: waypoints
    points:
      - {t: 0.0, value: initial}
      - {t: 1.0, value: [0.5, 0.0, 0.5]}
      - {t: 0.5, value: [0.5, 0.1, 0.5]}
