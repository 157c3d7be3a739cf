description: >
  Planar biped push recovery with one step (issue 17, biped_push_step): the capture-point
  balance stack (tasks/biped_capture_point.yaml) plus a capture step of the right foot. When the
  capture point leaves the CoP range of the feet, the right foot's contacts are released with a
  force ramp, the foot swings to a touchdown point computed from the capture point at lift-off
  (the LIP's xi(T) = p + (xi0 - p) e^(omega T), wbc/tasks/capture_step.py), its contacts are made
  with ramps, and the CoM reference moves to the middle of the new support. The right foot's
  contacts carry fz_max 150 N (their ramps bound the rate at which the load moves: 150 N over
  release_duration, 15 ms: a short ramp leaves less time for the capture point to diverge);
  the CoM task's support follows the active contacts. The step and the torso (weight 1: the
  swing leg's reaction pitches it) sit at level 1 beside the CoM: at level 2 the hierarchy
  leaves the step no freedom. Step parameters chosen by a search on slip (the creep of the
  soft contact under the braking force; docs/capture_point_notes.md §7).
tasks:
  - {name: left_heel,   type: point_contact, frame: left_heel,  friction: 0.9, fz_min: 5.0, level: 0}
  - {name: left_toe,    type: point_contact, frame: left_toe,   friction: 0.9, fz_min: 5.0, level: 0}
  - {name: right_heel,  type: point_contact, frame: right_heel, friction: 0.9, fz_min: 5.0,
     fz_max: 150.0, release_duration: 0.015, level: 0}
  - {name: right_toe,   type: point_contact, frame: right_toe,  friction: 0.9, fz_min: 5.0,
     fz_max: 150.0, release_duration: 0.015, level: 0}
  - {name: torques,     type: torque_limits, level: 0}
  - {name: com,         type: capture_point, support: [left_heel, left_toe, right_heel, right_toe],
     fz_min: 5.0, cop_margin: 0.0, k_xi: 10.0, kp: [30, 30, 300], ki: [3, 0, 1000],
     integral_limit: [3, 3, 5], hip_gain: 0.0,
     mask: [true, false, true], level: 1, weight: 1.0}
  - {name: torso,       type: frame_orientation, frame: torso, mask: [false, true, false],
     kp: 25, level: 1, weight: 1.0}
  - {name: step,        type: capture_step, frame: right_foot, contacts: [right_heel, right_toe],
     balance: com, swing_time: 0.3, swing_height: 0.05, com_height: 0.85, settle_time: 1.9,
     landing_offset: 0.0275, replan_until: 0.6,
     mask: [true, false, true, false, true, false], kp: 400, level: 1, weight: 1.0}
  - {name: momentum,    type: angular_momentum, kp: 10, level: 2, weight: 1.0e-3}
  - {name: posture,     type: posture, kp: 25, target: stand, level: 2, weight: 1.0e-3}
  - {name: forces,      type: contact_force_share, level: 1, weight: 1.0e-5}
