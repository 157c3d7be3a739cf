robot: robots/wam/wam.xml
stack: _support/stack_wrist.yaml
initial: {q: ready}
duration: 2
references:
  tip:
    type: pose_waypoints
    points:
      - {t: 0.0, position: initial}
      - {t: 1.0, orientation: {rpy: [0, 0.2, 0]}}
