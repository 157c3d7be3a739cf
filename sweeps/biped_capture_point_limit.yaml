description: >
  The largest torso push at t = 0.5 s that the planar biped survives with the capture-point
  balance policy (tasks/biped_capture_point.yaml, scenarios/biped_capture_point.yaml) on the
  exact plant, forward and backward, hierarchical and weighted QP, 0.1 s push, by bisection on
  the impulse I = F T [N s]. Survived: no fall, no step (no foot entirely off the floor), foot
  slip <= 5 mm, no solver failure or fallback, no safe mode. LIP in-place bound m ω d =
  5.26 N s (impulsive), 6.15 N s for a 0.1 s push with the CoP at the edge throughout.
scenario: ../scenarios/biped_capture_point.yaml
duration: 2.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: ${push_s}, force: [${direction * impulse_Ns / push_s}, 0.0, 0.0]}]"
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
  contacts.slip_max_mm: {max: 5.0}
axes:
  direction: {grid: [1, -1]}
  formulation: {key: controller.formulation, grid: [hierarchical, weighted]}
  push_s: {grid: [0.1]}
  impulse_Ns: {bisect: {low: 0.0, high: 6.4, tolerance: 0.2}}
columns: [contacts.feet_lost_steps, contacts.slip_max_mm, contacts.falls]
heatmaps:
  - {x: direction, y: formulation, value: impulse_Ns,
     title: "largest survived 0.1 s impulse [N s] (direction +1 forward, -1 backward)"}
