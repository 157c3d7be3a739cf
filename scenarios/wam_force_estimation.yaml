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
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.10, plane: xz, frequency_hz: 0.5,
         orientation: initial}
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
  est.observer_rms_rel: {max: 0.05}
  joints.range_violation_max_rad: {max: 0.0}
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
  links_1.1_friction_identified:
    # links 10 % heavier and joint friction (viscous 0.2 N m s/rad, Coulomb 0.5 N m on every
    # joint); the model identified on that plant (robots/wam/identified_links_1.1_friction.yaml,
    # wbc identify … --set plant.joint_friction=0.5 --set plant.joint_damping=0.2: g within
    # 0.73 %, M within 1.05 %, friction found on joints 1-6, not on joint 7), whose friction the
    # observer takes out of the measured torques: observer 3.7 % (nominal model: 24.1 %). The
    # hold (wam_force_estimation_hold.yaml) on that plant gives 6.7 % (nominal 17.5 %): at rest
    # the Coulomb friction is anywhere in ±0.5 N m, which no model knows; not a variant there.
    plant: {mass_scale: 1.1, joint_friction: 0.5, joint_damping: 0.2}
    controller: {model_parameters: robots/wam/identified_links_1.1_friction.yaml}
  links_1.1_identified_noisy:
    # links_1.1_identified from measured signals: encoder noise (1e-5 rad, 1e-3 rad/s) and
    # joint torque sensors with 0.02 N m noise: observer 3.8 % (2026-12-22)
    plant:
      mass_scale: 1.1
      noise: {q: 1.0e-5, v: 1.0e-3}
      sensors: {tau_wam_j1: {noise: 0.02}, tau_wam_j2: {noise: 0.02}, tau_wam_j3: {noise: 0.02},
                tau_wam_j4: {noise: 0.02}, tau_wam_j5: {noise: 0.02}, tau_wam_j6: {noise: 0.02},
                tau_wam_j7: {noise: 0.02}}
    controller: {model_parameters: robots/wam/identified_links_1.1.yaml}
  links_1.1_friction_identified_noisy:
    # links_1.1_friction_identified from the same measured signals: observer 4.97 % (seeds 1
    # and 2: 4.88 %, 4.99 %; close to the 5 % goal); the nominal model on the same plant and
    # signals: 24.3 % (2026-12-22)
    plant:
      mass_scale: 1.1
      joint_friction: 0.5
      joint_damping: 0.2
      noise: {q: 1.0e-5, v: 1.0e-3}
      sensors: {tau_wam_j1: {noise: 0.02}, tau_wam_j2: {noise: 0.02}, tau_wam_j3: {noise: 0.02},
                tau_wam_j4: {noise: 0.02}, tau_wam_j5: {noise: 0.02}, tau_wam_j6: {noise: 0.02},
                tau_wam_j7: {noise: 0.02}}
    controller: {model_parameters: robots/wam/identified_links_1.1_friction.yaml}
  osc: {controller: {formulation: osc}}
