robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: _support/stack.yaml
initial: {q: ready}
duration: 2
metrics:
  - {type: contacts, sites: [wam_tool_site], torso: wam_link7}
