description: >
  wam_circle_robustness's PID circle over 200 cases: link masses (plant only) 0.8-1.2 x, an
  unmodelled payload 0-3 kg 5 cm beyond the flange, encoder noise (1e-4 rad, 1e-2 rad/s) with
  8 noise seeds; judged on the regression run (3 s: one settling second and one circle) against
  the thresholds of the file's worst single-payload variant (payload_3kg).
scenario: ../scenarios/wam_circle_robustness.yaml
quick: true
set:
  - "plant.noise={q: 1.0e-4, v: 1.0e-2}"
  - "plant.payload={body: wam_link7, mass: ${payload_kg}, offset: [0.0, 0.0, 0.11]}"
# the thresholds of the variant payload_3kg (wam_circle_robustness.yaml) for every case; any
# solver failure or safe mode fails a case as well
expect:
  tool.position_rms_mm: {max: 2.3, after_s: 1.0}
  tool.position_max_mm: {max: 4.5, after_s: 1.0}
  tool.orientation_rms_deg: {max: 3.0, after_s: 1.0}
  torques.limit_ratio_max: {max: 1.0}
axes:
  mass_scale: {key: plant.mass_scale, grid: [0.8, 0.9, 1.0, 1.1, 1.2]}
  payload_kg: {grid: [0.0, 0.5, 1.0, 2.0, 3.0]}
  seed: {key: seed, grid: [0, 1, 2, 3, 4, 5, 6, 7]}
columns: [tool.position_rms_mm, tool.position_max_mm, tool.orientation_rms_deg,
          torques.limit_ratio_max]
heatmaps:
  - {x: payload_kg, y: mass_scale, value: tool.position_rms_mm, reduce: max,
     title: "tool position rms [mm], worst of 8 noise seeds"}
  - {x: payload_kg, y: mass_scale, value: tool.orientation_rms_deg, reduce: max,
     title: "tool orientation rms [deg], worst of 8 noise seeds"}
  - {x: payload_kg, y: mass_scale, value: passed, title: "fraction of seeds passed"}
