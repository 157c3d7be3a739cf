robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
references:
  tool:
    type: pose_waypoints
    points:
      - {t: 0.0}
      - {t: 1.0, orientation: {rpy: [90, 0, 0]}}
