description: >
  The WAM's tool is welded to a fixture (scene_fixture.xml) and the arm applies the wrench
  F = (5, -5, 10) N, M = (0.5, 0.5, 0.2) N m (world axes, about the flange) in steps and ramps:
  step up at 0.3 s, ramp down to half over 1.5-2.5 s, step back up at 3.0 s. Closed loop on the
  wrist F/T sensor; truth = MuJoCo's weld constraint force. Variant `baseline` is the seeds'
  example-2 law tau = tau_g + J_lin^T F + J_rot^T M (no feedback); `*_mismatch` runs both with 10 %
  heavier links in the plant, where only the closed loop holds the 5 %.
robot: robots/wam/wam.xml
scene: robots/wam/scene_fixture.xml
stack: tasks/wam_wrench.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  wrench:
    wrench:
      type: waypoints
      points:
        - {t: 0.0,  value: [0, 0, 0, 0, 0, 0]}
        - {t: 0.3,  value: [0, 0, 0, 0, 0, 0]}
        - {t: 0.31, value: [5, -5, 10, 0.5, 0.5, 0.2]}
        - {t: 1.5,  value: [5, -5, 10, 0.5, 0.5, 0.2]}
        - {t: 2.5,  value: [2.5, -2.5, 5, 0.25, 0.25, 0.1]}
        - {t: 3.0,  value: [2.5, -2.5, 5, 0.25, 0.25, 0.1]}
        - {t: 3.01, value: [5, -5, 10, 0.5, 0.5, 0.2]}
metrics:
  - {type: constraint_wrench, frame: ee, task: wrench}
duration: 4.0
expect:
  wrench.force_rel_error: {max: 0.05, after_s: 0.8}
  wrench.moment_rel_error: {max: 0.05, after_s: 0.8}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  baseline:
    overrides:
      wrench: {force_kp: 0.0, force_ki: 0.0, force_damping: 0.0, force_sensor: null,
               torque_sensor: null}
  mismatch:
    plant: {mass_scale: 1.1}
  baseline_mismatch:
    overrides:
      wrench: {force_kp: 0.0, force_ki: 0.0, force_damping: 0.0, force_sensor: null,
               torque_sensor: null}
    plant: {mass_scale: 1.1}
    expect:
      wrench.force_rel_error: {max: 1.0, after_s: 0.8}   # reported, not a target: open loop
      wrench.moment_rel_error: {max: 1.0, after_s: 0.8}
