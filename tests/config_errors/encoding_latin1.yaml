description: café au lait (Latin-1, not UTF-8)
robot: robots/wam/wam.xml
stack: _support/stack.yaml
duration: 2
