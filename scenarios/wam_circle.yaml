description: the tool traces a 0.10 m circle at 0.5 Hz in a vertical plane, holding its orientation
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.10, plane: xz, frequency_hz: 0.5,
         orientation: initial}
duration: 6.0
expect:
  tool.position_rms_mm: {max: 0.5, after_s: 1.0}
  tool.position_max_mm: {max: 2.0, after_s: 1.0}
  tool.orientation_rms_deg: {max: 0.5, after_s: 1.0}
  solver.failures: {max: 0}
