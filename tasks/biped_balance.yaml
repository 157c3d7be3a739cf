description: >
  Planar biped balancing on four point contacts (heel and toe of each foot): hard contacts
  with friction and torque limits; CoM (x, z) and torso pitch first; centroidal angular
  momentum and posture next; an equal share of the weight between the contacts last.
tasks:
  - {name: left_heel,   type: point_contact, frame: left_heel,  friction: 0.8, fz_min: 1.0, level: 0}
  - {name: left_toe,    type: point_contact, frame: left_toe,   friction: 0.8, fz_min: 1.0, level: 0}
  - {name: right_heel,  type: point_contact, frame: right_heel, friction: 0.8, fz_min: 1.0, level: 0}
  - {name: right_toe,   type: point_contact, frame: right_toe,  friction: 0.8, fz_min: 1.0, level: 0}
  - {name: torques,     type: torque_limits, level: 0}
  - {name: com,         type: com, mask: [true, false, true], kp: 30, level: 1, weight: 1.0}
  - {name: torso,       type: frame_orientation, frame: torso, mask: [false, true, false],
     kp: 100, level: 1, weight: 1.0}
  - {name: momentum,    type: angular_momentum, kp: 10, level: 2, weight: 1.0e-3}
  - {name: posture,     type: posture, kp: 25, target: stand, level: 2, weight: 1.0e-3}
  - {name: forces,      type: contact_force_share, level: 3, weight: 1.0e-5}
