description: >
  Planar biped, feet staggered (left ahead): the right (rear) foot's heel and toe contacts are
  released with a force ramp, the foot is lifted by the swing task and put down, and its
  contacts are made again. CoM and swing foot first; torso, momentum and posture below (a scenario may
  override the torso's level).
tasks:
  - {name: left_heel,   type: point_contact, frame: left_heel,  friction: 0.8, fz_min: 1.0, level: 0}
  - {name: left_toe,    type: point_contact, frame: left_toe,   friction: 0.8, fz_min: 1.0, level: 0}
  - {name: right_heel,  type: point_contact, frame: right_heel, friction: 0.8, fz_min: 1.0,
     fz_max: 150.0, release_at: 2.0, release_duration: 0.3, contact_at: 4.7, level: 0}
  - {name: right_toe,   type: point_contact, frame: right_toe,  friction: 0.8, fz_min: 1.0,
     fz_max: 150.0, release_at: 2.0, release_duration: 0.3, contact_at: 4.7, level: 0}
  - {name: torques,     type: torque_limits, level: 0}
  - {name: com,         type: com, mask: [true, false, true], kp: 30, level: 1, weight: 1.0}
  - {name: swing,       type: swing_foot, frame: right_foot, contacts: [right_heel, right_toe],
     mask: [true, false, true, false, true, false],
     kp: 400, level: 2, weight: 1.0}
  - {name: torso,       type: frame_orientation, frame: torso, mask: [false, true, false],
     kp: 400, level: 2, weight: 1.0}
  - {name: momentum,    type: angular_momentum, kp: 10, level: 2, weight: 1.0e-3}
  - {name: posture,     type: posture, kp: 25, target: stagger, level: 2, weight: 1.0e-3}
  - {name: forces,      type: contact_force_share, level: 2, weight: 1.0e-5}
