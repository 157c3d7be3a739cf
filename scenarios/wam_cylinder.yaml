description: >-
  The tool on a vertical cylinder of radius 0.15 m about an axis in front of the robot
  (cylindrical coordinates, tasks/wam_cylinder.yaml): the angle swept to +60° and -60° while
  the height rises and falls by 0.1 m, then held; the radius held throughout
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_cylinder.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  # waypoints of (ρ [m], θ [rad], z [m]) joined by minimum jerk: one line per coordinate
  tool:
    type: waypoints
    points:
      - {t: 0.5, value: initial}
      - {t: 2.0, value: [0.15, 1.0471976, 0.55027]}
      - {t: 3.5, value: [0.15, -1.0471976, 0.45027]}
      - {t: 4.5, value: initial}
    orientation: initial
duration: 5.0
# the issue's goals: radius 0.3 mm RMS, arc length and height 0.5 mm RMS (the plant's truth)
expect:
  tool.radius_rms_mm: {max: 0.3}
  tool.arc_rms_mm: {max: 0.5}
  tool.height_rms_mm: {max: 0.5}
  tool.orientation_rms_deg: {max: 0.5}
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  weighted: {controller: {formulation: weighted}}
  osc:
    controller: {formulation: osc}
    expect:
      osc.clipped_steps: {max: 0}
  # measured signals and model error, at the base's thresholds (the issue's goals): encoder
  # noise as wam_force_estimation's (1e-5 rad, 1e-3 rad/s), then links 10 % heavier than the
  # model too (PD only: the height sags 0.37 mm under the extra weight, 2026-12-22)
  noisy_encoders: {plant: {noise: {q: 1.0e-5, v: 1.0e-3}}}
  links_1.1_noisy: {plant: {mass_scale: 1.1, noise: {q: 1.0e-5, v: 1.0e-3}}}
  radial_push: &radial_push
    # a compliant angle (kp 100 1/s², kd 20 1/s on θ) under a 3.5 N push on the flange (link 7)
    # at 45° between the inward radial and the tangential direction, held 1.5 s once the tool is
    # back at θ = 0: the stiff radius rejects its 2.5 N, the angle gives way to its 2.5 N. At
    # rest under the push K_p e = −J_x M⁻¹ J_cᵀ F (J_x = E J, J_c the push point's Jacobian):
    # the arc the gains imply is ρ e_θ = 22.3 mm at the held state
    # (tests/test_representation_tasks.py computes it); bounds ±10 % around it
    duration: 7.0
    overrides:
      tool: {kp: [3600, 100, 2500, 400, 400, 400], kd: [120, 20, 100, 40, 40, 40]}
    disturbances: [{body: wam_link7, start: 5.0, duration: 1.5, force: [-2.5, 2.5, 0.0]}]
    expect:
      # the tracking thresholds judge the sweep alone (the push is no tracking)
      tool.radius_rms_mm: !delete
      tool.arc_rms_mm: !delete
      tool.orientation_rms_deg: !delete
      tool.radius_max_mm: {max: 1.0, after_s: 5.0}
      tool.arc_max_mm: {min: 20.1, max: 24.6, after_s: 5.0}
  radial_push_weighted: {<<: *radial_push, controller: {formulation: weighted}}
  radial_push_osc: {<<: *radial_push, controller: {formulation: osc}}
  near_axis:
    # through the representation's singularity: the axis 5 cm beside the tool, the radius
    # brought to 3 mm (inside ε = 1 cm, where E's 1/ρ is damped: wbc/tasks/frame.py), half a
    # turn about the axis there, and out again on the other side. The issue's goal: no NaN, no
    # torque step over 2000 N·m/s; the tracking thresholds stay those of the base
    overrides:
      tool: {origin: [0.51582, 0.0, 0.0]}
    references:
      tool:
        type: waypoints
        points:
          - {t: 0.5, value: initial}
          - {t: 1.5, value: [0.003, 0.0, 0.50027]}
          - {t: 2.5, value: [0.003, 3.1415927, 0.50027]}
          - {t: 3.5, value: [0.05, 3.1415927, 0.50027]}
        orientation: initial
    expect:
      torques.rate_max_Nm_per_s: {max: 2000}
      torques.non_finite_steps: {max: 0}
  through_axis:
    # the same, but the radius brought to 0 (the axis itself, where θ is undefined) and out on
    # a spiral to the other side
    overrides:
      tool: {origin: [0.51582, 0.0, 0.0]}
    references:
      tool:
        type: waypoints
        points:
          - {t: 0.5, value: initial}
          - {t: 1.5, value: [0.0, 0.0, 0.50027]}
          - {t: 2.5, value: [0.05, 3.1415927, 0.50027]}
        orientation: initial
    expect:
      torques.rate_max_Nm_per_s: {max: 2000}
      torques.non_finite_steps: {max: 0}
