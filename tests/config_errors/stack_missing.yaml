robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/nope.yaml
initial: {q: ready}
duration: 2
