# a scenario must be a mapping
- robot: robots/wam/wam.xml
- duration: 2
