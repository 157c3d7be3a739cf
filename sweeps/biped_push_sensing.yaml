description: >
  The largest torso push (0.1 s) the planar biped survives under encoder noise (1e-4 rad or m,
  1e-2 per s) and one period of measurement delay, both ways, by bisection on the impulse
  [N s]; the survival rules of biped_push_limit.yaml.
scenario: ../scenarios/biped_push_robustness.yaml
# the same controller in one C++ call per step (the file's `compiled` variant; tests/
# test_compiled.py holds it to the Python path): about 5 times faster
variant: compiled
duration: 2.8
set:
  - "disturbances=[{body: torso, start: 0.5, duration: 0.1, force: [${direction * impulse_Ns / 0.1}, 0.0, 0.0]}]"
  - "plant.noise={q: ${noise_q}, v: ${100 * noise_q}}"
expect:
  contacts.falls: {max: 0}
  contacts.feet_lost_steps: {max: 0}
  contacts.slip_max_mm: {max: 5.0}
axes:
  direction: {grid: [1, -1]}
  noise_q: {grid: [0.0, 1.0e-4]}
  delay_steps: {key: plant.delay_steps, grid: [0, 1]}
  impulse_Ns: {bisect: {low: 0.0, high: 6.4, tolerance: 0.2}}
columns: [contacts.feet_lost_steps, contacts.slip_max_mm, contacts.falls]
heatmaps:
  - {x: noise_q, y: delay_steps, value: impulse_Ns, split: direction,
     title: "largest survived impulse [N s]"}
