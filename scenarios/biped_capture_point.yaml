description: >
  A horizontal push on the torso for 0.1 s at t = 0.5 s, forward (this file) or backward
  (variant); the biped must stay in place: no fall, no step (no foot off the floor; rocking on toes or heels
  is allowed), slip <= 5 mm,
  CoM back within 5 mm of the middle of the feet 3 s after the push. The impulse here is the
  largest survived in the push sweep `wbc sweep sweeps/biped_push_limit_formulations.yaml`
  (bisection to 0.2 N·s; a run with a solver failure fails) minus a margin; the LIP in-place
  bound is m·ω·d = 14.225·3.218·0.115 = 5.26 N·s each way. Measured: forward hierarchical
  3.0 N·s (57 %), weighted 3.2 N·s (61 %); backward hierarchical 2.2 N·s (42 %), weighted
  4.2 N·s (80 %). Set here: forward 2.6 / 3.0, backward 1.6 / 4.0 N·s (hierarchical /
  weighted). What limits it: the CoM task is a PD
  regulator, not a capture-point policy; fz_min = 5 N per point keeps the CoP 1.7 cm inside
  the edge; the torque on the torso during the 0.1 s push (F·1.07 m) is unknown to the
  controller and rocks the feet; the hierarchical QP's level-1 solve hits max_iter once the
  CoP saturates.
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_capture_point.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: stand}
references:
  com: {type: setpoint, value: [0.0575, 0.0, 0.94725291]}
disturbances:
  - {body: torso, start: 0.5, duration: 0.1, force: [26.0, 0.0, 0.0]}
duration: 3.8
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
expect:
  com.position_max_mm: {max: 5.0, after_s: 3.6}
  contacts.slip_max_mm: {max: 5.0}
  contacts.feet_lost_steps: {max: 0}
  contacts.falls: {max: 0}
  solver.failures: {max: 0}
variants:
  backward:
    disturbances:
      - {body: torso, start: 0.5, duration: 0.1, force: [-16.0, 0.0, 0.0]}
  weighted:
    controller: {formulation: weighted}
    disturbances:
      - {body: torso, start: 0.5, duration: 0.1, force: [30.0, 0.0, 0.0]}
  weighted_backward:
    controller: {formulation: weighted}
    disturbances:
      - {body: torso, start: 0.5, duration: 0.1, force: [-40.0, 0.0, 0.0]}
