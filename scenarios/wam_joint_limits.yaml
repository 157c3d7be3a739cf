description: tool targets outside the workspace and beyond the joint ranges; limits must hold
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool:
    type: pose_waypoints
    points:
      - {t: 0.0, position: initial, orientation: initial}
      # 1.6 m away: beyond reach (the arm is 1.0 m from shoulder to flange)
      - {t: 1.0, position: [1.6, 0.0, 0.4], orientation: initial}
      # behind and below the base: elbow and shoulder run into their ranges
      - {t: 2.5, position: [-0.5, 0.0, 0.1], orientation: {rpy_deg: [0, 90, 0]}}
      - {t: 4.0, position: [0.2, 0.7, 1.3], orientation: {rpy_deg: [90, 0, 90]}}
overrides:
  posture: {target: [2.5, 1.9, 2.7, 3.0, 1.2, 1.55, 2.9]}
  # Λ's own orientation weight (no characteristic length): this file is about the joint
  # ranges, and its second target is 0.1 m above the floor. With the default L = 0.1 m the
  # hierarchy holds the tool's orientation there, and the tool's sphere hits the floor at
  # t = 1.905 s (the plant's J6 accelerates at -1385 rad/s² against the +20 commanded, then
  # the wrist is thrown to 15-33 x its velocity limit); with Λ alone the orientation gives
  # way and the tool stays clear of the floor.
  tool: {characteristic_length: 0.0}
duration: 5.5
# the regression suite runs the first two out-of-range targets
regression: {duration: 3.0}
expect:
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  weighted:
    controller: {formulation: weighted}
