description: >
  External-force estimation from the joint torque sensors (tau_wam_j*): known force steps of 10 to
  30 N on the tool (Disturbance on wam_tool, plant only; the controller does not know them) while
  the tool traces the wam_circle path (this file; wam_force_estimation_hold.yaml holds the pose). Static
  estimate F = -(J J^T)^-1 J (tau - g) (judged at rest, in `hold`) and a generalised-momentum
  observer (K_O = 200 /s; judged in motion, 50 ms after each step), against the applied force
  (truth: the disturbance at the tool's CoM, which is the tool_tip site where both estimates are
  taken, so there is no moment arm to transport). The stack (tasks/wam_force_estimation.yaml) holds
  the tool stiffly, so that the pushes are balanced by the controller's feedback and deflect the
  tool by <= 12 mm / 2.2 deg: no joint reaches its range (a joint-limit constraint force would
  show up as external torque). "At rest": |v| < 0.002 rad/s, 50 ms or more after a step.
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_force_estimation.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool: {type: setpoint, value: initial, orientation: initial}
disturbances:
  - {body: wam_tool, start: 0.3, duration: 0.7, force: [10.0, 0.0, 0.0]}
  - {body: wam_tool, start: 1.2, duration: 0.7, force: [0.0, 15.0, -10.0]}
  - {body: wam_tool, start: 2.1, duration: 0.7, force: [-15.0, 10.0, -10.0]}
  - {body: wam_tool, start: 3.0, duration: 0.7, force: [0.0, 0.0, -30.0]}
metrics:
  - {type: wrench_estimation, frame: tool_tip, name: est, gain: 200.0, rest_speed: 0.002,
     settle_s: 0.05}
duration: 4.0
expect:
  est.static_rel_error_max: {max: 0.02}
  est.observer_rms_rel: {max: 0.05}
  joints.range_violation_max_rad: {max: 0.0}
  est.rest_samples: {min: 1000}
  solver.failures: {max: 0}
variants:
  weighted: {controller: {formulation: weighted}}
  links_1.1_identified:
    # the plant's links 10 % heavier than the controller's nominal model; the controller and the
    # estimators use the model identified on that plant (robots/wam/identified_links_1.1.yaml:
    # wbc identify scenarios/wam_force_estimation_hold.yaml --set plant.mass_scale=1.1 --out …;
    # its g(q) within 0.002 %, M(q) within 0.18 % of MuJoCo's at 50 random states). With the
    # nominal model on this plant the hold gives static 30.7 % and observer 14.5 %, the circle
    # observer 15.4 % (2026-12-22): both fail.
    plant: {mass_scale: 1.1}
    controller: {model_parameters: robots/wam/identified_links_1.1.yaml}
  links_1.1_identified_noisy:
    # links_1.1_identified from measured signals: encoder noise (1e-5 rad, 1e-3 rad/s) and
    # joint torque sensors with 0.02 N m noise (their models, wbc/sensor_model.py). The static
    # estimate is the mean over 50 ms at rest (static_window_s): one sample alone was 10.8 %
    # off at its worst. Judged only where the whole window is at rest under one force, so
    # fewer samples count: 734 here, and the bound on them is 500 (the noise-free cases keep
    # 1000). Static 0.61 %, observer 3.8 %; the nominal model on the same plant and signals:
    # 30.7 % and 15.0 % (2026-12-22).
    plant:
      mass_scale: 1.1
      noise: {q: 1.0e-5, v: 1.0e-3}
      sensors: {tau_wam_j1: {noise: 0.02}, tau_wam_j2: {noise: 0.02}, tau_wam_j3: {noise: 0.02},
                tau_wam_j4: {noise: 0.02}, tau_wam_j5: {noise: 0.02}, tau_wam_j6: {noise: 0.02},
                tau_wam_j7: {noise: 0.02}}
    controller: {model_parameters: robots/wam/identified_links_1.1.yaml}
    metrics:
      - {type: wrench_estimation, frame: tool_tip, name: est, gain: 200.0, rest_speed: 0.002,
         settle_s: 0.05, static_window_s: 0.05}
    expect: {est.rest_samples: {min: 500}}
  osc: {controller: {formulation: osc}}
