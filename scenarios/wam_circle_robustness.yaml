description: >
  wam_circle under model mismatch (link masses ±20 %, unmodelled payloads 0.5-3 kg, joint
  friction), encoder noise, one and two periods of measurement delay, and all of them at once;
  PID tool task (task-space integral action), PD comparisons
# Beyond these variants, the grid sweeps/wam_circle_robustness.yaml (`wbc sweep` on Ray,
# 200 cases: link masses 0.8-1.2 x, payload 0-3 kg, encoder noise with 8 seeds; compiled
# backend, regression run; 229 s on 2 cores) measured, over t >= 1 s, range over masses and
# seeds:
#   payload  position rms [mm]  position max [mm]  orientation rms [deg]
#   0 kg     0.041-0.103        0.084-0.212        0.006-0.021
#   0.5 kg   0.19-0.32          0.27-0.52          0.52-0.53
#   1 kg     0.41-0.54          0.56-0.81          0.95-0.96
#   2 kg     0.88-0.99          1.54-1.69          1.64-1.66
#   3 kg     1.61-1.74          3.25-3.56          2.25-2.28
# all 200 within payload_3kg's thresholds, no solver failure, |tau|/limit <= 0.64; the payload
# sets the error, the link masses move it by < 0.15 mm.
# Those figures (and the thresholds below, set from them) were measured while the plant put a
# payload's centre of mass at twice its offset (0.22 m from link 7's origin, 16 cm beyond the
# flange, instead of 0.11 m), fixed on 2026-12-22 (wbc/sim.py): they overstate today's errors,
# and the thresholds, unchanged, are looser than the fixed plant needs.
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.10, plane: xz, frequency_hz: 0.5,
         orientation: initial}
overrides:
  # Stiffer tool gains than wam_circle, plus integral action (wbc/tasks/frame.py): the
  # controller knows neither the payload nor the friction nor the true masses; it reads only
  # the encoders. kp 1600, kd 80 (critically damped double pole at 40 rad/s); ki = 0.1 kd kp
  # on position (stable for ki < kd kp: s^3 + 80 s^2 + 1600 s + 12800 has poles at -55 and
  # -12.4 ± 8.9j); lower on orientation: an unknown payload scales the wrist's true angular
  # acceleration per commanded one by α ≈ 0.3 (3 kg), and the Routh bound to α kd kp
  # (ki 12800 on orientation made the 3 kg circle oscillate: 5° rms).
  # integral_limit: a little above the largest |integral| measured here (15 m/s², 80 rad/s²
  # with 3 kg).
  tool: {kp: 1600, kd: 80, ki: [12800, 12800, 12800, 2000, 2000, 2000],
         integral_limit: [20, 20, 20, 150, 150, 150]}
  # The stack's braking bound |q̈| <= 20 rad/s² (joint_limits) also caps the torque the QP can
  # add to reject what its model does not know: Δτ_j <= M_jj ā_j, only 0.09 N·m on the wrist
  # (M_jj ≈ 0.0045 kg·m²), so a 1 kg payload already tilted the tool by 9° and 3 kg made the
  # circle diverge (0.18 m rms). Here ā ≈ 40 % of τ_max / M_jj at `ready` (J7: 20 %).
  limits: {max_acceleration: [30, 30, 100, 80, 1000, 1000, 1000]}
duration: 5.0
# one settling second and one full circle; every variant runs in the regression suite
regression: {duration: 3.0}
# Thresholds: the measured value (regression and full runs agree to 10 %) with a 30-50 %
# margin, rounded; wider where the value is tiny (base) or set by random noise (noise max).
# Every variant inherits torques.limit_ratio_max <= 1 and solver.failures = 0 from here.
# The base case: exact model, 0.010 mm rms (PD alone: 0.025 mm; the floor is the 1 kHz
# zero-order hold and MuJoCo's integrator against the model, not the gains).
expect:
  tool.position_rms_mm: {max: 0.03, after_s: 1.0}
  tool.position_max_mm: {max: 0.05, after_s: 1.0}
  tool.orientation_rms_deg: {max: 0.01, after_s: 1.0}
  torques.limit_ratio_max: {max: 1.0}
  solver.failures: {max: 0}
variants:
  # ------------------------------------------------------------- link masses ±20 %
  # every link's mass and inertia scaled in the plant only (PD: 1.09 mm rms)
  links_0.8:
    plant: {mass_scale: 0.8}
    expect: {tool.position_rms_mm: {max: 0.12, after_s: 1.0},
             tool.position_max_mm: {max: 0.2, after_s: 1.0},
             tool.orientation_rms_deg: {max: 0.03, after_s: 1.0}}
  links_1.2:
    plant: {mass_scale: 1.2}
    expect: {tool.position_rms_mm: {max: 0.12, after_s: 1.0},
             tool.position_max_mm: {max: 0.2, after_s: 1.0},
             tool.orientation_rms_deg: {max: 0.03, after_s: 1.0}}
  # ------------------------------------------------------------- sensing
  noise:
    # encoder noise: 1e-4 rad on positions, 1e-2 rad/s on velocities (white, seeded)
    plant: {noise: {q: 1.0e-4, v: 1.0e-2}}
    expect: {tool.position_rms_mm: {max: 0.08, after_s: 1.0},
             tool.position_max_mm: {max: 0.2, after_s: 1.0},
             tool.orientation_rms_deg: {max: 0.015, after_s: 1.0}}
  # measurement delay of d control periods: the error is the lag v d Δt of the measured
  # tool behind the true one (0.31 m/s × 1 ms = 0.31 mm per period); integral action cannot
  # remove it (it acts on the measured error)
  delay_1:
    plant: {delay_steps: 1}
    expect: {tool.position_rms_mm: {max: 0.35, after_s: 1.0},
             tool.position_max_mm: {max: 0.4, after_s: 1.0},
             tool.orientation_rms_deg: {max: 0.005, after_s: 1.0}}
  delay_2:
    plant: {delay_steps: 2}
    expect: {tool.position_rms_mm: {max: 0.7, after_s: 1.0},
             tool.position_max_mm: {max: 0.75, after_s: 1.0},
             tool.orientation_rms_deg: {max: 0.005, after_s: 1.0}}
  # ------------------------------------------------------------- payloads
  # a point mass 5 cm beyond the flange (on link 7, as wam_circle's payload_1kg), in the
  # plant only. The integral removes its weight; what remains is its unknown inertia (the
  # model's Λ is 2-3 kg on position and 0.015 kg·m² on the wrist: 3 kg doubles the first and
  # triples the second), which the feedforward a_d and the orientation loop feel.
  payload_0.5kg:
    plant: {payload: {body: wam_link7, mass: 0.5, offset: [0.0, 0.0, 0.11]}}
    expect: {tool.position_rms_mm: {max: 0.35, after_s: 1.0},
             tool.position_max_mm: {max: 0.5, after_s: 1.0},
             tool.orientation_rms_deg: {max: 0.7, after_s: 1.0}}
  payload_1kg:
    plant: {payload: {body: wam_link7, mass: 1.0, offset: [0.0, 0.0, 0.11]}}
    expect: {tool.position_rms_mm: {max: 0.65, after_s: 1.0},
             tool.position_max_mm: {max: 0.9, after_s: 1.0},
             tool.orientation_rms_deg: {max: 1.3, after_s: 1.0}}
  payload_2kg:
    plant: {payload: {body: wam_link7, mass: 2.0, offset: [0.0, 0.0, 0.11]}}
    expect: {tool.position_rms_mm: {max: 1.3, after_s: 1.0},
             tool.position_max_mm: {max: 2.2, after_s: 1.0},
             tool.orientation_rms_deg: {max: 2.2, after_s: 1.0}}
  payload_3kg:
    plant: {payload: {body: wam_link7, mass: 3.0, offset: [0.0, 0.0, 0.11]}}
    expect: {tool.position_rms_mm: {max: 2.3, after_s: 1.0},
             tool.position_max_mm: {max: 4.5, after_s: 1.0},
             tool.orientation_rms_deg: {max: 3.0, after_s: 1.0}}
  payload_3kg_pd:
    # the same without integral action: the weight's steady error m g / (Λ kp) remains
    plant: {payload: {body: wam_link7, mass: 3.0, offset: [0.0, 0.0, 0.11]}}
    overrides: {tool: {ki: 0.0}}
    expect: {tool.position_rms_mm: {min: 5.0, max: 10.0, after_s: 1.0},
             tool.position_max_mm: {max: 13.0, after_s: 1.0},
             tool.orientation_rms_deg: {max: 3.2, after_s: 1.0}}
  # ------------------------------------------------------------- joint friction
  # Viscous b: the motors' viscous friction reflected through the transmissions
  # (../shared/robot-parameters.md §1.11, derived from Barrett's motor data); Coulomb τ_c: not
  # published for the WAM; assumed 2 % of each joint's peak torque (§1.10), i.e. a low-friction
  # cable drive (the public barrett_model URDF uses 1 N·m on every joint as a placeholder).
  # It reverses with every joint velocity reversal on the circle, which an integral cannot
  # follow: the error shows at the reversals (position max), and on the tool's pitch (world
  # y, the axis of J2, J4 and J6), whose task inertia is only 0.015 kg·m² (J6's 0.25 N·m
  # alone is 0.6° at kp 1600).
  friction:
    plant: {joint_damping: [1.27, 1.15, 0.41, 0.23, 0.016, 0.016, 0.0027],
            joint_friction: [1.6, 2.2, 1.3, 0.6, 0.25, 0.25, 0.04]}
    expect: {tool.position_rms_mm: {max: 1.25, after_s: 1.0},
             tool.position_max_mm: {max: 2.8, after_s: 1.0},
             tool.orientation_rms_deg: {max: 2.5, after_s: 1.0}}
  friction_pd:
    plant: {joint_damping: [1.27, 1.15, 0.41, 0.23, 0.016, 0.016, 0.0027],
            joint_friction: [1.6, 2.2, 1.3, 0.6, 0.25, 0.25, 0.04]}
    overrides: {tool: {ki: 0.0}}
    expect: {tool.position_rms_mm: {min: 1.3, max: 2.3, after_s: 1.0},
             tool.position_max_mm: {max: 3.6, after_s: 1.0},
             tool.orientation_rms_deg: {max: 2.5, after_s: 1.0}}
  # ------------------------------------------------------------- everything at once
  combined:
    # links +20 %, 2 kg, friction, encoder noise, one period of delay
    plant: {mass_scale: 1.2, payload: {body: wam_link7, mass: 2.0, offset: [0.0, 0.0, 0.11]},
            joint_damping: [1.27, 1.15, 0.41, 0.23, 0.016, 0.016, 0.0027],
            joint_friction: [1.6, 2.2, 1.3, 0.6, 0.25, 0.25, 0.04],
            noise: {q: 1.0e-4, v: 1.0e-2}, delay_steps: 1}
    expect: {tool.position_rms_mm: {max: 3.2, after_s: 1.0},
             tool.position_max_mm: {max: 6.5, after_s: 1.0},
             tool.orientation_rms_deg: {max: 4.0, after_s: 1.0}}
  combined_worst:
    # links +20 %, 3 kg, friction, encoder noise, two periods of delay
    plant: {mass_scale: 1.2, payload: {body: wam_link7, mass: 3.0, offset: [0.0, 0.0, 0.11]},
            joint_damping: [1.27, 1.15, 0.41, 0.23, 0.016, 0.016, 0.0027],
            joint_friction: [1.6, 2.2, 1.3, 0.6, 0.25, 0.25, 0.04],
            noise: {q: 1.0e-4, v: 1.0e-2}, delay_steps: 2}
    expect: {tool.position_rms_mm: {max: 4.5, after_s: 1.0},
             tool.position_max_mm: {max: 9.0, after_s: 1.0},
             tool.orientation_rms_deg: {max: 4.7, after_s: 1.0}}
