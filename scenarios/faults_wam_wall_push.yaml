description: >
  Fault matrix on the wall push (wam_wall_push's stack and scene, shortened: approach in 0.8 s,
  switch to force control on contact, 10 N from 1.3 s, sliding 0.1 m along the wall from 1.4 s
  to 2.3 s; the compiled backend, the Python path in the `python` variant): one fault per
  variant at 1.6 s, at two severities (the file itself: a 10 ms stale wrist F/T reading).
  Thresholds: no non-finite torque, joint ranges held, every fault detected (within 10 ms for
  the sensor faults), no event outside a fault's window (+0.1 s), the contact never lost, and
  the tool's tangential error back within 2 mm and the normal force within 0.5 N of 10 N
  (wam_wall_push's RMS bounds) within 0.5 s of the fault's end. docs/faults.md has the figures.
robot: robots/wam/wam.xml
scene: robots/wam/scene_wall.xml
stack: tasks/wam_wall_push.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000, backend: compiled}
initial: {q: ready}
references:
  push:
    type: waypoints
    points:
      - {t: 0.0, value: initial}
      - {t: 0.8, value: [0.69, 0.0, 0.4503]}
      - {t: 1.4, value: [0.69, 0.0, 0.4503]}
      - {t: 2.3, value: [0.69, 0.1, 0.4503]}
    orientation: initial
    wrench: {type: setpoint, value: [10, 0, 0, 0, 0, 0]}
duration: 2.3
faults:
  - {type: sensor_stale, sensor: ft_force, start: 1.6, duration: 0.010}
metrics:
  - {type: contact_force, geom: wam_tool_sphere, task: push}
  - {type: fault_recovery, error: push.tangential_error, threshold: 0.002, name: recovery}
  - {type: fault_recovery, error: push.force_error, threshold: 0.5, name: force_recovery}
expect:
  torques.non_finite_steps: {max: 0}
  joints.range_violation_max_rad: {max: 0.001}
  # the QP's torque bounds hold to its tolerance (a weak joint is sent its limit)
  torques.limit_ratio_max: {max: 1.0001}
  push.contact_lost_steps: {max: 0, after_s: 1.5}
  faults.undetected: {max: 0}
  faults.false_positives: {max: 0}
  faults.detection_latency_ms: {max: 10}
  recovery.recovery_s: {max: 0.5}
  force_recovery.recovery_s: {max: 0.5}
  controller.safe_mode: {max: 0}
variants:
  python: {controller: {backend: python}}
  stale_ft_50ms:
    faults: [{type: sensor_stale, sensor: ft_force, start: 1.6, duration: 0.050}]
  nan_ft_10ms:
    faults: [{type: sensor_nan, sensor: ft_force, start: 1.6, duration: 0.010}]
  nan_ft_50ms:
    faults: [{type: sensor_nan, sensor: ft_force, start: 1.6, duration: 0.050}]
  dropout_10ms:
    faults: [{type: encoder_dropout, joint: wam_j4, start: 1.6, duration: 0.010}]
  dropout_50ms:
    faults: [{type: encoder_dropout, joint: wam_j4, start: 1.6, duration: 0.050}]
  spike_small:
    faults: [{type: encoder_spike, joint: wam_j4, start: 1.6, offset: 0.02}]
  spike_large:
    faults: [{type: encoder_spike, joint: wam_j4, start: 1.6, offset: 0.2}]
  stale_torque_10ms:
    faults: [{type: sensor_stale, sensor: tau_wam_j2, start: 1.6, duration: 0.010}]
  stale_torque_50ms:
    faults: [{type: sensor_stale, sensor: tau_wam_j2, start: 1.6, duration: 0.050}]
  weak_half:
    faults: [{type: actuator_weak, joint: wam_j4, start: 1.6, duration: 0.1, fraction: 0.5}]
  weak_fifth:
    faults: [{type: actuator_weak, joint: wam_j4, start: 1.6, duration: 0.1, fraction: 0.2}]
  # J4 sends 7.4 N.m in contact
  saturation_4:
    faults: [{type: actuator_saturation, joint: wam_j4, start: 1.6, duration: 0.1, limit: 4.0}]
  saturation_1_5:
    # infeasible: J4 delivers 1.5 of the 7.4 N.m the push needs for 0.1 s, the tool leaves the
    # wall (measured 52 steps without contact) and comes back
    expect: {push.contact_lost_steps: {max: 100, after_s: 1.5}}
    faults: [{type: actuator_saturation, joint: wam_j4, start: 1.6, duration: 0.1, limit: 1.5}]
  skipped_1:
    faults: [{type: step_skipped, start: 1.6, duration: 0.001}]
  skipped_10:
    # a skipped step is seen at the next step that runs: the latency is the skip's length
    faults: [{type: step_skipped, start: 1.6, duration: 0.010}]
    expect: {faults.detection_latency_ms: {max: 10.5}}
  late_10ms:
    faults: [{type: step_late, start: 1.6, duration: 0.010}]
  late_50ms:
    faults: [{type: step_late, start: 1.6, duration: 0.050}]
