description: >-
  The tool's orientation along Euler-angle waypoints (Z-X-Z, tasks/wam_euler.yaml), its
  position held: from `ready` (near gimbal lock) out to a 26° tilt, the tilt's direction (ψ) and
  the spin about the tool (φ) swept, and back
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_euler.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool:
    type: setpoint
    value: initial
    # (ψ, θ, φ) [rad] joined by minimum jerk; `ready` is (π/2, 3.100, −π/2)
    angles:
      type: waypoints
      points:
        - {t: 0.5, value: initial}
        - {t: 1.5, value: [1.5708, 2.68, -1.5708]}
        - {t: 2.5, value: [2.1, 2.68, -1.0]}
        - {t: 3.5, value: [1.0, 2.75, -2.2]}
        - {t: 4.5, value: initial}
duration: 5.0
expect:
  tool.position_rms_mm: {max: 0.5}
  tool.orientation_rms_deg: {max: 0.5}
  tool.angles_rms_deg: {max: 0.5}
  joints.range_violation_max_rad: {max: 0.001}
  torques.limit_ratio_max: {max: 1.0}
  torques.rate_max_Nm_per_s: {max: 2000}
  solver.failures: {max: 0}
variants:
  weighted: {controller: {formulation: weighted}}
  osc:
    controller: {formulation: osc}
    expect:
      osc.clipped_steps: {max: 0}
  gimbal_lock:
    # through the representation's singularity: θ = π (the tool straight down), where only
    # ψ − φ is defined, and out in another direction. The issue's goal: no NaN, no torque step
    # over 2000 N·m/s (the base's bound); inside sin θ < 0.05 the turn ψ − φ keeps its
    # feedback, φ's own fades (wbc/tasks/frame.py)
    references:
      tool:
        type: setpoint
        value: initial
        angles:
          type: waypoints
          points:
            - {t: 0.5, value: initial}
            - {t: 1.5, value: [1.5708, 2.7, -1.5708]}
            - {t: 2.5, value: [1.5708, 3.1415927, -1.5708]}
            - {t: 3.5, value: [2.6, 2.7, -0.5]}
    expect:
      # ψ and φ apart are undefined at the lock (their error reaches 8.7° while the rotation's
      # stays below 0.1°): the rotation's own error is judged, at the base's threshold
      tool.angles_rms_deg: !delete
      torques.non_finite_steps: {max: 0}
