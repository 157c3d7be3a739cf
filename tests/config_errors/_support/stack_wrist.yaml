description: a WAM stack with an orientation-only and a position-only task (pose_waypoints cases)
tasks:
  - {name: limits, type: joint_limits, level: 0, max_acceleration: 20.0}
  - {name: wrist, type: frame_orientation, frame: ee, level: 1, kp: 100}
  - {name: tip, type: frame_position, frame: ee, level: 1, kp: 100}
  - {name: posture, type: posture, level: 2, kp: 25, target: ready}
