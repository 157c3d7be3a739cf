description: >
  Approach the wall (face x = 0.70 m) in motion control, switch the normal axis to force control on
  contact (2 N), ramp to 10 N, slide 0.2 m along the wall (y) and back while holding 10 N, then
  release (force reference to 0, switch back to motion control) and retreat. Truth: MuJoCo's
  contact force on the tool sphere. Contact metrics over [after_s, 3.9 s] (before the release).
  The wall's face is a compliant low-friction pad (robots/wam/scene_wall.xml: mu = 0.1, ~3.5e3 N/m
  here, 2.85 mm at 10 N): with MuJoCo's default contact and mu = 0.5 the sliding contact lifts off
  (MuJoCo's convex friction model pushes sliding surfaces apart) and the 10 N push chatters:
  on robots/wam/scene_wall_stiff.xml (that wall, elliptic cones) 4.61 N RMS, contact open on
  364 steps (t >= 1.5 s), with every MuJoCo remedy tried; a bare slider with no controller chatters there
  too (benchmarks/sliding_contact.py). This pad is the softened setting, named for what it is.
robot: robots/wam/wam.xml
scene: robots/wam/scene_wall.xml
stack: tasks/wam_wall_push.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  push:
    # tool_tip starts at (0.5679, 0, 0.4503); contact at x = 0.68 (sphere r = 0.02)
    type: waypoints
    points:
      - {t: 0.0, value: initial}
      - {t: 0.8, value: [0.69, 0.0, 0.4503]}
      - {t: 1.5, value: [0.69, 0.0, 0.4503]}
      - {t: 2.5, value: [0.69, 0.2, 0.4503]}
      - {t: 3.5, value: [0.69, 0.0, 0.4503]}
      - {t: 4.0, value: [0.69, 0.0, 0.4503]}
      - {t: 4.6, value: [0.60, 0.0, 0.4503]}
    orientation: initial
    wrench:
      type: waypoints
      points:
        - {t: 0.0, value: [10, 0, 0, 0, 0, 0]}
        - {t: 4.0, value: [10, 0, 0, 0, 0, 0]}
        - {t: 4.3, value: [0, 0, 0, 0, 0, 0]}
metrics:
  - {type: contact_force, geom: wam_tool_sphere, task: push, until_s: 3.9}
duration: 5.0
expect:
  push.force_rms_error_N: {max: 0.5, after_s: 1.5}
  push.tangential_rms_mm: {max: 2.0, after_s: 1.5}
  push.contact_lost_steps: {max: 0, after_s: 1.5}
  push.orientation_rms_deg: {max: 1.0, after_s: 1.5}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  weighted: {controller: {formulation: weighted}}
  ft_sensor_ati_gamma:
    # the wrist F/T sensor as a real one reads (wbc/sensor_model.py): an ATI Gamma SI-65-5's
    # resolution as its noise (1/80 N, 1/40 N, 1/1333 N m per reading) and one control period of
    # delay; the metrics read MuJoCo's contact force
    plant:
      sensors:
        ft_force: {preset: ati_gamma_si_65_5_force, delay_steps: 1}
        ft_torque: {preset: ati_gamma_si_65_5_torque, delay_steps: 1}
  osc:
    controller: {formulation: osc}
    expect:
      osc.clipped_steps: {max: 0}
  observer_feedback:
    # no wrist F/T sensor: the force loop, the contact switch and the friction compensation read
    # the wrench from the joint torque sensors through the momentum observer (K_O = 200 /s)
    overrides:
      push: {feedback: observer, force_sensor: null, torque_sensor: null}
