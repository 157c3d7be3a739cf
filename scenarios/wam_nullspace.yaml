description: the tool holds its pose while a 20 N push on the elbow makes the posture give way
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
overrides:
  # a stiff tool over a compliant posture: the push's task-space part is rejected by the
  # tool's feedback, its null-space part moves the posture
  tool: {kp: 3600, kd: 120}
  posture: {kp: 4, kd: 4}
disturbances:
  # 20 N sideways on the elbow (the forearm link) for 0.5 s
  - {body: wam_link4, start: 1.0, duration: 0.5, force: [0.0, 20.0, 0.0]}
duration: 4.0
# the regression suite runs the push and one second after it
regression: {duration: 2.5}
expect:
  tool.position_max_mm: {max: 2.0}
  tool.orientation_max_deg: {max: 0.5}
  posture.joint_max_rad: {min: 0.02}
  solver.failures: {max: 0}
variants:
  osc: {controller: {formulation: osc}}
