description: >
  A short sweep for the tests: 5 link-mass scales, for each the largest circle frequency whose
  tool error stays within 6 mm over 0.3 s, by bisection (4 trials each: 20 cases)
scenario: ../config_errors/_support/scenario.yaml
duration: 0.3
set:
  - "references.tool.frequency_hz=${frequency_hz}"
expect:
  tool.position_max_mm: {max: 6.0}
axes:
  mass_scale: {key: plant.mass_scale, grid: [0.8, 0.9, 1.0, 1.1, 1.2]}
  frequency_hz: {bisect: {low: 0.0, high: 4.0, tolerance: 0.25}}
columns: [tool.position_max_mm]
heatmaps:
  - {x: mass_scale, y: mass_scale, value: frequency_hz}
