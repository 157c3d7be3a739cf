description: >
  biped_push_step (issue 17): a push beyond the in-place bound recovered by one step
  (tasks/biped_push_step.yaml). A horizontal push on the torso for 0.1 s at t = 0.5 s of
  7.9 N s (79 N), 1.5 x the LIP in-place bound m omega d = 14.225 * 3.218 * 0.115 = 5.26 N s
  (the issue's goal), forward (this file) or backward (variants), hierarchical or weighted QP.
  The right foot steps; no fall, slip <= 5 mm, no foot lost once its contact is back at full
  bounds, no solver failure or fallback; the CoM settled over the new support at the end: within
  5 mm of the rest point the step chose (the middle of the new support) and inside the support
  interval of the sites in touch (MuJoCo's truth) by at least 100 mm, on a support at least
  330 mm long. Measured (docs/capture_point_notes.md §7): every variant passes, slip 4.99 /
  4.65 / 4.99 / 4.24 mm (base / backward / weighted / weighted_backward), i.e. forward at the
  edge of the goal; the largest push passing these criteria (`wbc sweep
  sweeps/biped_push_step.yaml --fresh -j 1`) is 7.75 / 6.5 N s forward (hierarchical /
  weighted; not monotone: this file's 7.9 passes) and 8.25 / 8.25 N s backward. The forward
  cases pass at the goal's exact value only: 79.1 N (7.91 N s) gives slip 5.003 mm and fails,
  77.5 N gives 4.74 mm (2026-12-22, wbc run … --set disturbances=[…]); the thresholds stay at
  the goal, and issue 17 stays open on it.
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_push_step.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: stand}
references:
  com: {type: setpoint, value: [0.0575, 0.0, 0.94725291]}
disturbances:
  - {body: torso, start: 0.5, duration: 0.1, force: [79.0, 0.0, 0.0]}
duration: 3.8
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
expect:
  # settled over the new support: within 5 mm of the rest point the step chose (the middle of
  # the new support, a reference computed online), inside the interval of the sites in touch
  # by at least 100 mm (MuJoCo's truth; standing in place it is 115 mm on a 230 mm foot) on a
  # support at least 330 mm long (the feet at least 0.1 m apart: a step was taken)
  com.position_max_mm: {max: 5.0, after_s: 3.6}
  contacts.com_support_margin_min_mm: {min: 100.0, after_s: 3.6}
  contacts.support_length_min_mm: {min: 330.0, after_s: 3.6}
  contacts.slip_max_mm: {max: 5.0}
  contacts.feet_lost_steps: {max: 0}
  contacts.falls: {max: 0}
  solver.failures: {max: 0}
variants:
  backward:
    disturbances:
      - {body: torso, start: 0.5, duration: 0.1, force: [-79.0, 0.0, 0.0]}
  weighted:
    controller: {formulation: weighted}
  weighted_backward:
    controller: {formulation: weighted}
    disturbances:
      - {body: torso, start: 0.5, duration: 0.1, force: [-79.0, 0.0, 0.0]}
