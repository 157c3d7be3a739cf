description: >
  four tool poses 16° to 54° of rotation apart, minimum-jerk segments of 1.5 s, posture in the
  null space: tracked with no joint reaching its velocity limit
# A minimum-norm IK of this path (tests/test_limit_margin.py) needs at most 69 % of any
# joint's velocity limit (J7 69 %, J1 57 %); the goals (issue "Tracking when limits bind"):
# orientation <= 0.5° rms and <= 1.5° max, position <= 1 mm rms, in both QP formulations,
# with the default metric (the tool's characteristic length, wbc/tasks/frame.py) and the
# stack's limit margin (wbc/tasks/limit_margin.py). "No limit active": every joint stays
# below 95 % of its velocity limit (the hard bound acts at 100 %).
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
      - {t: 1.5, position: [0.50, 0.10, 0.55], orientation: {rpy_deg: [0, 165, 10]}}
      - {t: 3.0, position: [0.45, -0.10, 0.45], orientation: {rpy_deg: [-30, 140, -45]}}
      - {t: 4.5, position: [0.60, 0.05, 0.40], orientation: {rpy_deg: [15, 145, 10]}}
      - {t: 6.0, position: initial, orientation: initial}
duration: 7.0
# the regression suite runs the first two segments (the 54° one included)
regression: {duration: 3.2}
expect:
  tool.position_rms_mm: {max: 1.0}
  tool.orientation_rms_deg: {max: 0.5}
  tool.orientation_max_deg: {max: 1.5}
  joints.velocity_ratio_max: {max: 0.95}
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  weighted: {controller: {formulation: weighted}}
