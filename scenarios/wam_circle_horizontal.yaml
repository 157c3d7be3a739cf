description: >
  the tool traces a 0.12 m circle at 0.6 Hz in a horizontal plane, holding its orientation:
  tracked with no joint reaching its velocity limit
# A minimum-norm IK of this circle (tests/test_limit_margin.py) needs at most 80 % of any
# joint's velocity limit (J7, the flange's roll, which counters the base's yaw; J4 74 %). The
# circle starts at the tool's position in `ready` (phase 90°), at full speed. Goals as in
# wam_pose_sequence.yaml: orientation <= 0.5° rms and <= 1.5° max, position <= 1 mm rms, no
# joint above 95 % of its velocity limit, both QP formulations; judged after the first second.
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool: {type: circle, center: [0.5658, -0.12, 0.5003], radius: 0.12, plane: xy,
         frequency_hz: 0.6, phase: 1.5707963, orientation: initial}
duration: 6.0
# the regression suite runs one settling second and one full circle
regression: {duration: 2.7}
expect:
  tool.position_rms_mm: {max: 1.0, after_s: 1.0}
  tool.orientation_rms_deg: {max: 0.5, after_s: 1.0}
  tool.orientation_max_deg: {max: 1.5, after_s: 1.0}
  joints.velocity_ratio_max: {max: 0.95, after_s: 1.0}
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  weighted: {controller: {formulation: weighted}}
