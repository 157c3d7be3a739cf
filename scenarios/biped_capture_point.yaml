description: >
  biped_push with the capture-point balance policy (tasks/biped_capture_point.yaml, issue 17):
  a horizontal push on the torso for 0.1 s at t = 0.5 s, forward (this file) or backward
  (variants), hierarchical or weighted QP; the biped must stay in place: no fall, no step (no
  foot entirely off the floor; rocking on toes or heels is allowed), slip <= 5 mm, no solver
  failure, CoM back within 5 mm of the middle of the feet at the end. The push is the issue's
  goal, 90 % of the LIP in-place bound m ω d = 5.26 N·s: 4.74 N·s (47.4 N over 0.1 s), in
  every variant (not what a run reached). Measured largest survived 0.1 s push (`wbc sweep
  sweeps/biped_capture_point_limit.yaml --fresh -j 1`, bisection on [0, 6.4] to 0.2 N·s;
  fallbacks count as failures), with the torso's pitch at level 1 (weight 1e-2, vertical kp 30,
  ki 0: not re-measured with the integral gains of the stack now; see
  docs/capture_point_notes.md): forward hierarchical 4.6 (4.8 fails: 19 steps with a whole foot off, no fall; this file's
  4.74 passes), weighted 4.8; backward hierarchical 4.8, weighted 4.8 N·s (5.0 falls in all).
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_capture_point.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: stand}
references:
  com: {type: setpoint, value: [0.0575, 0.0, 0.94725291]}
disturbances:
  - {body: torso, start: 0.5, duration: 0.1, force: [47.4, 0.0, 0.0]}
duration: 3.8
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
expect:
  com.position_max_mm: {max: 5.0, after_s: 3.6}
  contacts.slip_max_mm: {max: 5.0}
  contacts.feet_lost_steps: {max: 0}
  contacts.falls: {max: 0}
  solver.failures: {max: 0}
variants:
  backward:
    disturbances:
      - {body: torso, start: 0.5, duration: 0.1, force: [-47.4, 0.0, 0.0]}
  weighted:
    controller: {formulation: weighted}
  weighted_backward:
    controller: {formulation: weighted}
    disturbances:
      - {body: torso, start: 0.5, duration: 0.1, force: [-47.4, 0.0, 0.0]}
