# Sine-curved rows (0.3 m amplitude, 10 m period): the row bends out of the camera's straight-line view.
name: curved
seed: 12
duration_s: 80
field:
  file: demo-6rows.yaml
  overrides:
    rows: {length_m: 15.0, shape: sine, amplitude_m: 0.3, period_m: 10.0}
lighting: {sun_elevation_deg: 55, sun_azimuth_deg: 135}
robots:
  - {id: r1, start_row: 2, rows: [2, 3], speed_mps: 0.5}
