description: >
  The CoM sways ±3 cm fore-aft at 0.5 Hz (two periods of minimum-jerk strokes between
  x = 0.0275 and 0.0875 m, over the middle of the feet at 0.0575), then squats 5 cm and rises,
  with both feet flat on the floor: no slip, no contact lost.
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_balance.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: stand}
references:
  com:
    type: waypoints
    points:
      - {t: 0.5, value: [0.0575, 0.0, 0.94725291]}
      - {t: 1.0, value: [0.0875, 0.0, 0.94725291]}
      - {t: 2.0, value: [0.0275, 0.0, 0.94725291]}
      - {t: 3.0, value: [0.0875, 0.0, 0.94725291]}
      - {t: 4.0, value: [0.0275, 0.0, 0.94725291]}
      - {t: 4.5, value: [0.0575, 0.0, 0.94725291]}
      - {t: 6.0, value: [0.0575, 0.0, 0.89725291]}
      - {t: 7.5, value: [0.0575, 0.0, 0.94725291]}
duration: 8.0
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
expect:
  com.position_rms_mm: {max: 2.0}
  contacts.slip_max_mm: {max: 1.0}  # MuJoCo soft-contact creep, measured 0.54
  contacts.lost_steps: {max: 0}
  contacts.falls: {max: 0}
  solver.failures: {max: 0}
variants:
  weighted:
    controller: {formulation: weighted}
