robot: robots/wam/wam.xml
stack: _support/scenario.yaml
duration: 2
