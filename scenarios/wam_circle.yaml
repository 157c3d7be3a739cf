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
