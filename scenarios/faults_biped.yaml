description: >
  Fault matrix on the planar biped standing and swaying (biped_sway's stack and first stroke: the
  CoM moves 3 cm forward from 0.5 s to 1.0 s and 6 cm back until 2.0 s; the compiled backend,
  the Python path in the `python` variant): one fault per variant at 1.2 s, at two severities
  (the file itself: a 10 ms encoder dropout on the left knee). Thresholds: no non-finite torque,
  joint ranges held, every fault detected (within 10 ms for the sensor faults), no event outside
  a fault's window (+0.1 s), no fall, no contact lost, and the CoM back within 2 mm of its
  reference within 0.5 s of the fault's end. docs/faults.md has the figures.
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_balance.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000, backend: compiled}
initial: {q: stand}
references:
  com:
    type: waypoints
    points:
      - {t: 0.5, value: [0.0575, 0.0, 0.94725291]}
      - {t: 1.0, value: [0.0875, 0.0, 0.94725291]}
      - {t: 2.0, value: [0.0275, 0.0, 0.94725291]}
duration: 2.5
faults:
  - {type: encoder_dropout, joint: left_knee, start: 1.2, duration: 0.010}
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
  - {type: fault_recovery, error: com.position, threshold: 0.002, name: recovery}
expect:
  torques.non_finite_steps: {max: 0}
  joints.range_violation_max_rad: {max: 0.001}
  contacts.falls: {max: 0}
  contacts.lost_steps: {max: 0}
  faults.undetected: {max: 0}
  faults.false_positives: {max: 0}
  faults.detection_latency_ms: {max: 10}
  recovery.recovery_s: {max: 0.5}
  controller.safe_mode: {max: 0}
variants:
  python: {controller: {backend: python}}
  dropout_50ms:
    faults: [{type: encoder_dropout, joint: left_knee, start: 1.2, duration: 0.050}]
  spike_small:
    faults: [{type: encoder_spike, joint: left_knee, start: 1.2, offset: 0.02}]
  spike_large:
    faults: [{type: encoder_spike, joint: left_knee, start: 1.2, offset: 0.2}]
  stale_torque_10ms:
    faults: [{type: sensor_stale, sensor: tau_left_knee, start: 1.2, duration: 0.010}]
  stale_torque_50ms:
    faults: [{type: sensor_stale, sensor: tau_left_knee, start: 1.2, duration: 0.050}]
  # the left ankle sends 4-8 N.m over [1.2, 1.3] s. The CoM, pushed 9-18 mm off by 0.1 s of a
  # weak ankle, comes back at the CoM task's kp = 30 /s^2 (measured 0.67-0.82 s): bound 0.9 s
  weak_half:
    expect: {recovery.recovery_s: {max: 0.9}}
    faults: [{type: actuator_weak, joint: left_ankle, start: 1.2, duration: 0.1, fraction: 0.5}]
  weak_fifth:
    expect: {recovery.recovery_s: {max: 0.9}}
    faults: [{type: actuator_weak, joint: left_ankle, start: 1.2, duration: 0.1, fraction: 0.2}]
  saturation_3:
    expect: {recovery.recovery_s: {max: 0.9}}
    faults: [{type: actuator_saturation, joint: left_ankle, start: 1.2, duration: 0.1, limit: 3.0}]
  saturation_1:
    expect: {recovery.recovery_s: {max: 0.9}}
    faults: [{type: actuator_saturation, joint: left_ankle, start: 1.2, duration: 0.1, limit: 1.0}]
  skipped_1:
    faults: [{type: step_skipped, start: 1.2, duration: 0.001}]
  skipped_10:
    # a skipped step is seen at the next step that runs: the latency is the skip's length
    faults: [{type: step_skipped, start: 1.2, duration: 0.010}]
    expect: {faults.detection_latency_ms: {max: 10.5}}
  late_10ms:
    faults: [{type: step_late, start: 1.2, duration: 0.010}]
  late_50ms:
    faults: [{type: step_late, start: 1.2, duration: 0.050}]
  # standing (the sway starts at 0.5 s)
  stand_dropout_50ms:
    faults: [{type: encoder_dropout, joint: left_knee, start: 0.2, duration: 0.050}]
  stand_spike_large:
    faults: [{type: encoder_spike, joint: left_knee, start: 0.2, offset: 0.2}]
