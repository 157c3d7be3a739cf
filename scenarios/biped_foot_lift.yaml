description: >
  Feet staggered (left ahead): the CoM shifts over the front foot and 3 cm down, the rear
  (right) foot's contacts are released with a 0.3 s force ramp (150 N -> 0), the foot is lifted
  5 cm, held 1 s, put down, its contacts are made again and the CoM shifts back and up.
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_foot_lift.yaml
controller: {formulation: weighted, solver: proxsuite, rate_hz: 1000}
initial: {q: stagger}
references:
  com:
    type: waypoints
    points:
      - {t: 0.3, value: [0.0575, 0.0, 0.93593042]}
      # 3 cm lower over the front foot: at the standing height the rear leg would have to
      # stretch to its knee limit (q = 0, a singular leg) to keep the foot down during the shift
      - {t: 1.8, value: [0.1575, 0.0, 0.90593042]}
      - {t: 5.0, value: [0.1575, 0.0, 0.90593042]}
      - {t: 6.5, value: [0.0575, 0.0, 0.93593042]}
  swing:
    type: pose_waypoints
    points:
      - {t: 2.3, position: [-0.1, -0.12, 0.04], orientation: initial}
      - {t: 3.0, position: [-0.1, -0.12, 0.09]}
      - {t: 4.0, position: [-0.1, -0.12, 0.09]}
      - {t: 4.7, position: [-0.1, -0.12, 0.04]}
duration: 7.0
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
expect:
  swing.position_rms_mm: {max: 5.0}
  contacts.slip_max_mm: {max: 5.0}
  contacts.falls: {max: 0}
  solver.failures: {max: 0}
  # the force ramps bound the torque jump at release and touchdown to
  # ||S J_c^T|| * fz_max * dt / duration summed over the two rear contacts, 0.96 N.m here
  # (tests/test_biped.py computes it); measured 0.42 N.m at the end of the release ramp
  contacts.torque_jump_max_Nm: {max: 1.0}
variants:
  hierarchical:
    controller: {formulation: hierarchical}
    overrides: {torso: {level: 1, weight: 1.0}}
