description: >
  The largest torso push the planar biped survives (biped_push_robustness's controller),
  by bisection on the impulse I = F T [N s], against push direction, link-mass scale of the
  plant and push duration T. Survived: no fall, no step (no foot entirely off the floor), foot
  slip <= 5 mm, no solver failure, no safe mode (the balance rules).
scenario: ../scenarios/biped_push_robustness.yaml
# the push at t = 0.5 s, then 2 s to show a late fall or step (the scenario's full 3.8 s run
# less the time its recovery check needs, which is not judged here)
duration: 2.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: ${push_s}, force: [${direction * impulse_Ns / push_s}, 0.0, 0.0]}]"
# Survival only. The scenario's CoM-recovery thresholds are left out: under mass mismatch a PD
# CoM task settles at a steady offset |dm/m| g / K_p from its reference (1.2 x: 55 mm; see the
# scenario's links_1.2) that says nothing about the push.
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
  contacts.slip_max_mm: {max: 5.0}
axes:
  direction: {grid: [1, -1]}
  mass_scale: {key: plant.mass_scale, grid: [0.9, 1.0, 1.1, 1.2]}
  push_s: {grid: [0.1, 0.2]}
  impulse_Ns: {bisect: {low: 0.0, high: 6.4, tolerance: 0.2}}
columns: [contacts.feet_lost_steps, contacts.slip_max_mm, contacts.falls]
heatmaps:
  - {x: direction, y: mass_scale, value: impulse_Ns, split: push_s,
     title: "largest survived impulse [N s] (direction +1 forward, -1 backward)"}
