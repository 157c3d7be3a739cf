robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
plant:
  mass_scale: 1.0
  delay_steps: -1
