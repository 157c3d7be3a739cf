description: >
  Fault matrix on the WAM circle (wam_circle's stack, reference and gains; the compiled backend,
  the Python path in the `python` variant): one fault per variant at 0.6 s, at two severities
  (the file itself: a 10 ms encoder dropout on the shoulder J2). Thresholds: no non-finite torque,
  joint ranges held, every fault detected (within 10 ms for the sensor faults), no event outside
  a fault's window (+0.1 s), and the tool back within wam_circle's 2 mm within 0.5 s of the
  fault's end. Measured figures: docs/faults.md (python -m benchmarks.faults_table).
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000, backend: compiled}
initial: {q: ready}
references:
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.10, plane: xz, frequency_hz: 0.5,
         orientation: initial}
duration: 1.4
faults:
  - {type: encoder_dropout, joint: wam_j2, start: 0.6, duration: 0.010}
metrics:
  - {type: fault_recovery, error: tool.position, threshold: 0.002, name: recovery}
expect:
  torques.non_finite_steps: {max: 0}
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  faults.undetected: {max: 0}
  faults.false_positives: {max: 0}
  faults.detection_latency_ms: {max: 10}
  recovery.recovery_s: {max: 0.5}
  controller.safe_mode: {max: 0}
variants:
  python: {controller: {backend: python}}
  dropout_50ms:
    faults: [{type: encoder_dropout, joint: wam_j2, start: 0.6, duration: 0.050}]
  spike_small:
    faults: [{type: encoder_spike, joint: wam_j4, start: 0.6, offset: 0.02}]
  spike_large:
    faults: [{type: encoder_spike, joint: wam_j4, start: 0.6, offset: 0.2}]
  stale_torque_10ms:
    faults: [{type: sensor_stale, sensor: tau_wam_j2, start: 0.6, duration: 0.010}]
  stale_torque_50ms:
    faults: [{type: sensor_stale, sensor: tau_wam_j2, start: 0.6, duration: 0.050}]
  # J2 sends 8.6-9.8 N.m over [0.6, 0.7] s; the actuator faults last 0.1 s
  weak_half:
    faults: [{type: actuator_weak, joint: wam_j2, start: 0.6, duration: 0.1, fraction: 0.5}]
  weak_fifth:
    faults: [{type: actuator_weak, joint: wam_j2, start: 0.6, duration: 0.1, fraction: 0.2}]
  saturation_6:
    faults: [{type: actuator_saturation, joint: wam_j2, start: 0.6, duration: 0.1, limit: 6.0}]
  saturation_3:
    faults: [{type: actuator_saturation, joint: wam_j2, start: 0.6, duration: 0.1, limit: 3.0}]
  skipped_1:
    faults: [{type: step_skipped, start: 0.6, duration: 0.001}]
  skipped_10:
    # a skipped step is seen at the next step that runs: the latency is the skip's length
    faults: [{type: step_skipped, start: 0.6, duration: 0.010}]
    expect: {faults.detection_latency_ms: {max: 10.5}}
  late_10ms:
    faults: [{type: step_late, start: 0.6, duration: 0.010}]
  late_50ms:
    faults: [{type: step_late, start: 0.6, duration: 0.050}]
