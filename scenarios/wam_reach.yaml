description: four tool pose targets in sequence with minimum-jerk motions, posture in the null space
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
      - {t: 1.5, position: [0.50, 0.20, 0.60], orientation: {rpy_deg: [0, 165, 10]}}
      - {t: 3.0, position: [0.40, -0.25, 0.45], orientation: {rpy_deg: [-10, 175, -10]}}
      - {t: 4.5, position: [0.60, 0.05, 0.35], orientation: {rpy_deg: [10, 170, 0]}}
      - {t: 6.0, position: initial, orientation: initial}
duration: 7.0
# the regression suite runs the first two targets
regression: {duration: 3.2}
expect:
  tool.position_rms_mm: {max: 1.0}
  tool.position_max_mm: {max: 3.0}
  tool.orientation_rms_deg: {max: 0.5}
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  weighted:
    controller: {formulation: weighted}
    # Λ-weighted costs: the wrist's small rotational inertia makes orientation cheap next to
    # the M-weighted posture, so the posture's weight goes well below the default 1e-3
    # and the limit margin's likewise (at the stack's 1e-2 it pulled the orientation to
    # 0.62° rms: this path needs 113 % of J1's velocity limit, so the margin binds)
    overrides: {posture: {weight: 1.0e-5}, margin: {weight: 1.0e-4}}
  osc:
    controller: {formulation: osc}
    expect:
      osc.clipped_steps: {max: 0}
