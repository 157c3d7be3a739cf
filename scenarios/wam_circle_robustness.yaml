description: wam_circle under model mismatch (link masses), encoder noise and measurement delay
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.10, plane: xz, frequency_hz: 0.5,
         orientation: initial}
# stiffer tool gains than wam_circle: they reject what the model does not know
overrides: {tool: {kp: 1600, kd: 80}}
duration: 5.0
regression: {duration: 3.0}
# the base case: exact model, stiff gains (the reference for the variants below)
expect:
  tool.position_rms_mm: {max: 0.5, after_s: 1.0}
  solver.failures: {max: 0}
variants:
  links_0.8:
    plant: {mass_scale: 0.8}
    expect: {tool.position_rms_mm: {max: 5.0, after_s: 1.0}, solver.failures: {max: 0}}
  links_1.2:
    plant: {mass_scale: 1.2}
    expect: {tool.position_rms_mm: {max: 5.0, after_s: 1.0}, solver.failures: {max: 0}}
  noise:
    # encoder noise: 1e-4 rad on positions, 1e-2 rad/s on velocities
    plant: {noise: {q: 1.0e-4, v: 1.0e-2}}
    expect: {tool.position_rms_mm: {max: 1.0, after_s: 1.0}, solver.failures: {max: 0}}
  delay_1:
    plant: {delay_steps: 1}
    expect: {tool.position_rms_mm: {max: 2.0, after_s: 1.0}, solver.failures: {max: 0}}
  delay_2:
    plant: {delay_steps: 2}
    expect: {tool.position_rms_mm: {max: 2.0, after_s: 1.0}, solver.failures: {max: 0}}
