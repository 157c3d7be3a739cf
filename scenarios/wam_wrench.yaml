description: >
  The WAM's tool is welded to a fixture (scene_fixture.xml) and the arm applies the wrench
  F = (5, -5, 10) N, M = (0.5, 0.5, 0.2) N m (world axes, about the flange) in steps and ramps:
  step up at 0.3 s, ramp down to half over 1.5-2.5 s, step back up at 3.0 s. Closed loop on the
  wrist F/T sensor; truth = MuJoCo's weld constraint force (the joints' dry friction taken out).
  The headline case (this file) is the mismatched plant: links 10 % heavier than the
  controller's model and the F/T sensor reading as an ATI Gamma SI-65-5 (wbc/sensor_model.py).
  `baseline` is the seeds' example-2 law tau = tau_g + J_lin^T F + J_rot^T M (no feedback) on
  that plant, which must fail (28 % / 8.9 %); `identified` and `baseline_identified` control it
  with the model identified on it (robots/wam/identified_links_1.1.yaml), with which the open
  loop holds the 5 % too; `exact_plant*` run both on a plant equal to the model.
  With joint friction added (plant.joint_friction 0.5 N m, joint_damping 0.2 N m s/rad, as in
  wam_force_estimation's variant) the goal is not met, so it is not a variant here (2026-12-22,
  wbc run scenarios/wam_wrench.yaml --set plant.joint_friction=0.5 --set
  plant.joint_damping=0.2): closed loop 5.0 % force, 17.2 % moment, the same with the model
  identified with friction; the friction's stick-slip at the wrist (0.5 N m per joint, as large
  as the commanded moment) makes the PI loop hunt, and the step at 3.0 s waits for breakaway.
  Raising force_ki to 1000 gives 1.8 % / 5.8 % (and 1.4 % / 4.8 % with force_kp 1.0, next to
  instability at 1.5): not kept. Open loop: 28.8 % / 24.7 %.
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
plant:
  mass_scale: 1.1
  sensors:
    ft_force: {preset: ati_gamma_si_65_5_force}
    ft_torque: {preset: ati_gamma_si_65_5_torque}
variants:
  baseline:
    overrides:
      wrench: {force_kp: 0.0, force_ki: 0.0, force_damping: 0.0, force_sensor: null,
               torque_sensor: null}
    expect:
      # the open loop must fail on the mismatched plant: only feedback (or identification)
      # holds the 5 %
      wrench.force_rel_error: !replace {min: 0.05, after_s: 0.8}
      wrench.moment_rel_error: !replace {min: 0.05, after_s: 0.8}
  identified:
    # the model identified on this plant (wbc identify scenarios/wam_force_estimation_hold.yaml
    # --set plant.mass_scale=1.1 --out robots/wam/identified_links_1.1.yaml)
    controller: {model_parameters: robots/wam/identified_links_1.1.yaml}
  baseline_identified:
    controller: {model_parameters: robots/wam/identified_links_1.1.yaml}
    overrides:
      wrench: {force_kp: 0.0, force_ki: 0.0, force_damping: 0.0, force_sensor: null,
               torque_sensor: null}
  exact_plant:
    plant: !replace {}
  exact_plant_baseline:
    plant: !replace {}
    overrides:
      wrench: {force_kp: 0.0, force_ki: 0.0, force_damping: 0.0, force_sensor: null,
               torque_sensor: null}
