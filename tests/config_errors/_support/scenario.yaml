description: a valid scenario (the template of the broken ones; a test checks it is valid)
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
controller: {formulation: hierarchical, solver: proxsuite, rate_hz: 1000}
initial: {q: ready}
references:
  tool: {type: circle, center: [0.4658, 0.0, 0.5003], radius: 0.10, plane: xz, frequency_hz: 0.5,
         orientation: initial}
duration: 2.0
regression: {duration: 1.5}
expect:
  tool.position_rms_mm: {max: 0.5, after_s: 1.0}
variants:
  slow: {references: {tool: {frequency_hz: 0.25}}}
