description: >
  Planar biped push recovery in place with a capture-point balance policy (issue 17): hard
  contacts (heel, toe of each foot) with friction and torque limits; the CoM's acceleration
  from the capture point's error with the CoP kept inside the feet (ankle strategy), the rest
  asked of the centroidal angular momentum where the CoP saturates (hip strategy), integral
  action on the CoM; the torso's pitch and an equal share of the weight between the contacts
  (which fixes the split between the feet, free in the sagittal plane) beside it; angular
  momentum and posture below.
tasks:
  - {name: left_heel,   type: point_contact, frame: left_heel,  friction: 0.9, fz_min: 5.0, level: 0}
  - {name: left_toe,    type: point_contact, frame: left_toe,   friction: 0.9, fz_min: 5.0, level: 0}
  - {name: right_heel,  type: point_contact, frame: right_heel, friction: 0.9, fz_min: 5.0, level: 0}
  - {name: right_toe,   type: point_contact, frame: right_toe,  friction: 0.9, fz_min: 5.0, level: 0}
  - {name: torques,     type: torque_limits, level: 0}
  - {name: com,         type: capture_point, support: [left_heel, left_toe, right_heel, right_toe],
     fz_min: 5.0, cop_margin: 0.0, k_xi: 10.0, kp: [30, 30, 300], ki: [8, 0, 1000],
     integral_limit: [3, 3, 5], hip_gain: 0.0,
     mask: [true, false, true], level: 1, weight: 1.0}
  - {name: torso,       type: frame_orientation, frame: torso, mask: [false, true, false],
     kp: 25, level: 1, weight: 1.0e-2}
  - {name: momentum,    type: angular_momentum, kp: 10, level: 2, weight: 1.0e-3}
  - {name: posture,     type: posture, kp: 25, target: stand, level: 2, weight: 1.0e-3}
  - {name: forces,      type: contact_force_share, level: 1, weight: 1.0e-5}
