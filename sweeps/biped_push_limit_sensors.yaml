description: >
  The largest 0.1 s torso push the planar biped survives (biped_push_robustness's controller)
  with the sensors a real robot has: encoder noise (1e-4 rad or m, 1e-2 per s) and one period
  of measurement delay, on the exact plant and with its links 1.2 x heavier, by bisection on
  the impulse I = F T [N s], forward and backward. Survived: the balance rules of
  biped_push_limit.yaml (no fall, no step, foot slip <= 5 mm, no solver failure, no safe mode).
scenario: ../scenarios/biped_push_robustness.yaml
duration: 2.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: 0.1, force: [${direction * impulse_Ns / 0.1}, 0.0, 0.0]}]"
  - "plant.noise={q: ${noise * 0.0001}, v: ${noise * 0.01}}"
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
  contacts.slip_max_mm: {max: 5.0}
axes:
  direction: {grid: [1, -1]}
  noise: {grid: [0, 1]}
  delay_steps: {key: plant.delay_steps, grid: [0, 1]}
  mass_scale: {key: plant.mass_scale, grid: [1.0, 1.2]}
  impulse_Ns: {bisect: {low: 0.0, high: 6.4, tolerance: 0.2}}
columns: [contacts.feet_lost_steps, contacts.slip_max_mm, contacts.falls]
heatmaps:
  - {x: direction, y: mass_scale, value: impulse_Ns, split: noise,
     title: "largest survived 0.1 s impulse [N s] with and without encoder noise"}
