description: a payload identified by wbc identify --payload
scenario: scenarios/wam_circle.yaml
variant: payload_2kg_off_axis_ft
settings: []
duration_s: 5.0
condition_number: 1.8875232132029043
mass_rel_error: 2.7374932858315053e-06
com_error_mm: 0.0070711334176494275
payloads:
  ft_site:
    mass: 1.9999945250134281
    com:
    - 0.05000474611451704
    - -2.074995170074022e-06
    - 0.05000481349351802
    inertia:
    - 1.7470570384299888e-05
    - 9.596872379223747e-07
    - 2.0426778088099763e-05
    - -3.4960448294451518e-06
    - 7.229835470714676e-06
    - 1.1012027500388533e-05
