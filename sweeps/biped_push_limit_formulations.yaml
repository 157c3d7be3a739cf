description: >
  The largest 0.1 s torso push at t = 0.5 s that the planar biped of biped_push.yaml survives
  on the exact plant, forward and backward, with the hierarchical and the weighted QP, by
  bisection on the impulse I = F T [N s]. Survived: the balance rules of biped_push_limit.yaml
  (no fall, no step, foot slip <= 5 mm, no solver failure, no safe mode).
scenario: ../scenarios/biped_push.yaml
duration: 2.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: 0.1, force: [${direction * impulse_Ns / 0.1}, 0.0, 0.0]}]"
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
  contacts.slip_max_mm: {max: 5.0}
axes:
  direction: {grid: [1, -1]}
  formulation: {key: controller.formulation, grid: [hierarchical, weighted]}
  impulse_Ns: {bisect: {low: 0.0, high: 6.4, tolerance: 0.2}}
columns: [contacts.feet_lost_steps, contacts.slip_max_mm, contacts.falls]
heatmaps:
  - {x: direction, y: formulation, value: impulse_Ns,
     title: "largest survived 0.1 s impulse [N s] (direction +1 forward, -1 backward)"}
