description: >
  The largest torso push at t = 0.5 s (0.1 s) that the planar biped recovers with one step
  (tasks/biped_push_step.yaml, scenarios/biped_push_step.yaml, issue 17) on the exact plant,
  forward and backward, hierarchical and weighted QP, by bisection on the impulse I = F T
  [N s], with the scenario's criteria: no fall, no foot lost once its contact is back at full
  bounds, foot slip <= 5 mm, no solver failure, no fallback, no safe mode, and the CoM settled
  over the support (within 5 mm of the rest point the step chose and >= 100 mm inside the
  interval of the sites in touch for t >= 3.6 s). The goal is 1.5 x the in-place LIP bound
  m ω d = 5.26 N s, i.e. >= 7.9 N s in both directions. sweeps/biped_push_step_survival.yaml
  is the same search without the slip bound. Measured 2026-12-22 (docs/capture_point_notes.md
  §7): 7.75 / 6.5 N s forward (hierarchical / weighted), 8.25 / 8.25 backward; not
  monotone forward weighted (7.0 fails on slip, the scenario's 7.9 passes).
scenario: ../scenarios/biped_push_step.yaml
duration: 3.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: 0.1, force: [${direction * impulse_Ns / 0.1}, 0.0, 0.0]}]"
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
  contacts.slip_max_mm: {max: 5.0}
  solver.failures: {max: 0}
  fallbacks.total: {max: 0}
  com.position_max_mm: {max: 5.0, after_s: 3.6}
  contacts.com_support_margin_min_mm: {min: 100.0, after_s: 3.6}
axes:
  direction: {grid: [1, -1]}
  formulation: {key: controller.formulation, grid: [hierarchical, weighted]}
  impulse_Ns: {bisect: {low: 0.0, high: 16.0, tolerance: 0.25}}
bounds:
  "m ω d": "14.225 * 3.218 * 0.115"
  "1.5 m ω d": "1.5 * 14.225 * 3.218 * 0.115"
columns: [contacts.support_length_min_mm, contacts.slip_max_mm, contacts.feet_lost_steps,
          contacts.falls, fallbacks.total]
heatmaps:
  - {x: direction, y: formulation, value: impulse_Ns,
     title: "largest 0.1 s impulse [N s] recovered with one step (direction +1 forward, -1 backward)"}
