description: >
  10 s of quiet standing from a slightly perturbed start (torso pitched 0.03 rad forward with
  the legs unchanged, CoM 5 mm ahead of the middle of the feet): the CoM returns to the middle
  of the support and stays there, the feet do not slip.
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_balance.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial:
  # stand with base_pitch += 0.03 and both hips -= 0.03 (feet stay flat on the floor)
  q: [0.0558292573171553, 0.865284064501411, 0.03,
      -0.137454377181649, 0.35, -0.242545622818352,
      -0.137454377181649, 0.35, -0.242545622818352]
references:
  com: {type: setpoint, value: [0.0575, 0.0, 0.94725291]}
duration: 10.0
regression: {duration: 3.0}
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
expect:
  com.position_max_mm: {max: 1.0, after_s: 1.0}
  contacts.slip_max_mm: {max: 0.1}
  contacts.falls: {max: 0}
  contacts.lost_steps: {max: 0}
  solver.failures: {max: 0}
variants:
  weighted:
    controller: {formulation: weighted}
  # the Python path (the reference the kernel is tested against): the same thresholds
  python:
    controller: {backend: python}
