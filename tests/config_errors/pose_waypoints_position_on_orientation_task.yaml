robot: robots/wam/wam.xml
stack: _support/stack_wrist.yaml
initial: {q: ready}
duration: 2
references:
  wrist:
    type: pose_waypoints
    points:
      - {t: 0.0, orientation: initial}
      - {t: 1.0, position: [0.4, 0.0, 0.5]}
