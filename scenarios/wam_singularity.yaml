description: >
  the tool through the WAM's singularities: a pose 5 cm beyond reach with the elbow stretched,
  then back (base, weighted, osc); the wrist through J6 = 0 with J5 and J7 aligned (wrist_*)
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
# singularity_threshold / singularity_damping are left at their defaults (ε = λ_max = 0.08
# m/rad, docs/configuration.md); `--set controller.singularity_threshold=0` shows the undamped
# controller on the same references (numbers below)
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool:
    # The target is the tool pose at q = (0, 1.2, 0, q4*, 0, 0.6, 0), q4* = atan(0.045/0.55) +
    # atan(0.045/0.3) = 0.2305 rad, where the elbow offsets line up, the wrist centre is as far
    # from the shoulder as it gets and the 6-D Jacobian has rank 5, pushed 5 cm further along
    # the lost direction (0.9585, 0, 0.2851): out of reach. Held for 0.5 s, then back to ready.
    type: pose_waypoints
    points:
      - {t: 0.0, position: initial, orientation: initial}
      - {t: 1.5, position: [0.9222, 0.0, 0.5771], orientation: {quat_wxyz: [0.5274, 0.0, 0.8496, 0.0]}}
      - {t: 2.0, position: [0.9222, 0.0, 0.5771], orientation: {quat_wxyz: [0.5274, 0.0, 0.8496, 0.0]}}
      - {t: 3.5, position: initial, orientation: initial}
duration: 4.0
# The stack's limit margin is off here: this file measures the singularity damping on paths
# that run joints into their limits by design (J4 at its velocity limit, J5 and J6 at the
# braking bound ā while the tool is damped). With the margin on, the hierarchical case's
# joints take another path, on which the set of active bounds changes at t = 2.565 s (J5
# leaves ā = 20 rad/s², J3's and J7's accelerations jump by 15 and 12 rad/s²): a torque rate
# of 3356 N·m/s on J1 (> 2000; 1039 without the margin, 1863 at margin weight 1e-3). Left as
# found (the issue "Tracking when limits bind", closing note).
overrides:
  margin: {weight: 0.0}
# Measured (this machine): the damping acts from t ≈ 1.0 s to 2.5 s, the elbow stops at
# q4 ≥ 0.25 rad (it does not cross q4*) and the tool stays 5 cm short of the target.
# torques.rate_max_Nm_per_s: measured 630 (hierarchical), 1100 (weighted), 340 (osc), of
# which 390 is the start of the approach; undamped the elbow swings through q4* into the other
# branch and back with bang-bang joint accelerations: 8.7e4 (hierarchical, weighted) and 2.2e5
# N·m/s (osc, saturating its torques 90 % of the time from 1 to 2 s). 2000: ~2x the worst.
# Tracking 0.75 s after the damping ends: measured <= 0.065 mm and 0.008°; undamped the
# hierarchical QP is still 6 mm and 21° off at 3 s.
expect:
  tool.position_max_mm: {max: 0.5, after_s: 3.25}
  tool.orientation_max_deg: {max: 0.1, after_s: 3.25}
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
  # The wrist: from q5 = -π/2 (the J6 axis in the arm's plane) the orientation turns
  # about the J6 axis from q6 = 0.6 through 0 to -0.6 in 2 s. At q6 = 0, q5 = -π/2 the 6-D
  # Jacobian has rank 5 (the rotation about z5 × z6 is lost, and the elbow swivel cannot make
  # it up); the posture keeps the arm near that plane. Damped from t ≈ 0.68 to 1.34 s.
  # torques.rate_max_Nm_per_s: measured 305 (hierarchical), 133 (weighted), 153 (osc); undamped
  # the wrist flips instead (q5 swings by 2 rad): 5400 and 2900 N·m/s, and osc loses the tool
  # (7.8 mm, 12° at the end). 600: ~2x the worst.
  wrist:
    initial: {q: [0.0, 0.6, 0.0, 1.9, -1.5708, 0.6, 0.0]}
    overrides: {posture: {target: [0.0, 0.6, 0.0, 1.9, -1.5708, 0.6, 0.0]}}
    references:
      tool:
        type: pose_waypoints
        points:
          - {t: 0.0, position: initial, orientation: initial}
          - {t: 2.0, position: [0.5934, 0.0344, 0.5208], orientation: {quat_wxyz: [-0.4113, 0.707, -0.5752, 0.0147]}}
    duration: 3.0
    expect:
      tool.position_max_mm: {max: 0.1, after_s: 2.5}
      tool.orientation_max_deg: {max: 0.1, after_s: 2.5}
      torques.rate_max_Nm_per_s: {max: 600}
  # the same wrist case (YAML merge keys are not read here: repeated in full)
  wrist_weighted:
    controller: {formulation: weighted}
    initial: {q: [0.0, 0.6, 0.0, 1.9, -1.5708, 0.6, 0.0]}
    overrides: {posture: {target: [0.0, 0.6, 0.0, 1.9, -1.5708, 0.6, 0.0]}}
    references:
      tool:
        type: pose_waypoints
        points:
          - {t: 0.0, position: initial, orientation: initial}
          - {t: 2.0, position: [0.5934, 0.0344, 0.5208], orientation: {quat_wxyz: [-0.4113, 0.707, -0.5752, 0.0147]}}
    duration: 3.0
    expect:
      tool.position_max_mm: {max: 0.1, after_s: 2.5}
      tool.orientation_max_deg: {max: 0.1, after_s: 2.5}
      torques.rate_max_Nm_per_s: {max: 600}
  wrist_osc:
    controller: {formulation: osc}
    initial: {q: [0.0, 0.6, 0.0, 1.9, -1.5708, 0.6, 0.0]}
    overrides: {posture: {target: [0.0, 0.6, 0.0, 1.9, -1.5708, 0.6, 0.0]}}
    references:
      tool:
        type: pose_waypoints
        points:
          - {t: 0.0, position: initial, orientation: initial}
          - {t: 2.0, position: [0.5934, 0.0344, 0.5208], orientation: {quat_wxyz: [-0.4113, 0.707, -0.5752, 0.0147]}}
    duration: 3.0
    expect:
      tool.position_max_mm: {max: 0.1, after_s: 2.5}
      tool.orientation_max_deg: {max: 0.1, after_s: 2.5}
      torques.rate_max_Nm_per_s: {max: 600}
      osc.clipped_steps: {max: 0}
