description: >
  Two-link arm, seeds' example 1: push the wall with the static wrench tau = J^T [F, 0]^T alone
  (a force task on the tip, x and y force-controlled without feedback, no motion axes).
tasks:
  - {name: push, type: force, frame: ee, level: 1, force_axes: [true, true, false, false, false, false],
     motion_axes: [false, false, false, false, false, false]}
