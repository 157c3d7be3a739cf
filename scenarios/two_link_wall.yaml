description: >
  Seeds' example 1: the 2-link arm (horizontal plane, g(q) = 0) at keyframe `wall` pushes the wall
  with F = 10 N along +x from the joint torques tau = J^T [F, 0]^T alone (no force feedback, no
  motion control); MuJoCo's contact force must be within 2 % of 10 N.
robot: robots/two_link/two_link.xml
scene: robots/two_link/scene_wall.xml
stack: tasks/two_link_wall.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: wall}
references:
  push: {wrench: {type: setpoint, value: [10.0, 0.0, 0.0, 0.0, 0.0, 0.0]}}
metrics:
  - {type: contact_force, geom: tip_geom, task: push}
duration: 1.0
expect:
  push.force_rms_error_N: {max: 0.2, after_s: 0.3}     # 2 % of 10 N
  push.force_max_error_N: {max: 0.2, after_s: 0.3}
  push.contact_lost_steps: {max: 0, after_s: 0.3}
  solver.failures: {max: 0}
