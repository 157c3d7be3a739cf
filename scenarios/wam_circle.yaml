description: the tool traces a 0.10 m circle at 0.5 Hz in a vertical plane, holding its orientation
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  # starts at the tool's position in `ready` (centre + radius along x), moving up
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.10, plane: xz, frequency_hz: 0.5,
         orientation: initial}
duration: 6.0
# the regression suite runs one settling second and two full circles
regression: {duration: 3.0}
expect:
  tool.position_rms_mm: {max: 0.5, after_s: 1.0}
  tool.position_max_mm: {max: 2.0, after_s: 1.0}
  tool.orientation_rms_deg: {max: 0.5, after_s: 1.0}
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  weighted: {controller: {formulation: weighted}}
  # the Python path (the reference the kernel is tested against): the same thresholds
  python: {controller: {backend: python}}
  osc:
    controller: {formulation: osc}
    expect:
      osc.clipped_steps: {max: 0}
  payload_1kg:
    # an unmodelled 1 kg mass 5 cm beyond the flange, in the plant only, with the documented
    # integral action (wbc/tasks/frame.py) and braking bounds of wam_circle_robustness.yaml
    # (PID: kp 1600, kd 80, ki 0.1 kd kp on position, 2000 on orientation; the stack's
    # ā = 20 rad/s² caps the torque that rejects the payload at M_jj ā, 0.09 N·m on the wrist)
    plant: {payload: {body: wam_link7, mass: 1.0, offset: [0.0, 0.0, 0.11]}}
    overrides:
      tool: {kp: 1600, kd: 80, ki: [12800, 12800, 12800, 2000, 2000, 2000],
             integral_limit: [20, 20, 20, 150, 150, 150]}
      limits: {max_acceleration: [30, 30, 100, 80, 1000, 1000, 1000]}
    expect:
      tool.position_rms_mm: {max: 5.0, after_s: 1.0}
      tool.position_max_mm: {max: 10.0, after_s: 1.0}
      # the goal of the issue "Tracking when limits bind" (it was 5° with PD alone: 3.1°)
      tool.orientation_rms_deg: {max: 1.0, after_s: 1.0}
  # ------------------------------------------------------------- unknown payloads, estimated
  # An unknown 2 kg payload on wam_tool (beyond the wrist F/T sensor), in the plant only; the
  # controller estimates it online (controller.payload_estimation, wbc/payload.py) and carries
  # the estimate in its model (and the kernel's). Truth for the payload metric: the plant's
  # bodies beyond ft_site less the model's tool. Thresholds: the issue's goals (0.5 mm, 0.5 deg
  # RMS; mass 2 %, centre of mass 5 mm) once converged, judged from t = 1 s.
  payload_2kg_ft:
    # on the tool axis, 5 cm beyond the flange; the F/T sensor reads as an ATI Gamma SI-65-5
    # (wbc/sensor_model.py)
    plant:
      payload: {body: wam_tool, mass: 2.0, offset: [0.0, 0.0, 0.05]}
      sensors:
        ft_force: {preset: ati_gamma_si_65_5_force}
        ft_torque: {preset: ati_gamma_si_65_5_torque}
    controller:
      payload_estimation: {frame: ft_site, source: ft, force_sensor: ft_force,
                           torque_sensor: ft_torque}
    metrics: [{type: payload_estimation, name: payload}]
    expect:
      payload.mass_rel_error_max: {max: 0.02, after_s: 1.0}
      payload.com_error_max_mm: {max: 5.0, after_s: 1.0}
  payload_2kg_off_axis_ft:
    # 5 cm off the tool axis (and 5 cm beyond the flange)
    plant:
      payload: {body: wam_tool, mass: 2.0, offset: [0.05, 0.0, 0.05]}
      sensors:
        ft_force: {preset: ati_gamma_si_65_5_force}
        ft_torque: {preset: ati_gamma_si_65_5_torque}
    controller:
      payload_estimation: {frame: ft_site, source: ft, force_sensor: ft_force,
                           torque_sensor: ft_torque}
    metrics: [{type: payload_estimation, name: payload}]
    expect:
      payload.mass_rel_error_max: {max: 0.02, after_s: 1.0}
      payload.com_error_max_mm: {max: 5.0, after_s: 1.0}
  payload_2kg_joint_torques:
    # on the tool axis, estimated from the joint torque sensors (noise 0.02 N m each) through a
    # momentum observer on the model without the payload
    plant:
      payload: {body: wam_tool, mass: 2.0, offset: [0.0, 0.0, 0.05]}
      sensors: {tau_wam_j1: {noise: 0.02}, tau_wam_j2: {noise: 0.02}, tau_wam_j3: {noise: 0.02},
                tau_wam_j4: {noise: 0.02}, tau_wam_j5: {noise: 0.02}, tau_wam_j6: {noise: 0.02},
                tau_wam_j7: {noise: 0.02}}
    controller:
      payload_estimation: {frame: ft_site, source: joint_torques, noise: 0.02}
    metrics: [{type: payload_estimation, name: payload}]
    expect:
      payload.mass_rel_error_max: {max: 0.02, after_s: 1.0}
      payload.com_error_max_mm: {max: 5.0, after_s: 1.0}
  payload_2kg_off_axis_joint_torques:
    plant:
      payload: {body: wam_tool, mass: 2.0, offset: [0.05, 0.0, 0.05]}
      sensors: {tau_wam_j1: {noise: 0.02}, tau_wam_j2: {noise: 0.02}, tau_wam_j3: {noise: 0.02},
                tau_wam_j4: {noise: 0.02}, tau_wam_j5: {noise: 0.02}, tau_wam_j6: {noise: 0.02},
                tau_wam_j7: {noise: 0.02}}
    controller:
      payload_estimation: {frame: ft_site, source: joint_torques, noise: 0.02}
    metrics: [{type: payload_estimation, name: payload}]
    expect:
      payload.mass_rel_error_max: {max: 0.02, after_s: 1.0}
      payload.com_error_max_mm: {max: 5.0, after_s: 1.0}
  payload_2kg_off_axis_identified:
    # the same payload identified beforehand from the F/T sensor during a 5 s motion of the
    # wrist (robots/wam/identified_payload_2kg_off_axis.yaml: wbc identify scenarios/wam_circle.yaml
    # --variant payload_2kg_off_axis_ft --payload ft_site --out …; mass 0.00 %, centre of mass
    # 0.01 mm off) and loaded as the controller's model parameters: no estimation while running
    plant:
      payload: {body: wam_tool, mass: 2.0, offset: [0.05, 0.0, 0.05]}
    controller: {model_parameters: robots/wam/identified_payload_2kg_off_axis.yaml}
