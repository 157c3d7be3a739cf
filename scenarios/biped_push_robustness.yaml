description: >
  biped_push under model mismatch (link masses ±20 %), encoder noise (1e-4 rad or m, 1e-2 per
  s) and one period of measurement delay: survival of biped_push's pushes (0.1 s on the torso
  at t = 0.5 s: forward 2.6 N·s, backward 1.6 N·s) and CoM tracking error
# Survival, as in biped_push: no fall, no step (no foot entirely off the floor), slip <= 5 mm,
# CoM back within 5 mm of its reference (here 2 s after the push, so that the regression run
# can check it). The largest survived impulse (bisection on [0, 6.4] N·s to 0.2 N·s; survival
# there: no fall, no step, slip <= 5 mm, no solver failure; the CoM recovery is not judged,
# since under mass mismatch the CoM settles at an offset that is not the push's) is the sweep
#   wbc sweep sweeps/biped_push_limit.yaml      (direction × plant mass scale × push duration)
# Measured (compiled hierarchical QP; N·s, bisection to 0.2 N·s; in brackets the LIP in-place
# bound m ω d with the plant's mass, wbc.push_sweep.lip_bound; 80 cases in 141 s on 2 cores):
#   mass scale   0.1 s push: forward  backward   0.2 s push: forward  backward
#   0.9                      2.6      1.6                    3.4      2.2       (4.74)
#   1.0 (exact)              3.0      2.2                    3.6      2.8       (5.26)
#   1.1                      3.6      3.0                    4.2      3.6       (5.79)
#   1.2                      4.2      3.8                    4.8      4.4       (6.32)
# (heavier: the same impulse is a smaller ẋ = I/m; a longer push of the same impulse is a
# smaller force). Encoder noise and one period of delay, 0.1 s push, forward/backward, from
#   wbc sweep sweeps/biped_push_limit_sensors.yaml   (80 cases in 186 s on 2 cores):
#   exact plant: noise 2.8/2.2, delay_1 3.2/2.2, noise + delay_1 2.8/2.2 (none: 3.0/2.2);
#   links 1.2 x: noise 4.0/3.8, delay_1 4.2/3.8, combined (noise + delay_1) 4.0/3.8.
# links_0.8 does not survive any push (a foot lifts at t ≈ 0.23 s before it, see below).
# Just beyond each limit the biped steps (a foot leaves the floor); it does not fall.
# The fixed pushes below keep 0.2 N·s (forward) and 0.6 N·s (backward) of margin to the
# worst of the surviving conditions (noise: 2.8 forward, 2.2 backward).
robot: robots/planar_biped/planar_biped.xml
scene: robots/planar_biped/scene.xml
stack: tasks/biped_push.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: stand}
references:
  com: {type: setpoint, value: [0.0575, 0.0, 0.94725291]}
disturbances:
  - {body: torso, start: 0.5, duration: 0.1, force: [26.0, 0.0, 0.0]}
duration: 3.8
regression: {duration: 2.8}
metrics:
  - {type: contacts, sites: [left_heel, left_toe, right_heel, right_toe], torso: torso,
     min_torso_height: 0.6}
# Thresholds: survival as above on every variant where it holds; the CoM error (rms over the
# run: the push's excursion and the recovery) with ~40 % margin over the measured 4.3 mm
# (regression run; 3.7 mm over the full run).
expect:
  com.position_max_mm: {max: 5.0, after_s: 2.6}
  com.position_rms_mm: {max: 6.0}
  contacts.slip_max_mm: {max: 5.0}
  contacts.feet_lost_steps: {max: 0}
  contacts.falls: {max: 0}
  solver.failures: {max: 0}
variants:
  backward:
    # measured: CoM rms 2.6 mm, slip 0.56 mm
    disturbances: [{body: torso, start: 0.5, duration: 0.1, force: [-16.0, 0.0, 0.0]}]
    expect: {com.position_rms_mm: {max: 4.0}}
  noise:
    # measured: CoM rms 4.3 mm, 0.16-0.26 mm of noise-driven CoM motion after the push
    plant: {noise: {q: 1.0e-4, v: 1.0e-2}}
  delay_1:
    # measured: as the base case to 0.01 mm
    plant: {delay_steps: 1}
  links_1.2:
    # Survives (no fall, no step, slip 0.83 mm), but the CoM settles 55.6 mm below its
    # reference: the CoM task is a PD on a model 1/1.2 of the plant's mass, so the contact
    # forces carry the model's weight and the rest sags until K_p e = 0.2 g, e ≈ 65 mm
    # (0.2 · 9.81 / 30). Not a push effect (the sweep judges recovery against the unpushed
    # run); the fix is integral action in the CoM task (wbc/tasks/com.py has none). The CoM
    # threshold is that closed-form sag.
    plant: {mass_scale: 1.2}
    expect: {com.position_max_mm: {max: 65.0, after_s: 2.6}, com.position_rms_mm: {max: 65.0}}
  # links_0.8 (plant 20 % lighter) is not a variant here because it does not survive: the
  # model is 25 % heavier than the plant, so the first steps' contact forces lift the robot:
  # the CoM rises ~10 mm to straight knees and a foot leaves the floor at t ≈ 0.23 s, before
  # any push (QP infeasible for a few steps); the push then rocks the feet (measured in four
  # runs: 40-56 steps with a whole foot off, slip 8-14 mm, 23-39 failed steps). It does not
  # fall. Those figures differ from run to run (the contact chatter amplifies rounding
  # differences), so they cannot be pinned as thresholds. Reproduce with
  #   wbc run scenarios/biped_push_robustness.yaml --set plant.mass_scale=0.8
  # What it needs: integral action in the CoM task (see links_1.2) and a softer start.
  combined:
    # links +20 %, encoder noise, one period of delay: as links_1.2 to 0.3 mm
    plant: {mass_scale: 1.2, noise: {q: 1.0e-4, v: 1.0e-2}, delay_steps: 1}
    expect: {com.position_max_mm: {max: 65.0, after_s: 2.6}, com.position_rms_mm: {max: 65.0}}
