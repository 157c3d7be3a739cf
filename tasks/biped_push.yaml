description: >
  Planar biped push recovery in place: hard contacts (heel, toe of each foot) with friction and
  torque limits; the CoM first; torso pitch, centroidal angular momentum and posture below it,
  so that the torso may pitch (hip strategy) while the CoP is at the edge of the feet (ankle
  strategy); an equal share of the weight between the contacts last.
tasks:
  - {name: left_heel,   type: point_contact, frame: left_heel,  friction: 0.9, fz_min: 5.0, level: 0}
  - {name: left_toe,    type: point_contact, frame: left_toe,   friction: 0.9, fz_min: 5.0, level: 0}
  - {name: right_heel,  type: point_contact, frame: right_heel, friction: 0.9, fz_min: 5.0, level: 0}
  - {name: right_toe,   type: point_contact, frame: right_toe,  friction: 0.9, fz_min: 5.0, level: 0}
  - {name: torques,     type: torque_limits, level: 0}
  - {name: com,         type: com, mask: [true, false, true], kp: 30, level: 1, weight: 1.0}
  - {name: torso,       type: frame_orientation, frame: torso, mask: [false, true, false],
     kp: 25, level: 2, weight: 1.0e-2}
  - {name: momentum,    type: angular_momentum, kp: 10, level: 2, weight: 1.0e-3}
  - {name: posture,     type: posture, kp: 25, target: stand, level: 2, weight: 1.0e-3}
  - {name: forces,      type: contact_force_share, level: 2, weight: 1.0e-5}
