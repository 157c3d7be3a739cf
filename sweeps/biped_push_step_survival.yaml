description: >
  sweeps/biped_push_step.yaml without the slip bound (issue 17): the largest 0.1 s torso push
  the planar biped survives with one step (no fall, no foot lost once its contact is back at
  full bounds, no solver failure, no fallback, no safe mode, the CoM settled over the support
  for t >= 3.6 s), slip reported in a column, because the scenario's slip goal (<= 5 mm) is
  met only at its edge (docs/capture_point_notes.md §7). Not the issue's criterion: the
  issue's figure is sweeps/biped_push_step.yaml's. Measured 2026-12-22: 8.0 / 8.0 N s
  forward (hierarchical / weighted), 8.25 / 8.5 backward; above them a foot is lost.
scenario: ../scenarios/biped_push_step.yaml
duration: 3.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: 0.1, force: [${direction * impulse_Ns / 0.1}, 0.0, 0.0]}]"
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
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
