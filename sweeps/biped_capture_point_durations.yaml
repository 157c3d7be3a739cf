description: >
  The largest torso push at t = 0.5 s that the planar biped survives with the capture-point
  balance policy (tasks/biped_capture_point.yaml) on the exact plant, forward and backward,
  hierarchical and weighted QP, push durations 0.05, 0.1 and 0.2 s, by bisection on the
  impulse I = F T [N s], each against its own LIP bound (issue 17): the impulsive in-place
  bound m ω d (m = 14.225 kg, ω = sqrt(g / z) = 3.218 /s at z = 0.9473 m, d = 0.115 m from
  the CoM to the heel and to the toe) and the finite-duration bound of a push of constant force
  over T with the CoP at the edge from its first instant, I_T = m ω d · ωT / (1 − e^(−ωT)).
  Survived: no fall, no step (no foot entirely off the floor), foot slip <= 5 mm, no solver
  failure, no fallback, no safe mode. Measured 2026-12-22 (docs/capture_point_notes.md §6):
  4.5 / 4.75 / 5.25 N s at T = 0.05 / 0.1 / 0.2 s in all four direction × formulation
  cases, 85 / 90 / 100 % of m ω d and 79 / 77 / 74 % of I_T; the same with the stack's
  horizontal integral ki_x 8 (§8).
scenario: ../scenarios/biped_capture_point.yaml
duration: 2.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: ${push_s}, force: [${direction * impulse_Ns / push_s}, 0.0, 0.0]}]"
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
  contacts.slip_max_mm: {max: 5.0}
  solver.failures: {max: 0}
  fallbacks.total: {max: 0}
axes:
  direction: {grid: [1, -1]}
  formulation: {key: controller.formulation, grid: [hierarchical, weighted]}
  push_s: {grid: [0.05, 0.1, 0.2]}
  impulse_Ns: {bisect: {low: 0.0, high: 8.0, tolerance: 0.25}}
bounds:
  "m ω d": "14.225 * 3.218 * 0.115"
  "I_T": "14.225 * 3.218 * 0.115 * 3.218 * push_s / (1 - exp(-3.218 * push_s))"
columns: [contacts.feet_lost_steps, contacts.slip_max_mm, contacts.falls, fallbacks.total]
heatmaps:
  - {x: push_s, y: formulation, value: impulse_Ns, split: direction,
     title: "largest survived impulse [N s] (direction +1 forward, -1 backward)"}
